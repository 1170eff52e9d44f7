"""Validation of disturbance requests (the injection service and scripted disturbances).

A request is a list of (name, value) pairs. Known names:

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
:class:`DisturbanceLimits`. A rejected request raises
:class:`~insect_sim.dynamics.disturbances.DisturbanceError` (the one error type of every
disturbance parser) whose message says why; nothing is changed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from insect_sim.dynamics.disturbances import DISTURBANCE_NAMES, DisturbanceError, apply_disturbance, check_disturbance
from insect_sim.dynamics.body_wing import BodyWingSystem

KNOWN_FIELDS = DISTURBANCE_NAMES + ("reset_to_trim",)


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
    fields = dict(zip(names, values))
    reset = fields.pop("reset_to_trim", 0.0)
    try:
        reset = float(reset)
        checked = check_disturbance(system, fields)
    except DisturbanceError:
        raise
    except (TypeError, ValueError) as exc:
        raise DisturbanceError(str(exc)) from None
    if reset not in (0.0, 1.0):
        raise DisturbanceError(f"reset_to_trim must be 0 or 1, got {reset!r}")
    change = apply_disturbance(system, np.zeros(6), t_s, **checked)
    sc = system.scales
    du, dw, dq = abs(change[0]) / sc.velocity_m_s, abs(change[1]) / sc.velocity_m_s, abs(change[2]) * sc.time_s
    for label, size, limit in (("velocity change |du|", du, limits.velocity_nd),
                               ("velocity change |dw|", dw, limits.velocity_nd),
                               ("pitch-rate change |dq|", dq, limits.rate_nd),
                               ("pitch change |dtheta|", abs(change[3]), limits.pitch_rad)):
        if size > limit:
            raise DisturbanceError(f"{label} = {size:.3g} exceeds the linear-range limit {limit:g} "
                                      "(parameters max_velocity_disturbance_nd, max_rate_disturbance_nd, "
                                      "max_pitch_disturbance_rad)")
    return DisturbanceRequest(**checked, reset_to_trim=bool(reset), description=description)


def apply_request(system: BodyWingSystem, state, t_s: float, request: DisturbanceRequest,
                  trim_state) -> np.ndarray:
    """The state after ``request`` (validated) at time ``t_s``; ``trim_state`` is the periodic-orbit
    state at this step's phase (used when ``reset_to_trim``)."""
    y = np.array(trim_state if request.reset_to_trim else state, dtype=float)
    return apply_disturbance(system, y, t_s, request.du_nd, request.dw_nd, request.dq_nd,
                             request.dtheta_rad, request.impulse_x_n_s, request.impulse_z_n_s,
                             request.impulse_m_n_m_s)
