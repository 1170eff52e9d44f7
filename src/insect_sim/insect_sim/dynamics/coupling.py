"""The step-synchronous coupled scheme: the three pure functions the node graph calls, and the
in-process loop that calls exactly them.

Per step k (t_k = k dt, dt = T / steps_per_wingbeat):

1. kinematics node:  ``angles_k = wing_angles(kin, kinematics_time_s(system, k, mode))``
   (:func:`insect_aero.kinematics.wing_angles`);
2. aero node:        ``loads_k = aero_sample(system, angles_k, state_k)`` -> :class:`AeroSample`;
3. dynamics node:    ``state_{k+1} = advance(system, state_k, loads_k, t_k, dt)``: classical RK4
   over [t_k, t_k + dt] of the body + wing inertial and gravity dynamics with the aerodynamic
   loads held at ``loads_k`` (zero-order hold).

``mode`` (the load sample time): ``"step"`` samples the kinematics at t_k (the plain lock-step
scheme of the design); ``"midpoint"`` samples them at t_k + dt/2 -- still loads from step k's
*state*, so the graph and its message order are unchanged, but the held load is the midpoint
rule for its dominant, prescribed-kinematics part.  Both are first order in dt (the body-state
part of the load is held); "midpoint" has a far smaller error constant (docs/dynamics.md).

Disturbances (:func:`insect_sim.dynamics.disturbances.apply_disturbance`) are applied by the dynamics
node to state_k before step 2 of step k.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import numpy as np

from insect_aero.blade_element import (WingLoadBreakdown, breakdown_from_array, pair_longitudinal_loads,
                                       right_wing_load_array, wing_geometry)
from insect_aero.kinematics import WingAngles, wing_angles
from insect_aero.wing_frames import wing_frames

from insect_sim.dynamics.body_wing import BodyWingSystem, derivative_with_terms
from insect_sim.dynamics.trajectory import TrajectoryBuffer, SimulationResult, StatusLimits, StatusMonitor, DEFAULT_LIMITS

LOAD_MODES = ("step", "midpoint")
DEFAULT_LOAD_MODE = "midpoint"


@dataclass(frozen=True)
class AeroSample:
    """Aerodynamic loads of step k: the wing pair's x and z force (N) and pitching moment about
    the body CM (N m), body axes, plus the full per-part breakdown of the right wing (the left
    wing is its mirror image: ``breakdown_right.mirrored()``; the pair: ``.both_wings()``)."""

    t_s: float
    force_x_n: float
    force_z_n: float
    moment_y_nm: float
    breakdown_right: WingLoadBreakdown | None = None

    def as_tuple(self) -> tuple[float, float, float]:
        return (self.force_x_n, self.force_z_n, self.moment_y_nm)


def load_sample_time(t_k: float, dt: float, mode: str = DEFAULT_LOAD_MODE) -> float:
    """Time at which the kinematics used for step k's loads are sampled."""
    if mode == "step":
        return t_k
    if mode == "midpoint":
        return t_k + 0.5 * dt
    raise ValueError(f"load mode must be one of {LOAD_MODES}, got {mode!r}")



def kinematics_time_s(system: BodyWingSystem, step: int, mode: str = DEFAULT_LOAD_MODE) -> float:
    """Sample time of step ``step``'s kinematics, reduced to the first wingbeat. The motion is
    periodic; the reduced time keeps the angles of a phase the same floats every wingbeat (no
    rounding growth of cos(2 pi n t) with t). The kinematics node and the in-process loop both
    use it, and the aero node caches the wing geometry of a phase."""
    n = system.steps_per_wingbeat
    return load_sample_time((int(step) % n) * system.dt_s, system.dt_s, mode)

def body_motion_rows(u, w, q) -> np.ndarray:
    """(B, 7) body-motion rows (1, u, w, q, 0, 0, 0) for the loads stage: the instantaneous body
    velocity and pitch rate, no body-acceleration (added-mass) terms (docs/dynamics.md); the same
    values as ``body_motion_components(BodyMotion(u, w, q))``."""
    if isinstance(u, float) and isinstance(w, float) and isinstance(q, float):
        return np.array([[1.0, u, w, q, 0.0, 0.0, 0.0]])
    u, w, q = np.atleast_1d(u), np.atleast_1d(w), np.atleast_1d(q)
    rows = np.zeros((max(u.shape[0], w.shape[0], q.shape[0]), 7))
    rows[:, 0] = 1.0
    rows[:, 1] = u
    rows[:, 2] = w
    rows[:, 3] = q
    return rows


def aero_loads_batch(system: BodyWingSystem, t_s: float, u, w, q) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(F_x, F_z, M_y) arrays (B,) of the wing pair at kinematics time ``t_s`` for body states
    (u, w, q) arrays (B,): the blade-element loads (insect_aero.blade_element), with the
    geometry stage from the phase table when ``t_s`` is a half-step time (else computed)."""
    j = system.table_index(t_s)
    if j is not None:
        geometry = system.aero_geometry(j)
    else:
        geometry = wing_geometry(system.model, wing_angles(system.kinematics, np.array([float(t_s)])))
    return pair_longitudinal_loads(right_wing_load_array(system.model, geometry, body_motion_rows(u, w, q)))


def aero_sample(system: BodyWingSystem, angles: WingAngles, state, t_s: float | None = None,
                breakdown: bool = True) -> AeroSample:
    """Step 2 (aero node): the loads for one sample of wing ``angles`` (length 1) and the body
    ``state`` (u, w, q, theta, x, z; SI).  Body-acceleration (added-mass) terms are not
    included (docs/dynamics.md).  ``t_s`` is only recorded.  The geometry stage is computed
    from ``angles`` (as the aero node does), so the result is bit-identical to
    ``right_wing_loads(model, angles, BodyMotion(u, w, q)).both_wings().total`` (tested)."""
    if len(angles) != 1:
        raise ValueError(f"aero_sample takes one sample of wing angles, got {len(angles)}")
    frames = wing_frames(angles, system.kinematics.stroke_plane_angle_rad)
    geometry = wing_geometry(system.model, angles, frames)
    out = right_wing_load_array(system.model, geometry,
                                body_motion_rows(float(state[0]), float(state[1]), float(state[2])))
    fx, fz, my = pair_longitudinal_loads(out)
    return AeroSample(float("nan") if t_s is None else float(t_s), float(fx[0]), float(fz[0]), float(my[0]),
                      breakdown_from_array(out) if breakdown else None)


def _rk4_held(system: BodyWingSystem, y, t: float, dt: float, fx, fz, my):
    """Classical RK4 over one step with the aerodynamic loads held (tuple of 6 scalars/arrays)."""
    h2 = 0.5 * dt
    terms_a, terms_b, terms_c = system.terms_at(t), system.terms_at(t + h2), system.terms_at(t + dt)
    f = derivative_with_terms
    if isinstance(y[0], float):       # one trajectory: the same arithmetic, unrolled
        y0, y1, y2, y3, y4, y5 = y
        a0, a1, a2, a3, a4, a5 = f(system, terms_a, y, fx, fz, my)
        b0, b1, b2, b3, b4, b5 = f(system, terms_b, (y0 + h2 * a0, y1 + h2 * a1, y2 + h2 * a2, y3 + h2 * a3,
                                                     y4 + h2 * a4, y5 + h2 * a5), fx, fz, my)
        c0, c1, c2, c3, c4, c5 = f(system, terms_b, (y0 + h2 * b0, y1 + h2 * b1, y2 + h2 * b2, y3 + h2 * b3,
                                                     y4 + h2 * b4, y5 + h2 * b5), fx, fz, my)
        d0, d1, d2, d3, d4, d5 = f(system, terms_c, (y0 + dt * c0, y1 + dt * c1, y2 + dt * c2, y3 + dt * c3,
                                                     y4 + dt * c4, y5 + dt * c5), fx, fz, my)
        s = dt / 6.0
        return (y0 + s * (a0 + 2.0 * b0 + 2.0 * c0 + d0), y1 + s * (a1 + 2.0 * b1 + 2.0 * c1 + d1),
                y2 + s * (a2 + 2.0 * b2 + 2.0 * c2 + d2), y3 + s * (a3 + 2.0 * b3 + 2.0 * c3 + d3),
                y4 + s * (a4 + 2.0 * b4 + 2.0 * c4 + d4), y5 + s * (a5 + 2.0 * b5 + 2.0 * c5 + d5))
    k1 = f(system, terms_a, y, fx, fz, my)
    y2 = tuple(a + h2 * b for a, b in zip(y, k1))
    k2 = f(system, terms_b, y2, fx, fz, my)
    y3 = tuple(a + h2 * b for a, b in zip(y, k2))
    k3 = f(system, terms_b, y3, fx, fz, my)
    y4 = tuple(a + dt * b for a, b in zip(y, k3))
    k4 = f(system, terms_c, y4, fx, fz, my)
    s = dt / 6.0
    return tuple(a + s * (b1 + 2.0 * b2 + 2.0 * b3 + b4) for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4))


def advance(system: BodyWingSystem, state, loads: AeroSample, t_s: float, dt_s: float) -> np.ndarray:
    """Step 3 (dynamics node): state at t_s + dt_s from ``state`` (6 SI values) at t_s with the
    aerodynamic loads ``loads`` held over the step.  Pure; returns a new array (6,)."""
    y = tuple(float(v) for v in state)
    fx, fz, my = loads.as_tuple()
    return np.array(_rk4_held(system, y, float(t_s), float(dt_s), fx, fz, my))


def run_coupled(system: BodyWingSystem, y0, wingbeats: float | None = None, steps: int | None = None,
                load_mode: str = DEFAULT_LOAD_MODE, reference_nd: np.ndarray | None = None,
                limits: StatusLimits = DEFAULT_LIMITS, t0_s: float = 0.0,
                progress: bool = False, record_every: int = 1) -> SimulationResult:
    """In-process run of the coupled scheme for one trajectory, calling exactly
    wing_angles -> aero_sample -> advance each step."""
    n_steps = _n_steps(system, wingbeats, steps)
    dt = system.dt_s
    y = np.asarray(y0, dtype=float).reshape(6)
    mon = StatusMonitor(system.scales, 1, reference_nd, limits)
    rec = TrajectoryBuffer(1)
    active = np.array([True])
    k0 = int(round(t0_s / dt))
    for k in range(n_steps + 1):
        t = (k0 + k) * dt
        dev, bad = mon.check(k, y[None, :], active)
        if bad[0]:
            break
        angles = wing_angles(system.kinematics, kinematics_time_s(system, k0 + k, load_mode))
        loads = aero_sample(system, angles, y, t, breakdown=False)
        if k % record_every == 0 or k == n_steps:
            rec.add(0, t, y, loads.as_tuple(), dev[0])
        if k == n_steps:
            break
        y_next = advance(system, y, loads, t, dt)
        if progress and k % (20 * system.steps_per_wingbeat) == 0:
            print(f"  coupled: wingbeat {k // system.steps_per_wingbeat}/{n_steps // system.steps_per_wingbeat}",
                  file=sys.stderr)
        y = y_next
    return rec.results(f"coupled-{load_mode}", system.insect.name, system.steps_per_wingbeat,
                       n_steps, mon)[0]


def run_coupled_batch(system: BodyWingSystem, y0s, wingbeats: float | None = None,
                      steps: int | None = None, load_mode: str = DEFAULT_LOAD_MODE,
                      reference_nd: np.ndarray | None = None,
                      limits: StatusLimits = DEFAULT_LIMITS, t0_s: float = 0.0,
                      progress: bool = False) -> list[SimulationResult]:
    """BATCHED mode: B independent trajectories advanced together (one vectorised aero call
    and vectorised inertial RK4 per step).  Same physics and same arithmetic as
    :func:`run_coupled` applied to each trajectory (agreement tested to round-off)."""
    n_steps = _n_steps(system, wingbeats, steps)
    dt = system.dt_s
    y = np.array(y0s, dtype=float).reshape(-1, 6)
    n_traj = y.shape[0]
    mon = StatusMonitor(system.scales, n_traj, reference_nd, limits)
    rec = TrajectoryBuffer(n_traj)
    active = np.ones(n_traj, bool)
    k0 = int(round(t0_s / dt))
    for k in range(n_steps + 1):
        t = (k0 + k) * dt
        dev, bad = mon.check(k, y, active)
        active &= ~bad
        if n_traj == 1:               # one trajectory: the same arithmetic without the batch indexing
            if not active[0]:
                break
            y0 = y[0].tolist()
            fx, fz, my = (float(v[0]) for v in aero_loads_batch(system, kinematics_time_s(system, k0 + k, load_mode),
                                                                y0[0], y0[1], y0[2]))
            rec.add(0, t, y[0], (fx, fz, my), dev[0])
            if k == n_steps:
                break
            y = np.array([_rk4_held(system, tuple(y0), t, dt, fx, fz, my)])
            if progress and k % (20 * system.steps_per_wingbeat) == 0:
                print(f"  coupled batch: wingbeat {k // system.steps_per_wingbeat}", file=sys.stderr)
            continue
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        ya = y[idx]
        fx, fz, my = aero_loads_batch(system, kinematics_time_s(system, k0 + k, load_mode),
                                      ya[:, 0], ya[:, 1], ya[:, 2])
        for i, b in enumerate(idx):
            rec.add(b, t, ya[i], (fx[i], fz[i], my[i]), dev[b])
        if k == n_steps:
            break
        if idx.size == 1:
            cols = tuple(float(v) for v in ya[0])
            y_new = _rk4_held(system, cols, t, dt, float(fx[0]), float(fz[0]), float(my[0]))
        else:
            cols = tuple(ya[:, i] for i in range(6))
            y_new = _rk4_held(system, cols, t, dt, fx, fz, my)
        y[idx] = np.column_stack(y_new)
        if progress and k % (20 * system.steps_per_wingbeat) == 0:
            print(f"  coupled batch: wingbeat {k // system.steps_per_wingbeat}", file=sys.stderr)
    return rec.results(f"coupled-{load_mode}-batch", system.insect.name,
                       system.steps_per_wingbeat, n_steps, mon)


def _n_steps(system: BodyWingSystem, wingbeats, steps) -> int:
    if (wingbeats is None) == (steps is None):
        raise ValueError("give exactly one of wingbeats or steps")
    if steps is None:
        if not (math.isfinite(wingbeats) and wingbeats > 0):
            raise ValueError(f"wingbeats must be positive and finite, got {wingbeats!r}")
        steps = int(round(wingbeats * system.steps_per_wingbeat))
    if steps < 1:
        raise ValueError(f"steps must be >= 1, got {steps}")
    return int(steps)
