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

The closed-loop matrix is this model with the law (control.sampled_closed_loop with Gamma_prev);
its eigenvalues are compared with the design's (the rigid-body model of the derivatives, A and B,
through the same function). The "open-loop A" is logm(Phi)/T: exact for the plant only up to the
absorbed u_{k+1} term (of the order of the blend's lead, ~2 % of a wingbeat's input impulse,
times the gains).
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
    a_open_nd: np.ndarray               # logm(Phi) / T, U/c
    open_eigenvalues_uc: np.ndarray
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


def identify_closed_loop(x: np.ndarray, u: np.ndarray, law: ControlLaw, skip=()) -> ClosedLoopIdentification:
    """``x`` (W+1, 4): deviations at the start of wingbeats 0..W; ``u`` (W, 4): the inputs of
    wingbeats 0..W-1 (rad, all four; the law's columns are used); ``skip``: wingbeats k whose
    transition k -> k+1 holds a disturbance."""
    x = np.asarray(x, float)
    u = np.asarray(u, float)[:, law.columns]
    if x.ndim != 2 or x.shape[1] != 4 or u.shape[0] != x.shape[0] - 1:
        raise IdentificationError(f"need x (W+1, 4) and u (W, m), got {x.shape} and {u.shape}")
    bad = set(int(k) for k in skip)
    ks = [k for k in range(1, u.shape[0]) if k not in bad]
    m = u.shape[1]
    reg = np.hstack([x[ks], u[[k - 1 for k in ks]], u[ks]])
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
    phi, gamma_prev, gamma = coef[:, :4], coef[:, 4:4 + m], coef[:, 4 + m:]
    res = out - reg @ coef.T
    ss = np.sum((out - out.mean(axis=0)) ** 2, axis=0)
    r2 = 1.0 - np.sum(res ** 2, axis=0) / np.where(ss > 0, ss, 1.0)
    period = law.period_nd
    a_open = np.real(logm(phi)) / period
    closed = ctl.sampled_closed_loop(phi, gamma, law.controller, law.delay_wingbeats, gamma_prev)
    design = _resolved_uc(law.eigenvalues_z, period, RESOLVED_Z)
    # every identified root down to a tenth of the floor, so a design root near the floor finds its match
    matched, rel = match_eigenvalues(design, _resolved_uc(np.linalg.eigvals(closed), period, 0.1 * RESOLVED_Z))
    return ClosedLoopIdentification(phi, gamma, gamma_prev, a_open, np.linalg.eigvals(a_open), closed, matched,
                                    design, rel, r2, int(rank), float(np.linalg.norm(res) / np.linalg.norm(out)), len(ks))
