"""Aero node: wing kinematics of step k + body state of step k -> aerodynamic loads of step k.

A thin adapter over the two stages of :func:`insect_aero.blade_element.right_wing_loads`
(``wing_geometry`` then ``right_wing_load_array``, the same arithmetic as the in-process coupled
scheme): messages are paired by ``step_index`` so arrival order does not matter. The lock-step
messages are read and written as bytes through flat CDR layouts (graph/cdr.py), the same bytes
the rmw serializer writes, without Python message objects. The wing pair's total goes out as geometry_msgs/WrenchStamped on ``/insect/aero_wrench``
(base_link, REP 103; the dynamics node steps with it), and the full breakdown (total, per wing,
translational / rotational / added-mass parts, paper axes) on ``/insect/aero_loads``.
"""

from __future__ import annotations

import sys

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from insect_msgs.msg import AeroLoads, BodyState, WingKinematics

from insect_aero.blade_element import (WingLoadBreakdown, breakdown_from_array, pair_longitudinal_loads_one,
                                       right_wing_load_array, wing_geometry, wing_model)
from insect_aero.insects import load_insect
from insect_aero.nondim import reference_scales
from insect_sim.graph.contract import (LOCKSTEP_QOS, TOPIC_KINEMATICS, TOPIC_LOADS, TOPIC_STATE,
                                       TOPIC_WRENCH)
from insect_sim.graph.cdr import FlatLayout
from insect_sim.graph.contract import WING_STATE_FIELDS
from insect_sim.graph.convert import angles_from_values, wrench_values_ros
from insect_sim.graph.endpoints import LateSubscription, declare_required_subscribers, wait_for_named_subscribers
from insect_sim.graph.process import parameter_value, run_nodes, wait_for_subscribers
from insect_sim.graph.sim_setup import declare_insect


#: phases whose geometry is kept (a wingbeat has steps_per_wingbeat of them)
GEOMETRY_CACHE_SIZE = 8192


#: the parts of a breakdown in the order of insect_msgs/WingLoads
_PARTS = ("total", "translational", "rotational", "added_mass")


def wing_loads_values(b: WingLoadBreakdown) -> list[float]:
    """The values of an insect_msgs/WingLoads (sample 0 of ``b``) in message order: per part
    force x, y, z then moment x, y, z."""
    out: list[float] = []
    for part in _PARTS:
        loads = getattr(b, part)
        out += loads.force_n[0].tolist()
        out += loads.moment_nm[0].tolist()
    return out


def wrench_values(loads: np.ndarray) -> list[float]:
    """The pair's total wrench in REP 103 base_link (force x, y, z, torque x, y, z) from the
    right wing's load array (1, 21): the longitudinal loads (:func:`pair_longitudinal_loads_one`,
    bit-identical to ``both_wings().total``) with the lateral ones zero (the mirror image cancels
    them exactly), y and z with their signs flipped (paper axes -> REP 103)."""
    fx, fz, my = pair_longitudinal_loads_one(loads)
    return wrench_values_ros((fx, 0.0, fz), (0.0, my, 0.0))


def breakdown_values(loads: np.ndarray, scales) -> list[float]:
    """The AeroLoads values after the step index, from the right wing's load array (1, 21):
    total, right and left wing loads (paper axes), then the non-dimensional longitudinal loads."""
    right = breakdown_from_array(loads)
    pair = right.both_wings()
    f, m = pair.total.force_n[0], pair.total.moment_nm[0]
    return [*wing_loads_values(pair), *wing_loads_values(right), *wing_loads_values(right.mirrored()),
            float(f[0]) / scales.force_n, float(f[2]) / scales.force_n, float(m[1]) / scales.moment_nm]


class AeroNode(Node):
    def __init__(self, **kwargs):
        super().__init__("aero", **kwargs)
        insect_name = declare_insect(self)
        self._min_subscribers = self.declare_parameter(
            "min_subscribers", 1, ParameterDescriptor(
                description="matched subscriptions of the loads topic to wait for before the first publish",
                read_only=True)).value
        with parameter_value("insect"):
            self._insect = load_insect(insect_name)
        self._model = wing_model(self._insect)
        self._scales = reference_scales(self._insect)
        # the lock-step messages as bytes (graph/cdr.py FlatLayout): no message objects on the path
        self._kin_layout, self._state_layout = FlatLayout(WingKinematics), FlatLayout(BodyState)
        self._loads_layout, self._wrench_layout = FlatLayout(AeroLoads), FlatLayout(WrenchStamped)
        kin, state = self._kin_layout.index, self._state_layout.index
        self._kin_step = kin("step_index")
        self._kin_right = [kin(f"right.{field}") for field, _attr in WING_STATE_FIELDS]
        self._state_fields = [state(p) for p in ("header.stamp.sec", "header.stamp.nanosec", "step_index",
                                                 "u_m_s", "w_m_s", "q_rad_s")]
        self._pending_kin: dict[int, tuple[float, ...]] = {}
        self._geometry_cache: dict[tuple, object] = {}
        self._pending_state: dict[int, list] = {}
        self._pub = self.create_publisher(AeroLoads, TOPIC_LOADS, LOCKSTEP_QOS)
        # the total of the wing pair in ROS conventions: what the dynamics node steps with (a
        # small message; deserialising the full breakdown cost the dynamics node ~0.35 ms a step)
        self._pub_wrench = self.create_publisher(WrenchStamped, TOPIC_WRENCH, LOCKSTEP_QOS)
        # by name, not only by count: another subscriber on the domain must not stand in for ours
        self._required = declare_required_subscribers(self, [f"{TOPIC_WRENCH}=dynamics"])
        self._subs = (LateSubscription(self, WingKinematics, TOPIC_KINEMATICS, self._on_kinematics, LOCKSTEP_QOS,
                                       raw=True),
                      LateSubscription(self, BodyState, TOPIC_STATE, self._on_state, LOCKSTEP_QOS, raw=True))
        self._ready = False
        self.get_logger().info(f"aero node for {self._insect.name}: {len(self._model.strips.radius_m)} strips")

    def _on_kinematics(self, data: bytes) -> None:
        values = self._kin_layout.decode(data)
        step = values[self._kin_step]
        self._pending_kin[step] = tuple(values[i] for i in self._kin_right)
        self._try(step)

    def _on_state(self, data: bytes) -> None:
        values = self._state_layout.decode(data)
        sec, nanosec, step, u, w, q = (values[i] for i in self._state_fields)
        self._pending_state[step] = [sec, nanosec, step, u, w, q]
        self._try(step)

    def _try(self, step: int) -> None:
        right = self._pending_kin.get(step)
        state = self._pending_state.get(step)
        if right is None or state is None:
            return
        del self._pending_kin[step], self._pending_state[step]
        if not self._ready:
            # the dynamics node (and a recorder) on the wrench; only a recorder on the breakdown
            wait_for_subscribers(self, [(self._pub_wrench, self._min_subscribers),
                                        (self._pub, self._min_subscribers - 1)], timeout_s=30.0)
            publishers = {TOPIC_WRENCH: self._pub_wrench, TOPIC_LOADS: self._pub}
            for why in wait_for_named_subscribers(self, publishers, self._required, 30.0):
                self.get_logger().error(f"not matched: {why}")
            self._ready = True
        sec, nanosec, _step, u, w, q = state
        loads = self.compute(right, u, w, q)
        # the wrench first: it is what the dynamics node waits for
        self._pub_wrench.publish(self._wrench_layout.encode([sec, nanosec, "base_link",
                                                             *wrench_values(loads)]))
        if self._pub.get_subscription_count():        # the breakdown only for a listener
            self._pub.publish(self._loads_layout.encode([sec, nanosec, "body", step,
                                                         *breakdown_values(loads, self._scales)]))

    def _geometry(self, right: tuple[float, ...]):
        """Stage (a) of the loads (body-motion independent) for these wing angles, cached by
        their exact values: the kinematics node sends the same floats for a phase every wingbeat
        (the result is the one :func:`right_wing_loads` computes, bit for bit)."""
        geometry = self._geometry_cache.get(right)
        if geometry is None:
            geometry = wing_geometry(self._model, angles_from_values(right))
            if len(self._geometry_cache) < GEOMETRY_CACHE_SIZE:
                self._geometry_cache[right] = geometry
        return geometry

    def compute(self, right: tuple[float, ...], u: float, w: float, q: float) -> np.ndarray:
        """The right wing's load array (1, 21) (:func:`right_wing_load_array`) for the wing
        angles ``right`` (WingAngles order) and the body motion u, w (m/s), q (rad/s)."""
        motion = np.array([[1.0, u, w, q, 0.0, 0.0, 0.0]])
        return right_wing_load_array(self._model, self._geometry(right), motion)


def main(args=None) -> int:
    return run_nodes(lambda: [AeroNode()], args)


if __name__ == "__main__":
    sys.exit(main())
