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

from insect_aero.blade_element import BodyMotion, Loads, WingLoadBreakdown, wing_geometry, wing_loads
from insect_sim.graph.contract import (DEFAULT_NAMESPACE, LOCKSTEP_QOS, TOPIC_KINEMATICS, TOPIC_LOADS, TOPIC_STATE,
                                       TOPIC_WRENCH)
from insect_sim.graph.convert import angles_from_msg, fill_wrench_ros, wing_angle_key
from insect_sim.graph.endpoints import LateSubscription, declare_required_subscribers, wait_for_named_subscribers
from insect_sim.dynamics.stepper import kinematics_time_s
from insect_sim.graph.process import run_nodes, wait_for_subscribers
from insect_sim.graph.frames import FRAME_BASE
from insect_sim.graph.sim_setup import declare_frame_prefix, declare_simulation_parameters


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
        # the load model (inflow, aero) and the time step it needs: the same setup as the
        # dynamics node's, so both integrate one model
        self._setup = declare_simulation_parameters(self)
        frame_prefix = declare_frame_prefix(self)
        self._min_subscribers = self.declare_parameter(
            "min_subscribers", 1, ParameterDescriptor(
                description="matched subscriptions of the loads topic to wait for before the first publish",
                read_only=True)).value
        self._insect = self._setup.insect
        self._system = self._setup.system
        self._model = self._system.model
        self._scales = self._setup.scales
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
        self.get_logger().info(f"aero node for {self._insect.name}: {len(self._model.strips.radius_m)} strips; "
                               f"aero {self._setup.aero}, inflow {self._setup.inflow.label}")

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
        u, w, q, reference = self._blade_element_motion(state)
        body = BodyMotion(np.array([u]), np.array([w]), np.array([q]))
        right = wing_loads(self._model, self._geometry(kin.right), body)
        pair = right.both_wings()
        out = self._out             # reused: publish() serialises it at once
        out.header.stamp = state.header.stamp
        out.step_index = state.step_index
        fill_wing_loads(out.total, pair)
        fill_wing_loads(out.right, right)
        fill_wing_loads(out.left, right.mirrored())
        f, m = pair.total.force_n[0], pair.total.moment_nm[0]
        if reference is not None:
            f, m = self._paper_total(f, m, reference, state)
            _fill_components(out.total.total, Loads(f[None, :], m[None, :]))
        wrench = self._wrench
        wrench.header.stamp = state.header.stamp
        fill_wrench_ros(wrench.wrench, f, m)
        out.force_x_nd = float(f[0]) / self._scales.force_n
        out.force_z_nd = float(f[2]) / self._scales.force_n
        out.moment_y_nd = float(m[1]) / self._scales.moment_nm
        return out


    def _blade_element_motion(self, state: BodyState):
        """(u, w, q) of the blade-element loads and the paper model's reference state x_o(t)
        (None for blade_element), as the in-process stepper takes them
        (``insect_sim.dynamics.stepper``): the state the strips see with the uniform inflow
        (``InflowShift.shifted``), x_o at the step's kinematics time with paper_derivatives."""
        u, w, q = state.u_m_s, state.w_m_s, state.q_rad_s
        system = self._system
        if system.deviation_loads is not None:
            reference = system.deviation_loads.reference(
                kinematics_time_s(system, state.step_index, self._setup.load_mode))
            return (*reference, reference)
        if system.inflow_shift is not None:
            u, w = system.inflow_shift.shifted(u, w, q)
        return u, w, q, None

    def _paper_total(self, f, m, reference, state: BodyState):
        """The pair's force and moment of paper_derivatives: the blade-element loads on the
        reference orbit plus the paper's derivatives times the deviation (``DeviationLoads.loads``);
        the per-wing and per-part fields stay the blade-element loads on the reference orbit."""
        fx, fz, my = self._system.deviation_loads.loads((f[0], f[2], m[1]), reference, state.u_m_s,
                                                        state.w_m_s, state.q_rad_s)
        f, m = f.copy(), m.copy()
        f[0], f[2], m[1] = fx, fz, my
        return f, m


def main(args=None) -> int:
    return run_nodes(lambda: [AeroNode()], args)


if __name__ == "__main__":
    sys.exit(main())
