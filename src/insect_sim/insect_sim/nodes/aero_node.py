"""Aero node: wing kinematics of step k + body state of step k -> aerodynamic loads of step k.

A thin adapter over the two stages of :func:`insect_aero.blade_element.right_wing_loads`
(``wing_geometry`` then ``wing_loads``, the same arithmetic as the in-process coupled scheme): messages are paired by ``step_index`` so arrival order does not
matter. The wing pair's total goes out as geometry_msgs/WrenchStamped on ``aero_wrench``
(base_link, REP 103; the dynamics node steps with it), and the full breakdown (total, per wing,
translational / rotational / added-mass parts, paper axes) on ``aero_loads`` (relative names: in the node's namespace).
"""

from __future__ import annotations

import sys

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from insect_msgs.msg import AeroLoads, BodyState, LoadComponents, WingKinematics, WingLoads

from insect_aero.blade_element import BodyMotion, Loads, WingLoadBreakdown, wing_geometry, wing_loads, wing_model
from insect_aero.insects import load_insect
from insect_aero.nondim import reference_scales
from insect_sim.graph.contract import (DEFAULT_NAMESPACE, LOCKSTEP_QOS, TOPIC_KINEMATICS, TOPIC_LOADS, TOPIC_STATE,
                                       TOPIC_WRENCH)
from insect_sim.graph.convert import angles_from_msg, fill_wrench_ros, wing_angle_key
from insect_sim.graph.endpoints import LateSubscription, declare_required_subscribers, wait_for_named_subscribers
from insect_sim.graph.process import parameter_value, run_nodes, wait_for_subscribers
from insect_sim.graph.frames import FRAME_BASE
from insect_sim.graph.sim_setup import declare_frame_prefix, declare_insect


#: phases whose geometry is kept (a wingbeat has steps_per_wingbeat of them)
GEOMETRY_CACHE_SIZE = 8192


def _fill_components(out: LoadComponents, loads: Loads) -> None:
    f, m = loads.force_n[0].tolist(), loads.moment_nm[0].tolist()
    out.force_n.x, out.force_n.y, out.force_n.z = f
    out.moment_nm.x, out.moment_nm.y, out.moment_nm.z = m


def fill_wing_loads(out: WingLoads, b: WingLoadBreakdown) -> WingLoads:
    """Write a breakdown into an existing WingLoads message (no message objects are created:
    building nested rclpy messages costs more than the aerodynamics)."""
    _fill_components(out.total, b.total)
    _fill_components(out.translational, b.translational)
    _fill_components(out.rotational, b.rotational)
    _fill_components(out.added_mass, b.added_mass)
    return out


class AeroNode(Node):
    def __init__(self, **kwargs):
        # in /insect unless told otherwise (``-r __ns:=/hf`` on the command line wins)
        super().__init__("aero", **{"namespace": DEFAULT_NAMESPACE, **kwargs})
        insect_name = declare_insect(self)
        frame_prefix = declare_frame_prefix(self)
        self._min_subscribers = self.declare_parameter(
            "min_subscribers", 1, ParameterDescriptor(
                description="matched subscriptions of the loads topic to wait for before the first publish",
                read_only=True)).value
        with parameter_value("insect"):
            self._insect = load_insect(insect_name)
        self._model = wing_model(self._insect)
        self._scales = reference_scales(self._insect)
        self._pending_kin: dict[int, WingKinematics] = {}
        self._geometry_cache: dict[tuple, object] = {}
        self._pending_state: dict[int, BodyState] = {}
        self._pub = self.create_publisher(AeroLoads, TOPIC_LOADS, LOCKSTEP_QOS)
        self._out = AeroLoads()
        self._out.header.frame_id = "body"
        # the total of the wing pair in ROS conventions: what the dynamics node steps with (a
        # small message; deserialising the full breakdown cost the dynamics node ~0.35 ms a step)
        self._pub_wrench = self.create_publisher(WrenchStamped, TOPIC_WRENCH, LOCKSTEP_QOS)
        self._wrench = WrenchStamped()
        self._wrench.header.frame_id = frame_prefix + FRAME_BASE
        # by name, not only by count: another subscriber on the domain must not stand in for ours
        self._required = declare_required_subscribers(self, [f"{TOPIC_WRENCH}=dynamics"])
        self._subs = (LateSubscription(self, WingKinematics, TOPIC_KINEMATICS, self._on_kinematics, LOCKSTEP_QOS),
                      LateSubscription(self, BodyState, TOPIC_STATE, self._on_state, LOCKSTEP_QOS))
        self._ready = False
        self.get_logger().info(f"aero node for {self._insect.name}: {len(self._model.strips.radius_m)} strips")

    def _on_kinematics(self, msg: WingKinematics) -> None:
        self._pending_kin[msg.step_index] = msg
        self._try(msg.step_index)

    def _on_state(self, msg: BodyState) -> None:
        self._pending_state[msg.step_index] = msg
        self._try(msg.step_index)

    def _try(self, step: int) -> None:
        kin = self._pending_kin.get(step)
        state = self._pending_state.get(step)
        if kin is None or state is None:
            return
        del self._pending_kin[step], self._pending_state[step]
        if not self._ready:
            # the dynamics node (and a recorder) on the wrench; only a recorder on the breakdown
            wait_for_subscribers(self, [(self._pub_wrench, self._min_subscribers),
                                        (self._pub, self._min_subscribers - 1)], timeout_s=30.0)
            for why in wait_for_named_subscribers(self, [self._pub_wrench, self._pub], self._required, 30.0):
                self.get_logger().error(f"not matched: {why}")
            self._ready = True
        loads = self.compute(kin, state)
        # the wrench first: it is what the dynamics node waits for
        self._pub_wrench.publish(self._wrench)
        self._pub.publish(loads)

    def _geometry(self, wing):
        """Stage (a) of the loads (body-motion independent) for these wing angles, cached by
        their exact values: the kinematics node sends the same floats for a phase every wingbeat
        (the result is the one :func:`right_wing_loads` computes, bit for bit)."""
        key = wing_angle_key(wing)
        geometry = self._geometry_cache.get(key)
        if geometry is None:
            geometry = wing_geometry(self._model, angles_from_msg(wing))
            if len(self._geometry_cache) < GEOMETRY_CACHE_SIZE:
                self._geometry_cache[key] = geometry
        return geometry

    def compute(self, kin: WingKinematics, state: BodyState) -> AeroLoads:
        body = BodyMotion(np.array([state.u_m_s]), np.array([state.w_m_s]), np.array([state.q_rad_s]))
        right = wing_loads(self._model, self._geometry(kin.right), body)
        pair = right.both_wings()
        out = self._out             # reused: publish() serialises it at once
        out.header.stamp = state.header.stamp
        out.step_index = state.step_index
        fill_wing_loads(out.total, pair)
        fill_wing_loads(out.right, right)
        fill_wing_loads(out.left, right.mirrored())
        f, m = pair.total.force_n[0], pair.total.moment_nm[0]
        w = self._wrench
        w.header.stamp = state.header.stamp
        fill_wrench_ros(w.wrench, f, m)
        out.force_x_nd = float(f[0]) / self._scales.force_n
        out.force_z_nd = float(f[2]) / self._scales.force_n
        out.moment_y_nd = float(m[1]) / self._scales.moment_nm
        return out


def main(args=None) -> int:
    return run_nodes(lambda: [AeroNode()], args)


if __name__ == "__main__":
    sys.exit(main())
