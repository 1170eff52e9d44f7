"""Identification of a closed loop from one run with the control inputs known (issue 12 item 5):
the once-per-wingbeat model of the plant and, with the control law, the closed-loop matrix.

Data: the deviations x_k from the periodic orbit at the start of every wingbeat (the
stroboscopic samples) and the inputs u_k applied to wingbeat k. The kinematics blend u_k in over
the pronation centred on the start of wingbeat k (insect_aero.kinematics.controlled_wing_angles),
so the transition over wingbeat k feels u_{k-1} (first half-window), u_k and u_{k+1} (last
half-window). Least squares for

    x_{k+1} = Phi x_k + Gamma_prev u_{k-1} + Gamma u_k,

(the u_{k+1} term is a linear function of x_k and u_k under a law with a delay of one wingbeat
or more, and of earlier samples for longer delays, so from closed-loop data it cannot be told
apart and is absorbed: Phi and Gamma are those of the loop's own input path, which is what the
closed loop needs). Transitions across a disturbance are left out.

The open-loop A needs the u_{k+1} term separated, i.e. inputs that are not a function of the
states: a run with the law's dither (control_law.dither, a known excitation). Then least squares
for x_{k+1} = Phi_o x_k + Gamma_- u_{k-1} + Gamma_0 u_k + Gamma_+ u_{k+1} gives the plant's own
once-per-wingbeat map, and A = logm(Phi_o)/T (``a_open_nd``; None without a dither, where the
regressors are collinear up to the fit's residual).

The closed-loop matrix is the first model with the law (control.sampled_closed_loop with Gamma_prev);
its eigenvalues are compared with the design's (the rigid-body model of the derivatives, A and B,
through the same function). logm(Phi)/T of the phase-0 fit is not the plant's A: it carries the
absorbed u_{k+1} term (kept as ``a_absorbed_nd`` to show it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import logm

from . import control as ctl
from .control_law import ControlLaw
from .identification import IdentificationError, match_eigenvalues

#: closed-loop eigenvalues compared: |z| per wingbeat at least this. A mode that decays more than
#: tenfold within one wingbeat is not resolved by once-per-wingbeat samples (and is beyond the
#: cycle-average model's range, docs/control.md §5); the delayed model's dead-beat part is z = 0.
RESOLVED_Z = 0.1
#: relative singular value below which a combination of regressors counts as not excited
RCOND = 1e-8


@dataclass(frozen=True)
class ClosedLoopIdentification:
    phi: np.ndarray                     # (4, 4)
    gamma: np.ndarray                   # (4, m) on u_k
    gamma_prev: np.ndarray              # (4, m) on u_{k-1}
    a_absorbed_nd: np.ndarray           # logm(Phi) / T with u_{k+1} absorbed (not the plant's A)
    a_open_nd: np.ndarray | None        # logm(Phi_o) / T, the plant, U/c (None: no dither in the run)
    open_eigenvalues_uc: np.ndarray | None
    closed_matrix: np.ndarray           # control.sampled_closed_loop layout
    closed_eigenvalues_uc: np.ndarray   # matched to design_eigenvalues_uc, same order
    design_eigenvalues_uc: np.ndarray   # the law's closed-loop eigenvalues (rigid-body model), |z| >= RESOLVED_Z
    relative_difference: np.ndarray     # |identified - design| / |design|, per eigenvalue
    fit_r2: np.ndarray                  # per state row
    regressor_rank: int                 # of x_k, u_{k-1}, u_k (4 + 2m when the inputs are independent)
    relative_residual: float
    n_transitions: int


def _resolved_uc(z: np.ndarray, period: float, floor: float) -> np.ndarray:
    z = np.asarray(z, complex)
    return np.log(z[np.abs(z) >= floor]) / period


def _fit(x: np.ndarray, u: np.ndarray, skip, lags=(-1, 0)) -> tuple:
    """Least squares for x_{k+1} = Phi x_k + sum_l Gamma_l u_{k+l} over the k not in ``skip``:
    (Phi, [Gamma_l], r2, relative residual, rank, transitions)."""
    if x.ndim != 2 or x.shape[1] != 4 or u.shape[0] != x.shape[0] - 1:
        raise IdentificationError(f"need x (W+1, 4) and u (W, m), got {x.shape} and {u.shape}")
    bad = set(int(k) for k in skip)
    ks = [k for k in range(-min(lags), u.shape[0] - max(lags)) if k not in bad]
    m = u.shape[1]
    reg = np.hstack([x[ks]] + [u[[k + lag for k in ks]] for lag in lags])
    out = x[[k + 1 for k in ks]]
    if reg.shape[0] < 2 * reg.shape[1]:
        raise IdentificationError(f"{reg.shape[0]} transitions for {reg.shape[1]} unknowns per row")
    scale = np.max(np.abs(reg), axis=0)
    scale[scale == 0] = 1.0
    # minimum-norm solution: under a law the inputs can be collinear (lqr drives dPhi and dalpha1
    # from nearly the same state combination); only their combinations that occur are
    # identified, which is what the closed loop with the same law uses
    sol, _, rank, _ = np.linalg.lstsq(reg / scale, out, rcond=RCOND)
    if rank < 4 + m:
        raise IdentificationError(f"regressors of rank {rank} < {4 + m}: the run does not excite the state "
                                  "and the inputs enough")
    coef = (sol / scale[:, None]).T
    res = out - reg @ coef.T
    ss = np.sum((out - out.mean(axis=0)) ** 2, axis=0)
    r2 = 1.0 - np.sum(res ** 2, axis=0) / np.where(ss > 0, ss, 1.0)
    gammas = [coef[:, 4 + i * m:4 + (i + 1) * m] for i in range(len(lags))]
    return coef[:, :4], gammas, r2, float(np.linalg.norm(res) / np.linalg.norm(out)), int(rank), len(ks)


def identify_closed_loop(x: np.ndarray, u: np.ndarray, law: ControlLaw, skip=()) -> ClosedLoopIdentification:
    """``x`` (W+1, 4): deviations at the start of wingbeats 0..W; ``u`` (W+1, 4): the inputs of
    wingbeats 0..W (rad, all four; the law's columns are used); ``skip``: wingbeats k whose
    transition k -> k+1 holds a disturbance."""
    x = np.asarray(x, float)
    u = np.asarray(u, float)[:, law.columns]
    if u.shape[0] != x.shape[0]:
        raise IdentificationError(f"need the inputs of wingbeats 0..W ({x.shape[0]}), got {u.shape[0]}")
    phi, (gamma_prev, gamma), r2, rel_res, rank, n = _fit(x, u[:-1], skip)
    period = law.period_nd
    a_open = None
    closed = ctl.sampled_closed_loop(phi, gamma, law.controller, law.delay_wingbeats, gamma_prev)
    if law.dither_rad > 0.0:
        # x padded by one row: the last transition needs u_{W+1}, which the run does not have
        phi_o, (g_prev, g_now, g_next), r2, rel_res, rank, n = _fit(np.vstack([x, x[-1:]]), u, skip, lags=(-1, 0, 1))
        a_open = np.real(logm(phi_o)) / period
        # the closed loop of the plant's model: u_{k+1} is the law's row applied to xi_{k+1}
        # (with a delay >= 1 it does not read x_{k+1}, the block the u_{k+1} term changes)
        base = ctl.sampled_closed_loop(phi_o, g_now, law.controller, law.delay_wingbeats, g_prev)
        n_x = 4 * (law.delay_wingbeats + 1)
        u_row = base[n_x:n_x + len(law.inputs)]
        closed = base.copy()
        closed[:4] += g_next @ (u_row @ base)
    design = _resolved_uc(law.eigenvalues_z, period, RESOLVED_Z)
    # every identified root down to a tenth of the floor, so a design root near the floor finds its match
    matched, rel = match_eigenvalues(design, _resolved_uc(np.linalg.eigvals(closed), period, 0.1 * RESOLVED_Z))
    return ClosedLoopIdentification(phi, gamma, gamma_prev, np.real(logm(phi)) / period, a_open,
                                    None if a_open is None else np.linalg.eigvals(a_open), closed, matched,
                                    design, rel, r2, rank, rel_res, n)


# ---------------------------------------------------------------------------- online
#: the convergence defaults of :class:`OnlineClosedLoop` (as the open-loop estimator's)
DEFAULT_WINDOW = 5
DEFAULT_MAX_RELATIVE_RESIDUAL = 0.05


@dataclass(frozen=True)
class OnlineClosedLoopEstimate:
    wingbeat: int                          # the fit used the transitions of wingbeats 0 .. wingbeat
    identification: ClosedLoopIdentification
    n_events: int                          # disturbances inside the data (transitions left out)
    converged: bool


class _Rows:
    """An (N, width) float array that grows by one row at a time, amortised O(1) per row."""

    def __init__(self, width: int):
        self._data = np.zeros((64, width))
        self._have = np.zeros(64, bool)
        self.width = width

    def put(self, i: int, row) -> None:
        if i >= self._data.shape[0]:
            grow = max(2 * self._data.shape[0], i + 1)
            self._data = np.vstack([self._data, np.zeros((grow - self._data.shape[0], self.width))])
            self._have = np.concatenate([self._have, np.zeros(grow - self._have.shape[0], bool)])
        self._data[i] = row
        self._have[i] = True

    def has(self, i: int) -> bool:
        return 0 <= i < self._have.shape[0] and bool(self._have[i])

    def complete(self, n: int) -> bool:
        """Rows 0 .. n - 1 are all in."""
        return n <= self._have.shape[0] and bool(np.all(self._have[:n]))

    def first(self, n: int) -> np.ndarray:
        return self._data[:n]


class OnlineClosedLoop:
    """Closed-loop identification as the data arrive (the estimator node with a controller).

    Stores only what :func:`identify_closed_loop` reads: the stroboscopic deviation x_k (the
    state at the first step of wingbeat k), the applied inputs u_k of wingbeat k and the
    wingbeats whose transition holds a disturbance. :meth:`estimate` for wingbeat W is
    ``identify_closed_loop(x_0..x_W, u_0..u_W, law, skip)`` on exactly those arrays, so an
    estimate equals the offline identification of the same run's recorded states and controls.
    Its cost is one least-squares fit of W rows by 4 + 2m (4 + 3m with a dither) columns and a
    few matrix functions of 4 x 4 to (4(D+1) + mD) x (4(D+1) + mD) matrices: the per-wingbeat
    samples only, never the steps in between.

    Converged: at least ``min_events`` disturbances in the data, the fit's relative residual
    below ``max_relative_residual``, and the matched closed-loop eigenvalues of the last
    ``window`` estimates within ``tolerance`` (relative) of the newest.
    """

    def __init__(self, law: ControlLaw, steps_per_wingbeat: int, min_events: int = 4, tolerance: float = 0.01,
                 window: int = DEFAULT_WINDOW, max_relative_residual: float = DEFAULT_MAX_RELATIVE_RESIDUAL):
        self.law = law
        self.spw = int(steps_per_wingbeat)
        self.min_events = int(min_events)
        self.tolerance = float(tolerance)
        self.window = int(window)
        self.max_rel = float(max_relative_residual)
        self._x = _Rows(4)
        self._u = _Rows(4)
        self._skip: set[int] = set()
        self._history: list[np.ndarray] = []

    def add_state(self, step: int, deviation_nd) -> None:
        """A body state's deviation; only the first step of a wingbeat is kept."""
        if step % self.spw == 0:
            self._x.put(step // self.spw, np.asarray(deviation_nd, float))

    def add_control(self, wingbeat: int, inputs_rad) -> None:
        """The inputs applied to ``wingbeat`` (dPhi, dphibar, dalpha1, dalpha2), rad."""
        self._u.put(int(wingbeat), np.asarray(inputs_rad, float))

    def add_event(self, effective_step: int) -> None:
        """A disturbance applied at ``effective_step`` (before that step's state): the transition
        of the wingbeat k with k T < t <= (k + 1) T holds it and is left out."""
        self._skip.add(-(-int(effective_step) // self.spw) - 1)

    def ready(self, wingbeat: int) -> bool:
        """x_0 .. x_W and u_0 .. u_W are all in."""
        return self._x.complete(wingbeat + 1) and self._u.complete(wingbeat + 1)

    def estimate(self, wingbeat: int) -> OnlineClosedLoopEstimate | None:
        """The identification from wingbeats 0 .. ``wingbeat`` (None: not enough data yet)."""
        w = int(wingbeat)
        if not self.ready(w):
            return None
        skip = sorted(k for k in self._skip if k < w)
        if not skip:
            # before the first disturbance the deviations are the orbit's rounding noise
            return None
        try:
            ident = identify_closed_loop(self._x.first(w + 1), self._u.first(w + 1), self.law, skip)
        except (IdentificationError, np.linalg.LinAlgError, ValueError):
            return None
        ev = ident.closed_eigenvalues_uc
        self._history.append(ev)
        del self._history[:-self.window]
        stable = len(self._history) == self.window and all(
            np.max(match_eigenvalues(ev, old)[1]) < self.tolerance for old in self._history[:-1])
        converged = bool(stable and ident.relative_residual < self.max_rel and len(skip) >= self.min_events)
        return OnlineClosedLoopEstimate(w, ident, len(skip), converged)
