"""Validation of disturbance requests (the injection service and scripted disturbances).

A request is a list of (name, value) pairs. Known names (:data:`REQUEST_FIELDS`, the one list:
the .srv comment, docs/interfaces.md and the error messages are checked against it):

=================== ======= ==========================================================
name                unit    meaning
=================== ======= ==========================================================
``du_nd``           U       step change of the forward velocity u
``dw_nd``           U       step change of the downward velocity w
``dq_nd``           U/c     step change of the pitch rate q
``dtheta_rad``      rad     step change of the pitch angle theta
``impulse_x_n_s``   N s     force impulse along body x (forward)
``impulse_z_n_s``   N s     force impulse along body z (down)
``impulse_m_n_m_s`` N m s   pitching-moment impulse (nose up positive)
``reset_to_trim``   0 or 1  first put the state back on the periodic (trim) orbit
=================== ======= ==========================================================

Names and finiteness are checked by :func:`insect_sim.dynamics.disturbances.check_disturbance`; on top
of that the request must be well formed (as many values as names, no repeats) and the change it
causes, computed exactly with :func:`insect_sim.dynamics.disturbances.apply_disturbance` (an impulse acts
through the body + wing mass matrix), must stay inside the linear range set by
:class:`DisturbanceLimits`. A rejected request raises :class:`DisturbanceError` whose message
says why; nothing is changed.

The limits hold in total, not only per request (:func:`check_schedule`): the changes due at one
step add up and must stay inside :class:`DisturbanceLimits`, and the deviation from the orbit
they lead to - the deviation when the request arrives plus every change pending up to that step
(a reset puts it back to zero) - must stay inside the linear range of the run status
(:data:`LINEAR_RANGE`: 0.1, 0.1, 0.1 U/c, 0.3 rad), at the request's step and at every later pending step. The growth of the
deviation between now and the step is not known in advance and is not counted. ``at_step`` is
bounded (:func:`check_at_step`): not in the past, not after ``max_steps`` of a bounded run, and
at most :data:`SCHEDULE_HORIZON_STEPS` ahead; at most :data:`MAX_PENDING` requests wait at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from insect_sim.dynamics.disturbances import DISTURBANCE_NAMES, DisturbanceError, apply_disturbance, check_disturbance
from insect_sim.dynamics.body_wing import BodyWingSystem
from insect_sim.dynamics.trajectory import DEFAULT_LIMITS as STATUS_LIMITS

#: every name a request may carry, in the documented order
REQUEST_FIELDS = DISTURBANCE_NAMES + ("reset_to_trim",)
KNOWN_FIELDS = REQUEST_FIELDS
#: how far ahead of the next step a disturbance may be scheduled in a run without max_steps
#: (1e6 steps: 15,625 wingbeats at 64 steps per wingbeat, minutes of wall time on the bus)
SCHEDULE_HORIZON_STEPS = 1_000_000
#: requests that may wait at once (each is a few hundred bytes; the bound keeps memory bounded)
MAX_PENDING = 10_000


@dataclass(frozen=True)
class DisturbanceLimits:
    """Largest accepted changes (linear range; docs/node_graph.md)."""

    velocity_nd: float = 0.05
    rate_nd: float = 0.05
    pitch_rad: float = 0.2


@dataclass(frozen=True)
class DisturbanceRequest:
    du_nd: float = 0.0
    dw_nd: float = 0.0
    dq_nd: float = 0.0
    dtheta_rad: float = 0.0
    impulse_x_n_s: float = 0.0
    impulse_z_n_s: float = 0.0
    impulse_m_n_m_s: float = 0.0
    reset_to_trim: bool = False
    description: str = ""
    #: the change of (du+, dw+, dq+, dtheta) it causes (impulses through the mass matrix)
    change_nd: tuple = (0.0, 0.0, 0.0, 0.0)


def parse_request(names, values, limits: DisturbanceLimits, system: BodyWingSystem, t_s: float,
                  description: str = "") -> DisturbanceRequest:
    """Validate (names, values) for a step at time ``t_s``; return the request or raise
    :class:`DisturbanceError`."""
    names = [str(n) for n in names]
    values = list(values)
    if len(names) != len(values):
        raise DisturbanceError(f"{len(names)} names but {len(values)} values")
    if not names:
        raise DisturbanceError(f"empty request: give at least one of {', '.join(KNOWN_FIELDS)}")
    if len(set(names)) != len(names):
        raise DisturbanceError(f"a field is given twice in {names}")
    unknown = [n for n in names if n not in REQUEST_FIELDS]
    if unknown:
        raise DisturbanceError(f"unknown name {unknown[0]!r}; accepted: {', '.join(REQUEST_FIELDS)}")
    fields = dict(zip(names, values))
    reset = fields.pop("reset_to_trim", 0.0)
    try:
        reset = float(reset)
        checked = check_disturbance(system, fields)
    except DisturbanceError:
        raise
    except (TypeError, ValueError) as exc:
        raise DisturbanceError(f"reset_to_trim must be 0 or 1: {exc}") from None
    if reset not in (0.0, 1.0):
        raise DisturbanceError(f"reset_to_trim must be 0 or 1, got {reset!r}")
    change = apply_disturbance(system, np.zeros(6), t_s, **checked)
    sc = system.scales
    change_nd = (change[0] / sc.velocity_m_s, change[1] / sc.velocity_m_s, change[2] * sc.time_s, change[3])
    _check_limits(np.asarray(change_nd), limits, "")
    return DisturbanceRequest(**checked, reset_to_trim=bool(reset), description=description,
                              change_nd=tuple(float(v) for v in change_nd))


_LABELS = ("velocity change |du|", "velocity change |dw|", "pitch-rate change |dq|", "pitch change |dtheta|")
_LIMIT_PARAMETERS = "(parameters max_velocity_disturbance_nd, max_rate_disturbance_nd, max_pitch_disturbance_rad)"


def _bounds(limits: DisturbanceLimits) -> np.ndarray:
    return np.array([limits.velocity_nd, limits.velocity_nd, limits.rate_nd, limits.pitch_rad])


def _check_limits(change_nd: np.ndarray, limits: DisturbanceLimits, context: str,
                  source: str = _LIMIT_PARAMETERS) -> None:
    for label, size, limit in zip(_LABELS, np.abs(change_nd), _bounds(limits)):
        if size > limit:
            raise DisturbanceError(f"{label} = {size:.3g}{context} exceeds the linear-range limit {limit:g} "
                                      + source)


def check_at_step(at_step: int, next_step: int, max_steps: int) -> None:
    """Raise :class:`DisturbanceError` unless ``next_step <= at_step`` and the step is inside the
    run (``max_steps`` > 0) or within :data:`SCHEDULE_HORIZON_STEPS` of the next step."""
    if at_step < next_step:
        raise DisturbanceError(f"at_step {at_step} is not in the future (the next step is {next_step})")
    if max_steps and at_step > max_steps:
        raise DisturbanceError(f"at_step {at_step} is after the end of the run (max_steps {max_steps})")
    if at_step > next_step + SCHEDULE_HORIZON_STEPS:
        raise DisturbanceError(f"at_step {at_step} is more than {SCHEDULE_HORIZON_STEPS} steps ahead of the "
                                  f"next step {next_step}")


#: the deviation a schedule may lead to: the linear range of the run status (insect_sim.dynamics.trajectory;
#: beyond it the status turns "nonlinear"), wider than a disturbance's own limits so that a
#: full-size disturbance is still accepted from a state a rounding error off the orbit
LINEAR_RANGE = DisturbanceLimits(STATUS_LIMITS.linear_velocity_nd, STATUS_LIMITS.linear_rate_nd,
                                 STATUS_LIMITS.linear_theta_rad)


def check_schedule(schedule: dict, at_step: int, request: DisturbanceRequest, deviation_nd,
                   limits: DisturbanceLimits, linear_range: DisturbanceLimits = LINEAR_RANGE) -> None:
    """Raise :class:`DisturbanceError` if ``request`` added at ``at_step`` to ``schedule``
    ({step: [DisturbanceRequest, ...]} of the pending requests, in the order they apply) would
    carry the sum of the changes due at a step beyond ``limits``, or the deviation from the orbit
    they lead to (from ``deviation_nd`` now) beyond ``linear_range``."""
    if sum(len(v) for v in schedule.values()) >= MAX_PENDING:
        raise DisturbanceError(f"{MAX_PENDING} requests are already pending")
    deviation = np.array(deviation_nd, dtype=float).reshape(4)
    for step in sorted(set(schedule) | {at_step}):
        due = list(schedule.get(step, ())) + ([request] if step == at_step else [])
        resets = [i for i, r in enumerate(due) if r.reset_to_trim]
        # a reset puts the state back on the orbit: what counts is what follows the last one
        after = due[resets[-1]:] if resets else due
        step_sum = np.sum([r.change_nd for r in after], axis=0)
        deviation = (np.zeros(4) if resets else deviation) + step_sum
        if step < at_step:
            continue
        _check_limits(step_sum, limits, f" (sum of the {len(after)} requests due at step {step})")
        _check_limits(deviation, linear_range, f" (deviation from the orbit at step {step}: the deviation "
                                               "now plus the changes pending up to that step)",
                      "(the linear range of the run status, insect_sim.dynamics.trajectory)")


def apply_request(system: BodyWingSystem, state, t_s: float, request: DisturbanceRequest,
                  trim_state) -> np.ndarray:
    """The state after ``request`` (validated) at time ``t_s``; ``trim_state`` is the periodic-orbit
    state at this step's phase (used when ``reset_to_trim``)."""
    y = np.array(trim_state if request.reset_to_trim else state, dtype=float)
    return apply_disturbance(system, y, t_s, request.du_nd, request.dw_nd, request.dq_nd,
                             request.dtheta_rad, request.impulse_x_n_s, request.impulse_z_n_s,
                             request.impulse_m_n_m_s)
