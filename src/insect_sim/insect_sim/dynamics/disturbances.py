"""Disturbances applied by the dynamics node at a defined step (and by the in-process runs).

Step changes du+, dw+, dq+ (non-dimensional, U and U/c) and dtheta (rad) are added to the state.
Impulses (force impulse J_x, J_z in N s at the body centre of mass, body axes, and a pitching
impulse J_m in N m s) change the generalised momenta of the body + wing system: with the wing
motion relative to the body prescribed, the velocity jump is
    delta(u, w, q) = M(t_k)^-1 (J_x, J_z, J_m),
M(t_k) the 3x3 mass matrix of :mod:`insect_sim.dynamics.body_wing` at the step's wingbeat phase (total
mass m_bd + 2 m_wg, the wings' first moment and the pitch inertia of body + wings about the body
CM) -- not J/m_bd, J_m/I_y alone: the wings share the impulse and couple translation and pitch.
Position and attitude do not jump.
"""

from __future__ import annotations

import math

import numpy as np

from insect_sim.dynamics.body_wing import BodyWingSystem

DISTURBANCE_NAMES = ("du_nd", "dw_nd", "dq_nd", "dtheta_rad", "impulse_x_n_s", "impulse_z_n_s",
                     "impulse_m_n_m_s")
#: beyond these a "disturbance" is not a disturbance of hover (|du+| = 1 is the flapping speed)
MAX_STEP_ND = 1.0
MAX_THETA_RAD = math.pi / 2


class DisturbanceError(ValueError):
    """A disturbance that is non-finite, unknown or out of range (the state is left unchanged)."""


def check_disturbance(system: BodyWingSystem, values: dict) -> dict:
    out = {}
    for name, v in values.items():
        if name not in DISTURBANCE_NAMES:
            raise DisturbanceError(f"unknown disturbance {name!r}; accepted: {', '.join(DISTURBANCE_NAMES)}")
        try:
            v = float(v)
        except (TypeError, ValueError):
            raise DisturbanceError(f"{name} must be a number, got {v!r}") from None
        if not math.isfinite(v):
            raise DisturbanceError(f"{name} must be finite, got {v!r}")
        out[name] = v
    for name in ("du_nd", "dw_nd", "dq_nd"):
        if abs(out.get(name, 0.0)) > MAX_STEP_ND:
            raise DisturbanceError(f"{name} = {out[name]} is out of range (|{name}| <= {MAX_STEP_ND})")
    if abs(out.get("dtheta_rad", 0.0)) > MAX_THETA_RAD:
        raise DisturbanceError(f"dtheta_rad = {out['dtheta_rad']} is out of range (<= pi/2)")
    sc = system.scales
    # an impulse larger than the momentum m U (or I U/c for the moment) is not a disturbance
    lim_f = system.mass_total_kg * sc.velocity_m_s * MAX_STEP_ND
    lim_m = system.body_inertia_kg_m2 / sc.time_s * 10.0
    for name, lim in (("impulse_x_n_s", lim_f), ("impulse_z_n_s", lim_f), ("impulse_m_n_m_s", lim_m)):
        if abs(out.get(name, 0.0)) > lim:
            raise DisturbanceError(f"{name} = {out[name]:.3g} is out of range (|{name}| <= {lim:.3g}, "
                                   f"the scale m U or 10 I_y U/c of this insect)")
    return out


def apply_disturbance(system: BodyWingSystem, state, t_s: float, du_nd: float = 0.0,
                      dw_nd: float = 0.0, dq_nd: float = 0.0, dtheta_rad: float = 0.0,
                      impulse_x_n_s: float = 0.0, impulse_z_n_s: float = 0.0,
                      impulse_m_n_m_s: float = 0.0) -> np.ndarray:
    """New state (6,) = ``state`` (SI) at time ``t_s`` with the disturbance applied; raises
    :class:`DisturbanceError` (and changes nothing) for a bad value."""
    vals = check_disturbance(system, dict(du_nd=du_nd, dw_nd=dw_nd, dq_nd=dq_nd, dtheta_rad=dtheta_rad,
                                          impulse_x_n_s=impulse_x_n_s, impulse_z_n_s=impulse_z_n_s,
                                          impulse_m_n_m_s=impulse_m_n_m_s))
    y = np.array(state, dtype=float).reshape(6)
    if not np.all(np.isfinite(y)):
        raise DisturbanceError("state is not finite")
    sc = system.scales
    y[0] += sc.velocity_si(vals["du_nd"])
    y[1] += sc.velocity_si(vals["dw_nd"])
    y[2] += sc.rate_si(vals["dq_nd"])
    y[3] += vals["dtheta_rad"]
    j = np.array([vals["impulse_x_n_s"], vals["impulse_z_n_s"], vals["impulse_m_n_m_s"]])
    if np.any(j != 0.0):
        y[:3] += np.linalg.solve(system.mass_matrix(t_s), j)
    return y


def parse_disturbance(text: str) -> dict:
    """'du=0.01,dtheta=0.05,impulse_x=1e-7' -> {'du_nd': 0.01, ...} (short names accepted)."""
    aliases = {"du": "du_nd", "dw": "dw_nd", "dq": "dq_nd", "dtheta": "dtheta_rad",
               "impulse_x": "impulse_x_n_s", "impulse_z": "impulse_z_n_s", "impulse_m": "impulse_m_n_m_s",
               "jx": "impulse_x_n_s", "jz": "impulse_z_n_s", "jm": "impulse_m_n_m_s"}
    out = {}
    for part in filter(None, (p.strip() for p in text.split(","))):
        if "=" not in part:
            raise DisturbanceError(f"disturbance {part!r} must be NAME=VALUE")
        k, v = (s.strip() for s in part.split("=", 1))
        name = aliases.get(k, k)
        if name not in DISTURBANCE_NAMES:
            raise DisturbanceError(f"unknown disturbance {k!r}; accepted: {', '.join(sorted(aliases))} "
                                   f"or {', '.join(DISTURBANCE_NAMES)}")
        if name in out:
            raise DisturbanceError(f"disturbance {k!r} given twice")
        try:
            out[name] = float(v)
        except ValueError:
            raise DisturbanceError(f"{k} must be a number, got {v!r}") from None
    return out
