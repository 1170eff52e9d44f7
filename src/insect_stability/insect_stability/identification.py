"""Identification of the system matrix A from disturbance responses (pure array functions; the
estimator node calls them online on body-state streams).

Inputs are sampled histories of the non-dimensional deviations from the periodic orbit,
state order (du+, dw+, dq+, dtheta) (paper Eq. 27), time in units of c/U; outputs a frozen
:class:`IdentificationResult` with A in U/c units.

* :func:`identify_stroboscopic`: samples once per wingbeat (the same phase), least squares for
  x_{k+1} = Phi x_k over all runs, A = log(Phi) / T.  The eigenvalues of Phi are the Floquet
  multipliers.  Exact for a linear time-periodic system sampled at a fixed phase.
* :func:`identify_equation_error`: the running one-wingbeat mean xbar of the deviations and its
  exact derivative xbar'(t) = (x(t + T/2) - x(t - T/2)) / T, then least squares for
  xbar' = A xbar (equation error on cycle-averaged states, the rigid-body model's own form).

Fit quality: ``fit_r2`` is 1 - ||residual||^2 / ||target - mean||^2 per state row, and
``relative_residual`` = ||residual||_F / ||target||_F.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
from scipy.linalg import logm

from .linear_model import system_matrix


class IdentificationError(ValueError):
    """The data cannot determine A (too few samples, rank deficient, non-finite)."""


@dataclass(frozen=True)
class IdentificationResult:
    method: str
    a_matrix_nd: np.ndarray                 # (4, 4), U/c units
    eigenvalues_nd: np.ndarray              # of A, U/c units
    fit_r2: np.ndarray                      # (4,) per state row
    relative_residual: float
    n_samples: int
    condition_number: float
    floquet_multipliers: np.ndarray | None = None   # stroboscopic method only
    phi: np.ndarray | None = None

    def as_dict(self) -> dict:
        d = {"method": self.method, "A_nd": self.a_matrix_nd.tolist(),
             "eigenvalues_nd": [[float(v.real), float(v.imag)] for v in self.eigenvalues_nd],
             "fit_r2": [float(v) for v in self.fit_r2],
             "relative_residual": float(self.relative_residual), "n_samples": int(self.n_samples),
             "condition_number": float(self.condition_number)}
        if self.floquet_multipliers is not None:
            d["floquet_multipliers"] = [[float(v.real), float(v.imag)] for v in self.floquet_multipliers]
        return d


def _as_runs(runs) -> list[np.ndarray]:
    if isinstance(runs, np.ndarray) and runs.ndim == 2:
        runs = [runs]
    out = []
    for r in runs:
        a = np.asarray(r, dtype=float)
        if a.ndim != 2 or a.shape[1] != 4:
            raise IdentificationError(f"each run must be an array (K, 4) of deviations, got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise IdentificationError("state history contains non-finite values")
        out.append(a)
    return out


def _least_squares(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, float]:
    """M minimising ||y - x M^T||; returns (M, r2 per column, relative residual, cond)."""
    if x.shape[0] < x.shape[1]:
        raise IdentificationError(f"need at least {x.shape[1]} samples, got {x.shape[0]}")
    # column scaling for conditioning
    scale = np.max(np.abs(x), axis=0)
    if np.any(scale == 0):
        raise IdentificationError("a state never moves in the data: A is not identifiable")
    xs = x / scale
    sol, _, rank, sv = np.linalg.lstsq(xs, y, rcond=None)
    if rank < x.shape[1]:
        raise IdentificationError(f"regressor matrix has rank {rank} < {x.shape[1]}: excite more "
                                  "independent disturbances")
    m = (sol / scale[:, None]).T
    res = y - x @ m.T
    ss = np.sum((y - y.mean(axis=0)) ** 2, axis=0)
    ss[ss == 0] = 1.0
    r2 = 1.0 - np.sum(res ** 2, axis=0) / ss
    rel = float(np.linalg.norm(res) / max(np.linalg.norm(y), 1e-300))
    return m, r2, rel, float(sv[0] / sv[-1])


def identify_stroboscopic(runs, period_nd: float) -> IdentificationResult:
    """``runs``: list of arrays (K_i + 1, 4), deviations sampled once per wingbeat at a fixed
    phase; ``period_nd``: the wingbeat period in c/U."""
    runs = _as_runs(runs)
    x0 = np.vstack([r[:-1] for r in runs])
    x1 = np.vstack([r[1:] for r in runs])
    phi, r2, rel, cond = _least_squares(x0, x1)
    mult = np.linalg.eigvals(phi)
    if np.any(np.abs(mult) == 0) or np.any((np.abs(np.imag(mult)) < 1e-14) & (np.real(mult) < 0)):
        raise IdentificationError(f"Phi has a multiplier on the negative real axis or at 0 "
                                  f"({mult}); log(Phi) is not real (sample more than once per mode period)")
    a = np.real(logm(phi)) / period_nd
    return IdentificationResult("stroboscopic", a, np.linalg.eigvals(a), r2, rel, x0.shape[0],
                                cond, mult, phi)


def running_mean_and_rate(x: np.ndarray, samples_per_period: int, period_nd: float):
    """Trapezoid one-period running mean over [k, k+N] and its exact rate (x_{k+N} - x_k) / T."""
    n = int(samples_per_period)
    if x.shape[0] <= n:
        raise IdentificationError(f"a run needs more than one wingbeat of samples ({n}), got {x.shape[0]}")
    c = np.concatenate([np.zeros((1, x.shape[1])), np.cumsum(x, axis=0)])
    mean = (c[n + 1:] - c[:-n - 1] - 0.5 * (x[:-n] + x[n:])) / n
    rate = (x[n:] - x[:-n]) / period_nd
    return mean, rate


def identify_equation_error(runs, samples_per_wingbeat: int, period_nd: float,
                            stride: int = 1) -> IdentificationResult:
    """``runs``: list of arrays (K_i + 1, 4) sampled ``samples_per_wingbeat`` times per wingbeat
    (uniformly); least squares for xbar' = A xbar on the running one-wingbeat means."""
    runs = _as_runs(runs)
    means, rates = [], []
    for r in runs:
        m, d = running_mean_and_rate(r, samples_per_wingbeat, period_nd)
        means.append(m[::stride])
        rates.append(d[::stride])
    a, r2, rel, cond = _least_squares(np.vstack(means), np.vstack(rates))
    return IdentificationResult("equation-error", a, np.linalg.eigvals(a), r2, rel,
                                int(sum(m.shape[0] for m in means)), cond)


def system_matrix_from_derivatives(derivs, mass_nd: float, inertia_nd: float, gravity_nd: float) -> np.ndarray:
    """Paper Eq. 28 from the nine non-dimensional derivatives (object with Xu ... Mq) and m+, I+,
    g+ given as numbers: :func:`insect_stability.linear_model.system_matrix` (one implementation)."""
    return system_matrix(derivs, SimpleNamespace(mass_nd=mass_nd, inertia_nd=inertia_nd, gravity_nd=gravity_nd))


def sort_eigenvalues(ev) -> np.ndarray:
    """Complex pairs first (positive imaginary part first), then real ones by decreasing value."""
    ev = np.asarray(ev, dtype=complex)
    return np.array(sorted(ev, key=lambda v: (abs(v.imag) < 1e-12, -v.real if abs(v.imag) < 1e-12 else 0.0,
                                              -v.imag)))


def match_eigenvalues(reference, other) -> tuple[np.ndarray, np.ndarray]:
    """Pair each reference eigenvalue with the nearest unused one of ``other``; returns
    (other reordered, relative distance |o - r| / |r|)."""
    ref = np.asarray(reference, complex)
    pool = list(np.asarray(other, complex))
    out = []
    for r in ref:
        k = int(np.argmin([abs(p - r) for p in pool]))
        out.append(pool.pop(k))
    out = np.array(out)
    return out, np.abs(out - ref) / np.maximum(np.abs(ref), 1e-300)
