"""The closed loop in the wingbeat-resolved simulation: the wing angles of a step under the
controls of the flight controller, and the in-process run of the node graph with the
controller on (kinematics -> aero -> dynamics, plus the flight controller once per wingbeat).

One implementation: the kinematics node calls :func:`controlled_wingbeat_angles`, the
flight-controller node calls
:func:`insect_stability.control_law.control_update` on the body state of each wingbeat's first
step, and :func:`run_closed_loop` calls the same functions in the order the graph runs them, so
the bus run equals it (tested to 1e-12).

The angles under control are computed a wingbeat at a time (one call, the same in the node and
in-process): the sample times reduced to one wingbeat (as the open loop,
:func:`insect_sim.dynamics.stepper.kinematics_time_s`) plus one period, with the controls of the
previous, this and the next wingbeat as wingbeats 0, 1, 2 of
:func:`insect_aero.kinematics.controlled_wing_angles`. The controller-off graph does not come
here at all (its kinematics are those of the open loop, bit for bit).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from insect_aero.blade_element import pair_longitudinal_loads, right_wing_load_array, wing_geometry
from insect_aero.wing_frames import wing_frames
from insect_aero.kinematics import ZERO_CONTROL, ControlInputs, WingAngles, controlled_wing_angles, wing_angles
from insect_stability.control_law import ControlLaw, ControlOutput, control_update, initial_memory, startup_outputs

from .body_wing import BodyWingSystem
from .disturbance_requests import DisturbanceRequest, apply_request
from .orbit import PeriodicOrbit
from .stepper import AeroSample, advance, aero_sample, kinematics_time_s, strip_inputs
from .trajectory import StatusMonitor


def wingbeat_sample_times(system: BodyWingSystem, strategy: str) -> np.ndarray:
    """The sample times of one wingbeat's steps, reduced to the first wingbeat
    (:func:`kinematics_time_s`) plus one period: wingbeat 1 of a three-wingbeat window."""
    return system.kinematics.period_s + np.array([kinematics_time_s(system, i, strategy)
                                                  for i in range(system.steps_per_wingbeat)])


def model_aero_sample(system: BodyWingSystem, angles: WingAngles, y, step: int, strategy: str) -> AeroSample:
    """The loads of step ``step`` under the system's load model, as the aero node computes them
    (``AeroNode.model_loads``): with paper_derivatives :func:`aero_sample` at the reference orbit
    x_o(t) of the step's kinematics time plus the paper's derivatives times the deviation
    (``DeviationLoads.loads``); otherwise the blade-element loads at what the strips see
    (:func:`insect_sim.dynamics.stepper.strip_inputs`: the uniform inflow's shifted body velocity,
    the local inflow's per-strip air), :func:`aero_sample` itself without an inflow."""
    dl = system.deviation_loads
    u, w, q = float(y[0]), float(y[1]), float(y[2])
    if dl is not None:
        reference = dl.reference(kinematics_time_s(system, step, strategy))
        base = aero_sample(system, angles, reference, breakdown=False)
        fx, fz, my = dl.loads(base.as_tuple(), reference, u, w, q)
        return AeroSample(base.t_s, float(fx), float(fz), float(my))
    u, w, air = strip_inputs(system, float(angles.stroke[0]), float(angles.stroke_rate[0]), u, w, q)
    if air is None:
        return aero_sample(system, angles, (u, w, q), breakdown=False)
    geometry = wing_geometry(system.model, angles, wing_frames(angles, system.kinematics.stroke_plane_angle_rad))
    fx, fz, my = pair_longitudinal_loads(right_wing_load_array(
        system.model, geometry, np.array([[1.0, u, w, q, 0.0, 0.0, 0.0]]), air))
    return AeroSample(float("nan"), float(fx[0]), float(fz[0]), float(my[0]))


def controlled_wingbeat_angles(system: BodyWingSystem, wingbeat: int, strategy: str,
                               controls: Mapping[int, ControlInputs]) -> WingAngles:
    """Wing angles of the steps of ``wingbeat`` (N samples) with ``controls[k]`` the control of
    wingbeat k (k < 0: the trim): the previous, this and the next wingbeat's controls as
    wingbeats 0, 1, 2 of :func:`controlled_wing_angles` at :func:`wingbeat_sample_times`.
    Raises KeyError if the control of this or the next wingbeat is missing (the blend that
    closes a wingbeat already moves toward the next one's control)."""
    prev = controls[wingbeat - 1] if wingbeat > 0 else ZERO_CONTROL
    return controlled_wing_angles(system.kinematics, (prev, controls[wingbeat], controls[wingbeat + 1]),
                                  wingbeat_sample_times(system, strategy))


@dataclass(frozen=True)
class ClosedLoopRun:
    """The in-process run: states (K+1, 6) SI and deviations (K+1, 4) from the orbit at every
    step, the controller's outputs (one per wingbeat, by the wingbeat they apply to), and how
    the run ended."""

    states: np.ndarray
    deviation_nd: np.ndarray
    outputs: tuple[ControlOutput, ...]
    diverged_at_step: int | None

    def stroboscopic(self, steps_per_wingbeat: int) -> np.ndarray:
        """Deviations at the start of every wingbeat (W, 4)."""
        return self.deviation_nd[::steps_per_wingbeat]

    def controls(self) -> np.ndarray:
        """(W, 4) the inputs applied to wingbeat 0, 1, ... (rad)."""
        return np.array([o.control.as_array() for o in sorted(self.outputs, key=lambda o: o.wingbeat_index)])


def run_closed_loop(system: BodyWingSystem, orbit: PeriodicOrbit, law: ControlLaw | None, steps: int,
                    strategy: str, due: Mapping[int, list[DisturbanceRequest]] | None = None) -> ClosedLoopRun:
    """The node graph's run in-process from the orbit's phase-0 state: at step k the due
    disturbances, the deviation check (StatusMonitor, as the dynamics node), at a wingbeat's
    first step the law's update, the kinematics under the controls, the loads, RK4. ``law``
    None: the open loop (the kinematics of the trim, as the graph without the controller)."""
    n = system.steps_per_wingbeat
    dt = system.dt_s
    due = due or {}
    monitor = StatusMonitor(system.scales, 1, orbit.samples_nd[:-1])
    active = np.array([True])
    y = np.array(orbit.samples[0], dtype=float)
    controls: dict[int, ControlInputs] = {}
    outputs: list[ControlOutput] = []
    memory = None if law is None else initial_memory(law)
    states, devs = [], []
    diverged = None

    def emit(out: ControlOutput) -> None:
        controls[out.wingbeat_index] = out.control
        outputs.append(out)

    if law is not None:
        for out in startup_outputs(law):
            emit(out)
    for k in range(steps + 1):
        for req in due.get(k, ()):
            y = apply_request(system, y, k * dt, req, orbit.samples[k % n])
        dev, bad = monitor.check(k, y[None, :], active)
        states.append(y.copy())
        devs.append(dev[0])
        if bad[0]:
            diverged = k
            break
        if k == steps:
            break
        if law is not None and k % n == 0:
            memory, out = control_update(law, memory, k // n, dev[0])
            emit(out)
        if law is None:
            angles = wing_angles(system.kinematics, kinematics_time_s(system, k, strategy))
        else:
            if k % n == 0:
                beat = controlled_wingbeat_angles(system, k // n, strategy, controls)
            angles = beat.at(k % n)
        y = advance(system, y, model_aero_sample(system, angles, y, k, strategy), k * dt, dt)
    return ClosedLoopRun(np.array(states), np.array(devs), tuple(outputs), diverged)


#: the order of the scripted step disturbances of :func:`every_n_wingbeats`
DISTURBANCE_NAMES = ("du_nd", "dw_nd", "dq_nd", "dtheta_rad")


def every_n_wingbeats(system: BodyWingSystem, wingbeats: int, amplitude: float, every: int = 50,
                      first: int = 5) -> dict[int, list[DisturbanceRequest]]:
    """A step disturbance of ``amplitude`` at the first step of wingbeats first, first + every,
    ... below ``wingbeats``: u, w, q, theta in turn (issue 12 item 5's scenario)."""
    from .disturbance_requests import DisturbanceLimits, parse_request
    n = system.steps_per_wingbeat
    return {j * n: [parse_request([DISTURBANCE_NAMES[i % 4]], [amplitude], DisturbanceLimits(), system,
                                  j * n * system.dt_s)]
            for i, j in enumerate(range(first, wingbeats, every))}


def decay_ratios(x: np.ndarray, starts, settle: int = 45, window: int = 5) -> np.ndarray:
    """Per disturbance at wingbeat j: max |x| over wingbeats j + settle .. j + settle + window
    over max |x| over j .. j + window (x the stroboscopic deviations)."""
    return np.array([np.max(np.abs(x[j + settle:j + settle + window])) / np.max(np.abs(x[j:j + window]))
                     for j in starts])
