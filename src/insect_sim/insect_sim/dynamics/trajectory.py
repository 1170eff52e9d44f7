"""Run results, the linear-range / divergence status, and comparison with a linear model.

Status of a run (never NaN or inf in a result):

* ``"ok"``: the deviation from the reference (the periodic orbit at the same wingbeat phase if
  one is given, else the hover trim u = w = q = theta = 0) stayed inside the linear range:
  |du+|, |dw+| <= 0.1, |dq+| <= 0.1, |dtheta| <= 0.3 rad (the derivative series of the paper's
  Fig. 5 and of insect_stability.derivatives span +-0.1 in u+, w+, q+; 0.3 rad keeps
  sin(theta) within 1.5 % of theta).
* ``"nonlinear"``: it left that range (the first step where it did is reported); the run goes on.
* ``"diverged"``: a state became non-finite or passed a hard limit (|du+|, |dw+| > 1,
  |dq+| > 2, |dtheta| > pi/2: the insect is tumbling and the quasi-steady hover model means
  nothing); the run stops *before* the offending state, which is not recorded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

STATUS_OK = "ok"
STATUS_NONLINEAR = "nonlinear"
STATUS_DIVERGED = "diverged"


@dataclass(frozen=True)
class StatusLimits:
    linear_velocity_nd: float = 0.1
    linear_rate_nd: float = 0.1
    linear_theta_rad: float = 0.3
    hard_velocity_nd: float = 1.0
    hard_rate_nd: float = 2.0
    hard_theta_rad: float = math.pi / 2

    def linear_bounds(self) -> np.ndarray:
        return np.array([self.linear_velocity_nd, self.linear_velocity_nd, self.linear_rate_nd,
                         self.linear_theta_rad])

    def hard_bounds(self) -> np.ndarray:
        return np.array([self.hard_velocity_nd, self.hard_velocity_nd, self.hard_rate_nd,
                         self.hard_theta_rad])


DEFAULT_LIMITS = StatusLimits()


def to_nd(states: np.ndarray, scales) -> np.ndarray:
    """(..., 6) SI states -> (..., 4) non-dimensional (u+, w+, q+, theta)."""
    return scales.state_to_nd(states)


@dataclass(frozen=True)
class SimulationResult:
    """One trajectory.  ``states`` (K+1, 6) SI at the step times ``times_s``; ``loads`` (K+1, 3)
    aerodynamic (F_x N, F_z N, M_y N m) evaluated at each recorded step's state and kinematics;
    ``deviation_nd`` (K+1, 4) from the reference orbit (or trim)."""

    scheme: str
    insect: str
    steps_per_wingbeat: int
    times_s: np.ndarray
    states: np.ndarray
    loads: np.ndarray
    deviation_nd: np.ndarray
    status: str
    message: str
    first_nonlinear_step: int | None
    steps_requested: int

    @property
    def steps_completed(self) -> int:
        return int(self.states.shape[0] - 1)

    @property
    def ok(self) -> bool:
        return self.status == STATUS_OK


class StatusMonitor:
    """Status bookkeeping of a batch of trajectories (the same code the dynamics node uses)."""

    def __init__(self, scales, n_traj: int, reference_nd: np.ndarray | None = None,
                 limits: StatusLimits = DEFAULT_LIMITS):
        self.scales = scales
        self.reference_nd = None if reference_nd is None else np.asarray(reference_nd, float)
        self.lin = limits.linear_bounds()
        self.hard = limits.hard_bounds()
        self.first_nonlinear = [None] * n_traj
        self.diverged_msg = [None] * n_traj
        # the same products and differences as :meth:`deviation`, on Python floats for one
        # trajectory (IEEE arithmetic: the same floats as the array path; numpy's per-call cost
        # on (1, 4) arrays was half the per-step time of a single trajectory)
        self._nd_factors = (1.0 / scales.velocity_m_s, 1.0 / scales.velocity_m_s, scales.time_s, 1.0)
        self._reference_rows = None if self.reference_nd is None else self.reference_nd.tolist()
        self._lin_floats = tuple(self.lin.tolist())
        self._hard_floats = tuple(self.hard.tolist())

    def deviation(self, step: int, states: np.ndarray) -> np.ndarray:
        nd = to_nd(states, self.scales)
        if self.reference_nd is not None:
            nd = nd - self.reference_nd[step % self.reference_nd.shape[0]]
        return nd

    def check(self, step: int, states: np.ndarray, active: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Deviations (B, 4) and a boolean mask of trajectories that diverge at this step."""
        if states.shape[0] == 1:
            quick = self._check_one(step, states, active)
            if quick is not None:
                return quick
        dev = self.deviation(step, states)
        with np.errstate(invalid="ignore"):
            finite = np.all(np.isfinite(states), axis=1) & np.all(np.isfinite(dev), axis=1)
            over_hard = np.any(np.abs(dev) > self.hard, axis=1)
            over_lin = np.any(np.abs(dev) > self.lin, axis=1)
        bad = active & (~finite | over_hard)
        names = ("du+", "dw+", "dq+", "dtheta")
        for b in np.flatnonzero(bad):
            if not finite[b]:
                self.diverged_msg[b] = f"diverged at step {step}: non-finite state (not recorded)"
            else:
                k = int(np.argmax(np.abs(dev[b]) / self.hard))
                self.diverged_msg[b] = (f"diverged at step {step}: |{names[k]}| = {abs(dev[b, k]):.3g} "
                                        f"beyond the hard limit {self.hard[k]:.3g}; run stopped")
        for b in np.flatnonzero(active & ~bad & over_lin):
            if self.first_nonlinear[b] is None:
                self.first_nonlinear[b] = step
        return dev, bad

    def _check_one(self, step: int, states: np.ndarray, active: np.ndarray):
        """:meth:`check` of one finite trajectory inside the hard limits, on floats; None
        otherwise (the array path then writes the message)."""
        y = states[0].tolist()
        f = self._nd_factors
        dev = [y[0] * f[0], y[1] * f[1], y[2] * f[2], y[3] * f[3]]
        if self._reference_rows is not None:
            r = self._reference_rows[step % len(self._reference_rows)]
            dev = [dev[0] - r[0], dev[1] - r[1], dev[2] - r[2], dev[3] - r[3]]
        if not all(map(math.isfinite, y)) or not all(map(math.isfinite, dev)):
            return None
        if any(abs(d) > h for d, h in zip(dev, self._hard_floats)):
            return None
        if (active[0] and self.first_nonlinear[0] is None
                and any(abs(d) > b for d, b in zip(dev, self._lin_floats))):
            self.first_nonlinear[0] = step
        return np.array([dev]), np.zeros(1, dtype=bool)

    def status_of(self, b: int, steps_done: int, steps: int, spw: int) -> tuple[str, str]:
        if self.diverged_msg[b] is not None:
            return STATUS_DIVERGED, self.diverged_msg[b]
        if self.first_nonlinear[b] is not None:
            k = self.first_nonlinear[b]
            return STATUS_NONLINEAR, (f"left the linear range at step {k} (wingbeat {k / spw:.1f}); "
                                      f"completed {steps_done} of {steps} steps")
        return STATUS_OK, f"completed {steps_done} steps within the linear range"


@dataclass
class TrajectoryBuffer:
    """Growing per-trajectory histories of one run (times, states, loads, deviations), turned
    into :class:`SimulationResult` objects at the end."""

    n_traj: int
    times: list = field(default_factory=list)
    states: list = field(default_factory=list)
    loads: list = field(default_factory=list)
    devs: list = field(default_factory=list)

    def __post_init__(self):
        self.times = [[] for _ in range(self.n_traj)]
        self.states = [[] for _ in range(self.n_traj)]
        self.loads = [[] for _ in range(self.n_traj)]
        self.devs = [[] for _ in range(self.n_traj)]

    def add(self, b: int, t: float, y: np.ndarray, load, dev: np.ndarray) -> None:
        """Record one step. ``y`` is copied (a run loop may update its state rows in place);
        ``load`` (3 floats) and ``dev`` (4,) must not change afterwards (they are kept as given
        and turned into arrays in :meth:`results`)."""
        self.times[b].append(t)
        self.states[b].append(np.array(y, dtype=float))
        self.loads[b].append(load)
        self.devs[b].append(dev)

    def results(self, scheme: str, insect: str, spw: int, steps: int,
                monitor: StatusMonitor) -> list[SimulationResult]:
        out = []
        for b in range(self.n_traj):
            done = len(self.times[b]) - 1
            status, msg = monitor.status_of(b, done, steps, spw)
            out.append(SimulationResult(scheme, insect, spw, np.array(self.times[b]),
                                        np.array(self.states[b]).reshape(-1, 6),
                                        np.array(self.loads[b], dtype=float).reshape(-1, 3),
                                        np.array(self.devs[b], dtype=float).reshape(-1, 4), status, msg,
                                        monitor.first_nonlinear[b], steps))
        return out


def cycle_average(values: np.ndarray, samples_per_wingbeat: int) -> np.ndarray:
    """Running one-wingbeat trapezoid mean over windows [k, k+N]; (K+1-N, ...) values, the
    window centred on sample k + N/2."""
    n = samples_per_wingbeat
    v = np.asarray(values, dtype=float)
    if v.shape[0] <= n:
        return np.empty((0,) + v.shape[1:])
    c = np.concatenate([np.zeros((1,) + v.shape[1:]), np.cumsum(v, axis=0)])
    window_sum = c[n + 1:] - c[:-n - 1]                 # sum of samples k..k+N
    return (window_sum - 0.5 * (v[:-n] + v[n:])) / n


def compare_with_linear(result: SimulationResult, a_matrix_nd: np.ndarray,
                        initial_deviation_nd: np.ndarray, scales) -> dict:
    """Nonlinear response against the linear model x_k = expm(A k T) x0, once per wingbeat
    (the deviation from the periodic orbit at phase 0; T in c/U).  Relative error: max over the
    samples of |x_nl - x_lin|_inf / max_k |x_lin|_inf (norms per state scaled by the largest
    linear excursion of that state), up to the end of the linear range and over the whole run."""
    from scipy.linalg import expm
    n = result.steps_per_wingbeat
    strobe = result.deviation_nd[::n]
    if strobe.shape[0] < 2:
        return {"samples": int(strobe.shape[0])}
    t_wb = n * (result.times_s[1] - result.times_s[0]) / scales.time_s
    step = expm(np.asarray(a_matrix_nd, float) * t_wb)
    x0 = np.asarray(initial_deviation_nd, float)
    lin = [x0]
    for _ in range(strobe.shape[0] - 1):
        lin.append(step @ lin[-1])
    lin = np.array(lin)
    scale = float(np.max(np.abs(lin)))
    stop = strobe.shape[0]
    if result.first_nonlinear_step is not None:
        stop = max(1, result.first_nonlinear_step // n)
    if scale == 0.0:   # no disturbance: the linear response is zero, a relative error undefined
        rel_linear = rel_whole = None
    else:
        rel = np.max(np.abs(strobe - lin), axis=1) / scale
        rel_linear, rel_whole = float(np.max(rel[:stop])), float(np.max(rel))
    return {"samples": int(strobe.shape[0]),
            "max_rel_error_linear_range": rel_linear,
            "max_rel_error_whole_run": rel_whole,
            "final_deviation_nd": strobe[-1].tolist(), "final_linear_nd": lin[-1].tolist()}
