"""Wing kinematics node: publishes the prescribed wing angles, rates and accelerations of every
step on ``wing_kinematics`` (relative: in the node's namespace, ``/insect`` unless ``__ns`` is remapped).

The motion is prescribed (it does not depend on the body state), so the node runs ``lead_steps``
ahead of the simulated clock: when ``/clock`` reaches step k it publishes every step up to
k + lead (the first ``/clock``, from the dynamics node once the whole graph is matched, releases
steps 0 .. lead). Content is a pure function of the step index
(:func:`insect_aero.kinematics.wing_angles` at :func:`insect_sim.dynamics.stepper.kinematics_time_s`), so
the pipelining changes timing, never values.

With ``controlled`` (the flight controller on) the angles are those of
:func:`insect_sim.dynamics.closed_loop.controlled_wingbeat_angles`, a wingbeat at a time, under
the controls received on ``/insect/flight_control``; a step is published only once the controls
of its wingbeat and the next one are in, so the values do not depend on timing either.
"""

from __future__ import annotations

import sys

import numpy as np

from rcl_interfaces.msg import IntegerRange, ParameterDescriptor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from insect_aero.kinematics import wing_angles, wingbeat_phase
from insect_sim.graph.contract import (DEFAULT_NAMESPACE, LOCKSTEP_QOS, TOPIC_CLOCK, TOPIC_CONTROL, TOPIC_KINEMATICS,
                                       WING_STATE_FIELDS)
from insect_sim.graph.endpoints import LateSubscription, declare_required_subscribers, wait_for_named_subscribers
from insect_sim.graph.process import run_nodes, wait_for_subscribers
from insect_msgs.msg import FlightControl, WingKinematics

from insect_aero.kinematics import ControlInputs
from insect_sim.dynamics.closed_loop import controlled_wingbeat_angles
from insect_sim.dynamics.stepper import kinematics_time_s, load_sample_time
from insect_sim.graph.cdr import FlatLayout
from insect_sim.graph.convert import stamp_parts
from insect_sim.graph.sim_setup import declare_simulation_parameters


class KinematicsNode(Node):
    def __init__(self, **kwargs):
        # in /insect unless told otherwise (``-r __ns:=/hf`` on the command line wins)
        super().__init__("wing_kinematics", **{"namespace": DEFAULT_NAMESPACE, **kwargs})
        # the trim kinematics (of the inflow model); the loads are the aero node's
        self.setup = declare_simulation_parameters(self, loads=False)
        self._lead = self.declare_parameter(
            "lead_steps", 2, ParameterDescriptor(
                description="steps published ahead of /clock (pipelining; values are unaffected)",
                integer_range=[IntegerRange(from_value=1, to_value=64, step=1)], read_only=True)).value
        self._min_subscribers = self.declare_parameter(
            "min_subscribers", 1, ParameterDescriptor(
                description="matched subscriptions to wait for before the first publish", read_only=True)).value
        # the run's last step: no message is published past it, so how many lead messages a
        # recording catches does not depend on when the graph is stopped
        self._max_steps = self.declare_parameter(
            "max_steps", 0, ParameterDescriptor(
                description="last step published (the dynamics node's max_steps; 0: no end)",
                integer_range=[IntegerRange(from_value=0, to_value=2**62, step=1)], read_only=True)).value
        # by name, not only by count: another subscriber on the domain must not stand in for ours
        self._required = declare_required_subscribers(self, [f"{TOPIC_KINEMATICS}=aero"])
        self._pub = self.create_publisher(WingKinematics, TOPIC_KINEMATICS, LOCKSTEP_QOS)
        self._controlled = self.declare_parameter("controlled", False, ParameterDescriptor(
            description=f"apply the flight controller's inputs from {TOPIC_CONTROL} (false: the trim "
                        "kinematics)", read_only=True)).value
        self._next_step = 0
        self._last_wanted = -1
        self._batch: dict[int, bytes] = {}
        # the lock-step messages as bytes (graph/cdr.py FlatLayout): no message objects on the path
        self._layout, self._clock_layout = FlatLayout(WingKinematics), FlatLayout(Clock)
        self._controls: dict[int, ControlInputs] = {}
        if self._controlled:
            self._sub_control = LateSubscription(self, FlightControl, TOPIC_CONTROL, self._on_control, LOCKSTEP_QOS)
        self._sub_clock = LateSubscription(self, Clock, TOPIC_CLOCK, self._on_clock, LOCKSTEP_QOS, raw=True)

    def _publish_until(self, last_step: int) -> None:
        if self._max_steps:
            last_step = min(last_step, self._max_steps)
        self._last_wanted = max(self._last_wanted, last_step)
        while self._next_step <= self._last_wanted:
            if self._next_step not in self._batch:
                if not self._controlled:
                    self._prepare_batch(self._next_step)
                elif not self._prepare_controlled(self._next_step // self.setup.system.steps_per_wingbeat):
                    return      # waiting for a control: _on_control goes on
            self._pub.publish(self._batch.pop(self._next_step))
            self._next_step += 1

    def _prepare_batch(self, first: int, size: int = 256) -> None:
        """Messages of steps first .. first+size-1, built ahead of time (off the critical
        path of the step they belong to)."""
        s = self.setup
        dt = s.system.dt_s
        steps = np.arange(first, first + size)
        t_sample = np.array([load_sample_time(k * dt, dt, s.load_mode) for k in steps.tolist()])
        # the angles at the sample time reduced to the first wingbeat (the same floats every
        # wingbeat); each computed alone, as the in-process loop does, so the values agree exactly
        angles = [wing_angles(s.system.kinematics, kinematics_time_s(s.system, k, s.load_mode))
                  for k in steps.tolist()]
        phase = wingbeat_phase(s.system.kinematics, t_sample)
        for i, k in enumerate(steps.tolist()):
            wing = [float(getattr(angles[i], attr)[0]) for _field, attr in WING_STATE_FIELDS]
            # WingKinematics in message order: header, indices, phase, time, right and left wing
            self._batch[k] = self._layout.encode([*stamp_parts(k * dt), "body", k, k // s.system.steps_per_wingbeat,
                                                  float(phase[i]), float(t_sample[i]), *wing, *wing])

    def _prepare_controlled(self, wingbeat: int) -> bool:
        """The messages of the steps of ``wingbeat`` under control, if its controls are in."""
        try:
            angles = controlled_wingbeat_angles(self.setup.system, wingbeat, self.setup.load_mode, self._controls)
        except KeyError:
            return False
        s = self.setup
        n, dt = s.system.steps_per_wingbeat, s.system.dt_s
        for i in range(n):
            k = wingbeat * n + i
            t_sample = load_sample_time(k * dt, dt, s.load_mode)
            phase = float(wingbeat_phase(s.system.kinematics, np.array([t_sample]))[0])
            wing = [float(getattr(angles, attr)[i]) for _field, attr in WING_STATE_FIELDS]
            self._batch[k] = self._layout.encode([*stamp_parts(k * dt), "body", k, wingbeat, phase, float(t_sample),
                                                  *wing, *wing])
        self._controls.pop(wingbeat - 2, None)
        return True

    def _on_control(self, msg: FlightControl) -> None:
        self._controls[msg.wingbeat_index] = ControlInputs(msg.stroke_amplitude_rad, msg.mean_stroke_rad,
                                                           msg.alpha_equal_rad, msg.alpha_differential_rad)
        if self._last_wanted >= 0:
            self._publish_until(self._last_wanted)

    def _on_clock(self, data: bytes) -> None:
        if self._next_step == 0 and not wait_for_subscribers(self, [(self._pub, self._min_subscribers)], 30.0):
            self.get_logger().error(f"fewer than {self._min_subscribers} subscribers on {self._pub.topic_name}")
        if self._next_step == 0:
            for why in wait_for_named_subscribers(self, [self._pub], self._required, 30.0):
                self.get_logger().error(f"not matched: {why}")
        sec, nanosec = self._clock_layout.decode(data)
        t = sec + nanosec * 1e-9
        step = int(round(t / self.setup.system.dt_s))
        self._publish_until(step + self._lead)


def main(args=None) -> int:
    return run_nodes(lambda: [KinematicsNode()], args)


if __name__ == "__main__":
    sys.exit(main())
