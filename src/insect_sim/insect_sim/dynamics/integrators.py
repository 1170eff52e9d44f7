"""Monolithic integrators: the aerodynamic loads are evaluated inside the right-hand side at
every stage from the stage state and the kinematics at the stage time.

* :func:`run_rk4`: classical fixed-step RK4 (4 load evaluations per step); batched over
  trajectories if ``y0`` is (B, 6).
* :func:`run_adaptive`: scipy ``solve_ivp`` (DOP853 by default, rtol 1e-10), the accuracy
  reference; output at the step times.  Its right-hand side evaluates the geometry directly at
  any time (no phase table).
"""

from __future__ import annotations

import sys

import numpy as np
from scipy.integrate import solve_ivp

from insect_aero.blade_element import BodyMotion, both_wing_loads
from insect_aero.kinematics import wing_angles
from insect_aero.wing_frames import wing_frames

from insect_sim.dynamics.coupling import _n_steps, aero_loads_batch
from insect_sim.dynamics.body_wing import BodyWingSystem, accelerations, state_derivative
from insect_sim.dynamics.trajectory import DEFAULT_LIMITS, TrajectoryBuffer, SimulationResult, StatusLimits, StatusMonitor


def _rhs_with_loads(system: BodyWingSystem, t: float, y, aero: bool):
    if aero:
        if isinstance(y[0], float):      # one trajectory: scalar inertial arithmetic
            fx, fz, my = (float(v[0]) for v in aero_loads_batch(
                system, t, np.array([y[0]]), np.array([y[1]]), np.array([y[2]])))
        else:
            fx, fz, my = aero_loads_batch(system, t, y[0], y[1], y[2])
    else:
        fx = fz = my = 0.0
    return state_derivative(system, t, y, fx, fz, my), (fx, fz, my)


def rk4_step(system: BodyWingSystem, y, t: float, dt: float, aero: bool = True):
    """One monolithic RK4 step for a tuple of 6 arrays (B,); returns (y_next, loads at t)."""
    h2 = 0.5 * dt
    k1, loads = _rhs_with_loads(system, t, y, aero)
    k2, _ = _rhs_with_loads(system, t + h2, tuple(a + h2 * b for a, b in zip(y, k1)), aero)
    k3, _ = _rhs_with_loads(system, t + h2, tuple(a + h2 * b for a, b in zip(y, k2)), aero)
    k4, _ = _rhs_with_loads(system, t + dt, tuple(a + dt * b for a, b in zip(y, k3)), aero)
    s = dt / 6.0
    y_next = tuple(a + s * (b1 + 2.0 * b2 + 2.0 * b3 + b4) for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4))
    return y_next, loads


def run_rk4(system: BodyWingSystem, y0, wingbeats: float | None = None, steps: int | None = None,
            reference_nd: np.ndarray | None = None, limits: StatusLimits = DEFAULT_LIMITS,
            aero: bool = True, t0_s: float = 0.0, progress: bool = False):
    """Monolithic fixed-step RK4 at dt = T / steps_per_wingbeat.  ``y0`` (6,) returns one
    :class:`SimulationResult`; (B, 6) returns a list (batched).  ``aero=False`` switches the
    aerodynamic loads off (use ``system.with_gravity(0)`` to switch gravity off)."""
    single = np.ndim(y0) == 1
    n_steps = _n_steps(system, wingbeats, steps)
    dt = system.dt_s
    y = np.array(y0, dtype=float).reshape(-1, 6)
    n_traj = y.shape[0]
    mon = StatusMonitor(system.scales, n_traj, reference_nd, limits)
    rec = TrajectoryBuffer(n_traj)
    active = np.ones(n_traj, bool)
    k0 = int(round(t0_s / dt))
    for k in range(n_steps + 1):
        t = (k0 + k) * dt
        dev, bad = mon.check(k, y, active)
        active &= ~bad
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        ya = y[idx]
        cols = _columns(ya)
        if k == n_steps:
            _, loads = _rhs_with_loads(system, t, cols, aero)
        else:
            y_new, loads = rk4_step(system, cols, t, dt, aero)
        fx, fz, my = (np.broadcast_to(np.asarray(v, float), (idx.size,)) for v in loads)
        for i, b in enumerate(idx):
            rec.add(b, t, ya[i], (fx[i], fz[i], my[i]), dev[b])
        if k == n_steps:
            break
        y[idx] = np.column_stack(y_new)
        if progress and k % (20 * system.steps_per_wingbeat) == 0:
            print(f"  rk4: wingbeat {k // system.steps_per_wingbeat}/{n_steps // system.steps_per_wingbeat}",
                  file=sys.stderr)
    res = rec.results("monolithic-rk4", system.insect.name, system.steps_per_wingbeat, n_steps, mon)
    return res[0] if single else res


def _columns(ya: np.ndarray) -> tuple:
    """State columns: Python floats for one trajectory (fast scalar path), arrays otherwise."""
    if ya.shape[0] == 1:
        return tuple(float(v) for v in ya[0])
    return tuple(ya[:, i] for i in range(6))


def _direct_rhs(system: BodyWingSystem, t: float, y: np.ndarray, aero: bool) -> tuple[np.ndarray, tuple]:
    terms = system.terms_direct(np.array([t])).row(0)
    u, w, q, th = (float(v) for v in y[:4])
    if aero:
        angles = wing_angles(system.kinematics, np.array([t]))
        frames = wing_frames(angles, system.kinematics.stroke_plane_angle_rad)
        tot = both_wing_loads(system.model, angles, BodyMotion(np.array([u]), np.array([w]),
                                                               np.array([q])), frames).total
        fx, fz, my = float(tot.force_n[0, 0]), float(tot.force_n[0, 2]), float(tot.moment_nm[0, 1])
    else:
        fx = fz = my = 0.0
    c, s = np.cos(th), np.sin(th)
    ud, wd, qd = accelerations(terms, system.mass_total_kg, system.gravity_m_s2, u, w, q, c, s,
                               fx, fz, my)
    return np.array([ud, wd, qd, q, u * c + w * s, -u * s + w * c]), (fx, fz, my)


def run_adaptive(system: BodyWingSystem, y0, wingbeats: float | None = None,
                 steps: int | None = None, rtol: float = 1e-10, method: str = "DOP853",
                 aero: bool = True, reference_nd: np.ndarray | None = None,
                 limits: StatusLimits = DEFAULT_LIMITS) -> SimulationResult:
    """Accuracy reference: scipy solve_ivp with loads in the RHS, output at the step times.
    Absolute tolerances are rtol times (U, U, U/c, 1 rad, c, c)."""
    n_steps = _n_steps(system, wingbeats, steps)
    dt = system.dt_s
    sc = system.scales
    atol = rtol * np.array([sc.velocity_m_s, sc.velocity_m_s, 1.0 / sc.time_s, 1.0, sc.chord_m, sc.chord_m])
    t_eval = np.arange(n_steps + 1) * dt
    y0 = np.asarray(y0, dtype=float).reshape(6)
    if not np.all(np.isfinite(y0)):
        raise ValueError("y0 must be finite")
    hard = limits.hard_bounds()
    f = np.array([1.0 / sc.velocity_m_s, 1.0 / sc.velocity_m_s, sc.time_s, 1.0])

    def event(t, y):
        dev = y[:4] * f
        return float(np.min(hard - np.abs(dev))) if np.all(np.isfinite(y)) else -1.0
    event.terminal = True
    sol = solve_ivp(lambda t, y: _direct_rhs(system, t, y, aero)[0], (0.0, t_eval[-1]), y0,
                    method=method, t_eval=t_eval, rtol=rtol, atol=atol, events=event)
    mon = StatusMonitor(sc, 1, reference_nd, limits)
    rec = TrajectoryBuffer(1)
    active = np.array([True])
    for k in range(sol.y.shape[1]):
        yk = sol.y[:, k]
        dev, bad = mon.check(k, yk[None, :], active)
        if bad[0]:
            break
        rec.add(0, float(sol.t[k]), yk, _direct_rhs(system, float(sol.t[k]), yk, aero)[1], dev[0])
    res = rec.results(f"adaptive-{method}", system.insect.name, system.steps_per_wingbeat, n_steps, mon)[0]
    if sol.status == -1:
        from dataclasses import replace
        res = replace(res, status="diverged", message=f"solve_ivp failed: {sol.message}")
    elif sol.status == 1 and res.status != "diverged":
        from dataclasses import replace
        res = replace(res, status="diverged",
                      message=f"diverged at t = {sol.t_events[0][0]:.6g} s: hard limit reached; run stopped")
    return res
