"""The trim of the full (wingbeat-resolved) dynamics: a periodic orbit, found by shooting.

The state (u, w, q, theta) after one wingbeat, P(y0), is the once-per-wingbeat (stroboscopic)
map of the chosen integrator at phase 0 (x and z do not feed back).  Newton's method solves
P(y0) = y0 from the cycle-averaged (analysis) trim y0 = 0, with the Jacobian by central
differences in non-dimensional variables (all perturbed trajectories advanced in one batch).
The Jacobian at the solution is the monodromy matrix Phi; its eigenvalues are the Floquet
multipliers, and A_F = log(Phi) / T (T in c/U) is the linearised full dynamics' system matrix.

The orbit is that of the *discrete* scheme used (its residual is at round-off level); the
orbits of the schemes differ by their discretisation error (reported).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import logm

from insect_sim.dynamics.body_wing import BodyWingSystem
from insect_sim.dynamics.stepper import DEFAULT_LOAD_STRATEGY, simulate
from insect_sim.dynamics.trajectory import StatusLimits, to_nd

SCHEMES = ("coupled", "rk4")
_NO_LIMITS = StatusLimits(*(6 * (math.inf,)))


@dataclass(frozen=True)
class PeriodicOrbit:
    scheme: str
    state0: np.ndarray            # (6,) SI at phase 0 (x = z = 0)
    samples: np.ndarray           # (N+1, 6) SI over one wingbeat at the step times
    samples_nd: np.ndarray        # (N+1, 4) (u+, w+, q+, theta)
    monodromy_nd: np.ndarray      # (4, 4) Phi, non-dimensional states
    floquet_multipliers: np.ndarray
    a_floquet_nd: np.ndarray      # log(Phi) / T, U/c units
    residual_nd: float            # max |P(y0) - y0| (non-dimensional)
    iterations: int
    converged: bool
    message: str
    mean_nd: np.ndarray           # cycle means of (u+, w+, q+, theta)
    drift_nd: np.ndarray          # mean inertial velocity (x, z) / U over the cycle
    amplitudes_nd: dict           # half peak-to-peak: a_u/U, a_w/U, a_q c/U, a_theta, a_x/c, a_z/c

    @property
    def reference_nd(self) -> np.ndarray:
        """(N, 4) reference for deviations at step k: ``reference_nd[k % N]``."""
        return self.samples_nd[:-1]


def one_wingbeat(system: BodyWingSystem, y0s: np.ndarray, scheme: str,
                 load_mode: str = DEFAULT_LOAD_STRATEGY) -> list:
    """One wingbeat from each row of ``y0s`` (B, 6) with ``scheme``: "coupled" (held loads,
    ``load_mode``) or "rk4" (monolithic)."""
    return simulate(system, np.atleast_2d(y0s).T, steps=system.steps_per_wingbeat,
                    strategy=scheme_strategy(scheme, load_mode), limits=_NO_LIMITS)


def scheme_strategy(scheme: str, load_mode: str = DEFAULT_LOAD_STRATEGY) -> str:
    """The stepper's load strategy of a scheme: "coupled" holds the loads (``load_mode``),
    "rk4" evaluates them in the right-hand side ("monolithic")."""
    if scheme == "coupled":
        return load_mode
    if scheme == "rk4":
        return "monolithic"
    raise ValueError(f"scheme must be one of {SCHEMES}, got {scheme!r}")


def find_periodic_orbit(system: BodyWingSystem, scheme: str = "coupled",
                        load_mode: str = DEFAULT_LOAD_STRATEGY, tol_nd: float = 1e-12,
                        max_iter: int = 12, fd_step_nd: float = 1e-6,
                        y0_guess_nd: np.ndarray | None = None) -> PeriodicOrbit:
    sc = system.scales

    def to_state(x_nd):
        return np.concatenate([sc.state_to_si(x_nd), [0.0, 0.0]])

    x = np.zeros(4) if y0_guess_nd is None else np.asarray(y0_guess_nd, float).copy()
    eye = np.eye(4)
    jac = np.eye(4)
    residual = math.inf
    message = "not converged"
    it = 0
    for it in range(1, max_iter + 1):
        starts = [x] + [x + fd_step_nd * eye[i] for i in range(4)] + [x - fd_step_nd * eye[i] for i in range(4)]
        res = one_wingbeat(system, np.array([to_state(s) for s in starts]), scheme, load_mode)
        ends = np.array([to_nd(r.states[-1], sc) if r.steps_completed == system.steps_per_wingbeat
                         else np.full(4, np.nan) for r in res])
        if not np.all(np.isfinite(ends)):
            message = "a trajectory of the shooting left the finite range"
            break
        g = ends[0] - x
        jac = np.column_stack([(ends[1 + i] - ends[5 + i]) / (2 * fd_step_nd) for i in range(4)])
        residual = float(np.max(np.abs(g)))
        if residual < tol_nd:
            message = f"periodic orbit found (residual {residual:.2e} after {it - 1} Newton steps)"
            break
        x = x - np.linalg.solve(jac - eye, g)
    converged = residual < tol_nd
    # final orbit samples
    base = one_wingbeat(system, to_state(x)[None, :], scheme, load_mode)[0]
    samples = base.states
    samples_nd = to_nd(samples, sc)
    mean_nd = samples_nd[:-1].mean(axis=0)
    t_nd = system.period_s / sc.time_s
    drift = np.array([samples[-1, 4] - samples[0, 4], samples[-1, 5] - samples[0, 5]]) / (system.period_s * sc.velocity_m_s)
    # x, z relative to the mean drift, over one cycle
    n = system.steps_per_wingbeat
    tt = np.arange(n + 1) / n
    xz = (samples[:, 4:6] - np.outer(tt, samples[-1, 4:6] - samples[0, 4:6])) / sc.chord_m
    half = lambda a: 0.5 * float(np.max(a) - np.min(a))
    amps = {"a_u": half(samples_nd[:, 0]), "a_w": half(samples_nd[:, 1]), "a_q": half(samples_nd[:, 2]),
            "a_theta": half(samples_nd[:, 3]), "a_x": half(xz[:, 0]), "a_z": half(xz[:, 1])}
    mult = np.linalg.eigvals(jac)
    a_f = np.real_if_close(logm(jac) / t_nd, tol=1e6)
    return PeriodicOrbit(f"{scheme}-{load_mode}" if scheme == "coupled" else scheme, to_state(x), samples,
                         samples_nd, jac, mult, np.real(a_f), residual, it, converged, message, mean_nd,
                         drift, amps)


def mean_inertial_terms(system: BodyWingSystem, orbit: PeriodicOrbit) -> dict:
    """Cycle means on the orbit of the wings' flapping inertial force b1 (x, z) and moment b2
    (paper Eqs. 13, 15, §3.3.3), non-dimensional (by 0.5 rho U^2 S_t and 0.5 rho U^2 S_t c).

    b1 = sum m_w [r'' + 2 omega_b x r'] (relative acceleration + Coriolis), b2 = the matching
    moment W0 + q (K + W1) of :mod:`insect_sim.dynamics.body_wing`.  At q = 0 both are time derivatives of
    periodic functions (S' and L0), so their means vanish exactly; on the orbit they are
    non-zero only through the body's own wingbeat-frequency pitching."""
    n = system.steps_per_wingbeat
    tt = system.table_terms
    even = slice(0, 2 * n, 2)
    q = orbit.samples[:-1, 2]
    b1x = tt.Sddx[even] + 2.0 * q * tt.Sdz[even]
    b1z = tt.Sddz[even] - 2.0 * q * tt.Sdx[even]
    b2 = tt.W0[even] + q * (tt.K[even] + tt.W1[even])
    sc = system.scales
    return {"b1_x_nd": float(np.mean(b1x) / sc.force_n), "b1_z_nd": float(np.mean(b1z) / sc.force_n),
            "b2_nd": float(np.mean(b2) / sc.moment_nm),
            "b1_amplitude_nd": float(np.max(np.hypot(b1x, b1z)) / sc.force_n),
            "b2_amplitude_nd": float(np.max(np.abs(b2)) / sc.moment_nm),
            "weight_nd": float(sc.weight_coefficient)}
