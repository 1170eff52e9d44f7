"""One right-hand side and one fixed-step RK4 stepper for the body + wing dynamics, with a load
strategy; the run loop over it; the adaptive scipy reference on the same right-hand side.

Contract (scipy's ``fun(t, y)`` with a ``vectorized`` batch axis): a state ``y`` is an array of
shape (6,) -- one trajectory -- or (6, B) -- B trajectories, one per column -- with rows
(u, w, q, theta, x, z) in SI (:mod:`insect_sim.dynamics`).  Loads are ``(F_x, F_z, M_y)`` of the
wing pair (N, N, N m; body axes, moment about the body CM), each a float or an array (B,).

Load strategies (what the aerodynamic load is during a step k, t_k = k dt):

* ``"step"``: held at the value from step k's state and the kinematics at t_k (first order);
* ``"midpoint"`` (default; what the node graph runs): held, from step k's state and the
  kinematics at t_k + dt/2 -- the midpoint rule for its dominant, prescribed-kinematics part
  (second order until the held body-state part takes over; docs/dynamics.md);
* ``"monolithic"``: evaluated inside the right-hand side at every RK4 stage from the stage state
  and time (fourth order; the accuracy reference of the fixed-step schemes).

The held strategies need one load per step, the message flow of the node graph (kinematics ->
aero -> dynamics): the dynamics node calls :func:`advance`, which is :func:`rk4_step` with the
received loads held, on the batch of one.

One trajectory (B = 1, whether ``y`` is (6,) or (6, 1)) runs on Python floats and (6, B > 1) on
numpy columns; the arithmetic is the same lines of code (:func:`_rates`, :func:`_rk4`), so the
batch of one and the single state give the same floats (tested).  The representation is chosen
once per call from the shape, never per stage.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp

from insect_aero.blade_element import (WingLoadBreakdown, breakdown_from_array, pair_longitudinal_loads,
                                       pair_longitudinal_loads_one, right_wing_load_array, wing_geometry)
from insect_aero.kinematics import WingAngles, wing_angles
from insect_aero.wing_frames import wing_frames

from .body_wing import N_STATE, BodyWingSystem, accelerations
from .trajectory import DEFAULT_LIMITS, TrajectoryBuffer, SimulationResult, StatusLimits, StatusMonitor

LOAD_STRATEGIES = ("step", "midpoint", "monolithic")
#: the strategies with one load per step: those the node graph can run (node parameter load_mode)
HELD_STRATEGIES = ("step", "midpoint")
DEFAULT_LOAD_STRATEGY = "midpoint"

Loads = tuple          # (F_x N, F_z N, M_y N m): floats (B = 1) or arrays (B,)
#: progress callback of :func:`simulate`: (wingbeats completed, wingbeats requested)
Progress = Callable[[int, int], None]


def _check_strategy(strategy: str, allowed: tuple = LOAD_STRATEGIES) -> None:
    if strategy not in allowed:
        raise ValueError(f"load strategy must be one of {allowed}, got {strategy!r}")


def load_sample_time(t_k: float, dt: float, strategy: str = DEFAULT_LOAD_STRATEGY) -> float:
    """Time at which the kinematics of step k's held load are sampled."""
    _check_strategy(strategy, HELD_STRATEGIES)
    return t_k + 0.5 * dt if strategy == "midpoint" else t_k


def kinematics_time_s(system: BodyWingSystem, step: int, strategy: str = DEFAULT_LOAD_STRATEGY) -> float:
    """Sample time of step ``step``'s held-load kinematics, reduced to the first wingbeat. The
    motion is periodic; the reduced time keeps the angles of a phase the same floats every
    wingbeat (no rounding growth of cos(2 pi n t) with t). The kinematics node and the
    in-process loop both use it, and the aero node caches the wing geometry of a phase."""
    n = system.steps_per_wingbeat
    return load_sample_time((int(step) % n) * system.dt_s, system.dt_s, strategy)


# ---------------------------------------------------------------------------------------------
# The two representations of a batch of B states: Python floats (B = 1) or numpy columns (B > 1).

@dataclass(frozen=True)
class _Columns:
    cos: Callable
    sin: Callable

    def motion_rows(self, u, w, q) -> np.ndarray:
        """(B, 7) body-motion rows (1, u, w, q, 0, 0, 0) of the loads stage: the instantaneous
        body velocity and pitch rate, no body-acceleration (added-mass) terms (docs/dynamics.md)."""
        rows = np.zeros((np.shape(u)[0], 7))
        rows[:, 0] = 1.0
        rows[:, 1] = u
        rows[:, 2] = w
        rows[:, 3] = q
        return rows

    def pair_loads(self, load_array: np.ndarray) -> Loads:
        """(F_x, F_z, M_y) of the wing pair from a right-wing load array."""
        return pair_longitudinal_loads(load_array)

    def split(self, y: np.ndarray) -> tuple:
        return tuple(y[i] for i in range(N_STATE))

    def join(self, cols: tuple) -> np.ndarray:
        return np.array(cols)


@dataclass(frozen=True)
class _Floats(_Columns):
    def motion_rows(self, u, w, q) -> np.ndarray:
        return np.array([[1.0, u, w, q, 0.0, 0.0, 0.0]])

    def pair_loads(self, load_array: np.ndarray) -> Loads:
        return pair_longitudinal_loads_one(load_array)

    def split(self, y: np.ndarray) -> tuple:
        return tuple(np.reshape(y, N_STATE).tolist())


_FLOATS = _Floats(math.cos, math.sin)
_ARRAYS = _Columns(np.cos, np.sin)


def _columns_for(batch: int) -> _Columns:
    return _FLOATS if batch == 1 else _ARRAYS


def _batch_size(y: np.ndarray) -> int:
    if y.ndim == 1 and y.shape[0] == N_STATE:
        return 1
    if y.ndim == 2 and y.shape[0] == N_STATE:
        return y.shape[1]
    raise ValueError(f"a state must have shape (6,) or (6, B), got {y.shape}")


# ---------------------------------------------------------------------------------------------
# Loads, the right-hand side, the stepper.

def _pair_loads(system: BodyWingSystem, cols: _Columns, t_s: float, u, w, q) -> Loads:
    j = system.table_index(t_s)
    if j is not None:
        geometry = system.aero_geometry(j)
        angles = system.table_angles
    else:
        angles = wing_angles(system.kinematics, np.array([float(t_s)]))
        geometry = wing_geometry(system.model, angles)
        j = 0
    dl = system.deviation_loads
    if dl is not None:
        # paper_derivatives: blade-element loads on the reference orbit + D (x - x_o(t))
        u0, w0, q0 = dl.reference(t_s)
        base = pair_longitudinal_loads(right_wing_load_array(system.model, geometry, _FLOATS.motion_rows(u0, w0, q0)))
        fx, fz, my = dl.loads([b[0] for b in base], (u0, w0, q0), u, w, q)
        if cols is _FLOATS:
            return float(fx), float(fz), float(my)
        return np.asarray(fx, dtype=float), np.asarray(fz, dtype=float), np.asarray(my, dtype=float)
    u, w, air = strip_inputs(system, float(angles.stroke[j]), float(angles.stroke_rate[j]), u, w, q)
    return cols.pair_loads(right_wing_load_array(system.model, geometry, cols.motion_rows(u, w, q), air))


def strip_inputs(system: BodyWingSystem, stroke_rad: float, stroke_rate_rad_s: float, u, w, q):
    """What the blade-element loads of one sample take under the system's inflow, the one
    function of the in-process loop and the aero node: (u, w) the strips see as the body
    velocity (V + v(x) n_up with the uniform inflow) and the per-strip air (the local field at
    this stroke angle, or None)."""
    air = None
    if system.local_inflow is not None:
        air = system.local_inflow.strip_air(stroke_rad, stroke_rate_rad_s, u, w, q)
    if system.inflow_shift is not None:
        u, w = system.inflow_shift.shifted(u, w, q)
    return u, w, air


def pair_loads(system: BodyWingSystem, t_s: float, y) -> Loads:
    """Aerodynamic loads of the wing pair at kinematics time ``t_s`` for the state(s) ``y`` (6,)
    or (6, B): the blade-element loads (:mod:`insect_aero.blade_element`), with the geometry
    stage from the phase table when ``t_s`` is a half-step time (else computed from the angles)."""
    y = np.asarray(y, dtype=float)
    cols = _columns_for(_batch_size(y))
    u, w, q = cols.split(y)[:3]
    return _pair_loads(system, cols, t_s, u, w, q)


def _stage(system: BodyWingSystem, cols: _Columns, t_s: float, terms: tuple, y: tuple,
           loads: Loads | None) -> tuple:
    """dy/dt of the state columns ``y`` at ``t_s`` (phase ``terms`` looked up), the loads held
    or, if None, evaluated at (t_s, y) (monolithic)."""
    u, w, q, th = y[0], y[1], y[2], y[3]
    fx, fz, my = loads if loads is not None else _pair_loads(system, cols, t_s, u, w, q)
    c, s = cols.cos(th), cols.sin(th)
    ud, wd, qd = accelerations(terms, system.mass_total_kg, system.gravity_m_s2, u, w, q, c, s, fx, fz, my)
    return ud, wd, qd, q, u * c + w * s, -u * s + w * c


def rhs(system: BodyWingSystem, t_s: float, y, loads: Loads | None = None) -> np.ndarray:
    """The right-hand side dy/dt at time ``t_s`` for ``y`` (6,) or (6, B) (scipy's ``fun(t, y)``,
    vectorised).  ``loads`` held if given, else evaluated at (t_s, y) (the monolithic model)."""
    y = np.asarray(y, dtype=float)
    cols = _columns_for(_batch_size(y))
    out = cols.join(_stage(system, cols, t_s, system.terms_at(t_s), cols.split(y), loads))
    return out.reshape(y.shape)


def _rk4(system: BodyWingSystem, cols: _Columns, t: float, dt: float, y: tuple,
         loads: Loads | None) -> tuple:
    """Classical RK4 over [t, t + dt] on state columns; ``loads`` held, or None (in the RHS)."""
    h2 = 0.5 * dt
    t_mid, t_end = t + h2, t + dt
    terms_start, terms_mid, terms_end = system.step_terms(t, dt)
    y0, y1, y2, y3, y4, y5 = y
    a0, a1, a2, a3, a4, a5 = _stage(system, cols, t, terms_start, y, loads)
    b0, b1, b2, b3, b4, b5 = _stage(system, cols, t_mid, terms_mid, (y0 + h2 * a0, y1 + h2 * a1, y2 + h2 * a2,
                                                                     y3 + h2 * a3, y4 + h2 * a4, y5 + h2 * a5), loads)
    c0, c1, c2, c3, c4, c5 = _stage(system, cols, t_mid, terms_mid, (y0 + h2 * b0, y1 + h2 * b1, y2 + h2 * b2,
                                                                     y3 + h2 * b3, y4 + h2 * b4, y5 + h2 * b5), loads)
    d0, d1, d2, d3, d4, d5 = _stage(system, cols, t_end, terms_end, (y0 + dt * c0, y1 + dt * c1, y2 + dt * c2,
                                                                     y3 + dt * c3, y4 + dt * c4, y5 + dt * c5), loads)
    s = dt / 6.0
    return (y0 + s * (a0 + 2.0 * b0 + 2.0 * c0 + d0), y1 + s * (a1 + 2.0 * b1 + 2.0 * c1 + d1),
            y2 + s * (a2 + 2.0 * b2 + 2.0 * c2 + d2), y3 + s * (a3 + 2.0 * b3 + 2.0 * c3 + d3),
            y4 + s * (a4 + 2.0 * b4 + 2.0 * c4 + d4), y5 + s * (a5 + 2.0 * b5 + 2.0 * c5 + d5))


def rk4_step(system: BodyWingSystem, t_s: float, y, dt_s: float, loads: Loads | None = None) -> np.ndarray:
    """The stepper: state at t_s + dt_s from ``y`` (6,) or (6, B) at t_s, classical RK4 with the
    aerodynamic ``loads`` held over the step, or (None) evaluated at every stage (monolithic)."""
    y = np.asarray(y, dtype=float)
    cols = _columns_for(_batch_size(y))
    out = cols.join(_rk4(system, cols, float(t_s), float(dt_s), cols.split(y), loads))
    return out.reshape(y.shape)


# ---------------------------------------------------------------------------------------------
# The node functions: what the aero and dynamics nodes compute per step.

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


def aero_sample(system: BodyWingSystem, angles: WingAngles, state, t_s: float | None = None,
                breakdown: bool = True) -> AeroSample:
    """The aero node's computation: the loads for one sample of wing ``angles`` (length 1) and
    the body ``state`` (6,), the geometry stage computed from the angles (as the aero node does),
    so the result is bit-identical to ``right_wing_loads(model, angles, BodyMotion(u, w, q))
    .both_wings().total`` (tested).  ``t_s`` is only recorded."""
    if len(angles) != 1:
        raise ValueError(f"aero_sample takes one sample of wing angles, got {len(angles)}")
    frames = wing_frames(angles, system.kinematics.stroke_plane_angle_rad)
    geometry = wing_geometry(system.model, angles, frames)
    out = right_wing_load_array(system.model, geometry,
                                _FLOATS.motion_rows(float(state[0]), float(state[1]), float(state[2])))
    fx, fz, my = pair_longitudinal_loads(out)
    return AeroSample(float("nan") if t_s is None else float(t_s), float(fx[0]), float(fz[0]), float(my[0]),
                      breakdown_from_array(out) if breakdown else None)


def advance(system: BodyWingSystem, state, loads: AeroSample, t_s: float, dt_s: float) -> np.ndarray:
    """The dynamics node's step: :func:`rk4_step` of the batch of one with ``loads`` held.
    Pure; returns a new array (6,)."""
    return rk4_step(system, t_s, state, dt_s, loads.as_tuple())


# ---------------------------------------------------------------------------------------------
# The run loop and the adaptive reference.

def n_steps_of(system: BodyWingSystem, wingbeats: float | None, steps: int | None) -> int:
    """Number of steps of a run given as exactly one of ``wingbeats`` or ``steps``."""
    if (wingbeats is None) == (steps is None):
        raise ValueError("give exactly one of wingbeats or steps")
    if steps is None:
        if not (math.isfinite(wingbeats) and wingbeats > 0):
            raise ValueError(f"wingbeats must be positive and finite, got {wingbeats!r}")
        steps = int(round(wingbeats * system.steps_per_wingbeat))
    if steps < 1:
        raise ValueError(f"steps must be >= 1, got {steps}")
    return int(steps)


def scheme_name(strategy: str) -> str:
    return "monolithic-rk4" if strategy == "monolithic" else f"coupled-{strategy}"


def simulate(system: BodyWingSystem, y0, wingbeats: float | None = None, steps: int | None = None,
             strategy: str = DEFAULT_LOAD_STRATEGY, reference_nd: np.ndarray | None = None,
             limits: StatusLimits = DEFAULT_LIMITS, t0_s: float = 0.0,
             progress: Progress | None = None):
    """Fixed-step run at dt = T / steps_per_wingbeat from ``y0`` (6,) -> one
    :class:`SimulationResult`, or (6, B) -> a list of B (advanced together; each stops when its
    status becomes "diverged").  Step k: status check, loads at the step start (recorded),
    :func:`rk4_step` with the ``strategy``'s loads.  ``progress(done, total)`` is called after
    every completed wingbeat."""
    _check_strategy(strategy)
    y_in = np.asarray(y0, dtype=float)
    n_traj = _batch_size(y_in)
    n_steps = n_steps_of(system, wingbeats, steps)
    spw = system.steps_per_wingbeat
    dt = system.dt_s
    held = strategy != "monolithic"
    y = np.array(y_in.reshape(N_STATE, n_traj).T)           # (B, 6): rows, as the monitor reads them
    mon = StatusMonitor(system.scales, n_traj, reference_nd, limits)
    rec = TrajectoryBuffer(n_traj)
    active = np.ones(n_traj, bool)
    idx = np.arange(n_traj)                                 # the active trajectories
    k0 = int(round(t0_s / dt))
    for k in range(n_steps + 1):
        t = (k0 + k) * dt
        dev, bad = mon.check(k, y, active)
        if bad.any():
            active &= ~bad
            idx = np.flatnonzero(active)
            if idx.size == 0:
                break
        cols = _columns_for(idx.size)
        ya = y if idx.size == n_traj else y[idx]
        ycols = cols.split(ya.T)
        t_load = kinematics_time_s(system, k0 + k, strategy) if held else t
        loads = _pair_loads(system, cols, t_load, ycols[0], ycols[1], ycols[2])
        if idx.size == 1:
            rec.add(idx[0], t, ya[0], loads, dev[idx[0]])
        else:
            for i, b in enumerate(idx):
                rec.add(b, t, ya[i], (loads[0][i], loads[1][i], loads[2][i]), dev[b])
        if k == n_steps:
            break
        y_next = cols.join(_rk4(system, cols, t, dt, ycols, loads if held else None)).T
        if idx.size == n_traj:
            y = y_next.reshape(n_traj, N_STATE)
        else:
            y[idx] = y_next
        if progress is not None and (k + 1) % spw == 0:
            progress((k + 1) // spw, n_steps // spw)
    results = rec.results(scheme_name(strategy), system.insect.name, spw, n_steps, mon)
    return results[0] if y_in.ndim == 1 else results


def simulate_adaptive(system: BodyWingSystem, y0, wingbeats: float | None = None,
                      steps: int | None = None, rtol: float = 1e-10, method: str = "DOP853",
                      reference_nd: np.ndarray | None = None,
                      limits: StatusLimits = DEFAULT_LIMITS) -> SimulationResult:
    """Accuracy reference: scipy ``solve_ivp`` on :func:`rhs` with the loads in it (monolithic
    model), output at the step times.  Absolute tolerances are rtol times (U, U, U/c, 1 rad, c, c)."""
    n_steps = n_steps_of(system, wingbeats, steps)
    dt = system.dt_s
    sc = system.scales
    atol = rtol * np.array([sc.velocity_m_s, sc.velocity_m_s, 1.0 / sc.time_s, 1.0, sc.chord_m, sc.chord_m])
    t_eval = np.arange(n_steps + 1) * dt
    y0 = np.asarray(y0, dtype=float).reshape(N_STATE)
    if not np.all(np.isfinite(y0)):
        raise ValueError("y0 must be finite")
    hard = limits.hard_bounds()
    f = np.array([1.0 / sc.velocity_m_s, 1.0 / sc.velocity_m_s, sc.time_s, 1.0])

    def event(t, y):
        dev = y[:4] * f
        return float(np.min(hard - np.abs(dev))) if np.all(np.isfinite(y)) else -1.0
    event.terminal = True
    sol = solve_ivp(lambda t, y: rhs(system, t, y), (0.0, t_eval[-1]), y0, method=method,
                    t_eval=t_eval, rtol=rtol, atol=atol, events=event, vectorized=True)
    mon = StatusMonitor(sc, 1, reference_nd, limits)
    rec = TrajectoryBuffer(1)
    active = np.array([True])
    for k in range(sol.y.shape[1]):
        yk = sol.y[:, k]
        dev, bad = mon.check(k, yk[None, :], active)
        if bad[0]:
            break
        rec.add(0, float(sol.t[k]), yk, pair_loads(system, float(sol.t[k]), yk), dev[0])
    res = rec.results(f"adaptive-{method}", system.insect.name, system.steps_per_wingbeat, n_steps, mon)[0]
    if sol.status == -1:
        res = replace(res, status="diverged", message=f"solve_ivp failed: {sol.message}")
    elif sol.status == 1 and res.status != "diverged":
        res = replace(res, status="diverged",
                      message=f"diverged at t = {sol.t_events[0][0]:.6g} s: hard limit reached; run stopped")
    return res
