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
