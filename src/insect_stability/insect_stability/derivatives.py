"""Non-dimensional stability derivatives by u-, w- and q-series about trim (paper §2.6, §3.1).

Each series varies one of u+, w+, q+ over ``SERIES_POINTS`` (the others and theta held at zero,
the wing kinematics held at trim), computes the cycle-mean X+, Z+, M+ with the quasi-steady
blade-element model, fits a cubic polynomial through the points (the paper fits curves to its
CFD series, Fig. 5) and takes the local tangent at zero. The nine derivatives are those of
Table 3; :mod:`insect_stability.linear_model` builds the system matrix (Eq. 28) from them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from insect_aero.blade_element import WingModel, wing_model
from insect_aero.cycle_means import DEFAULT_PHASES, mean_coefficients
from insect_aero.insects import InsectParams
from insect_aero.nondim import reference_scales

from .trim import TrimResult

#: Disturbance values of each series (non-dimensional); symmetric, within the paper's small-
#: disturbance range (its Fig. 5 spans about +-0.2 for u+ and w+).
SERIES_POINTS = (-0.1, -0.05, -0.025, 0.0, 0.025, 0.05, 0.1)
FIT_DEGREE = 3
DERIVATIVE_NAMES = ("Xu", "Zu", "Mu", "Xw", "Zw", "Mw", "Xq", "Zq", "Mq")


@dataclass(frozen=True)
class StabilityDerivatives:
    """The nine non-dimensional derivatives of Table 3 (X+, Z+, M+ with respect to u+, w+, q+)."""

    Xu: float
    Zu: float
    Mu: float
    Xw: float
    Zw: float
    Mw: float
    Xq: float
    Zq: float
    Mq: float

    def as_dict(self) -> dict[str, float]:
        return {name: float(getattr(self, name)) for name in DERIVATIVE_NAMES}

    @classmethod
    def from_mapping(cls, values) -> "StabilityDerivatives":
        return cls(**{name: float(values[name]) for name in DERIVATIVE_NAMES})


@dataclass(frozen=True)
class Series:
    variable: str                 # "u", "w" or "q"
    values_nd: np.ndarray         # the disturbance values
    x_nd: np.ndarray              # X+ minus its trim value
    z_nd: np.ndarray
    m_nd: np.ndarray
    fit_rms: float                # RMS residual of the cubic fits (non-dimensional)


@dataclass(frozen=True)
class DerivativeResult:
    derivatives: StabilityDerivatives
    series: tuple[Series, Series, Series]


def _series(model: WingModel, trim: TrimResult, insect: InsectParams, variable: str,
            points, n_phase: int) -> tuple[Series, tuple[float, float, float]]:
    scales = reference_scales(insect)
    values = np.asarray(points, dtype=float)
    rows = []
    for v in values:
        kwargs = {f"{variable}_nd": float(v)}
        mc = mean_coefficients(model, trim.kinematics, scales, n_phase=n_phase, **kwargs)
        rows.append((mc.x_nd, mc.z_nd, mc.m_nd))
    data = np.array(rows)
    base = mean_coefficients(model, trim.kinematics, scales, n_phase=n_phase)
    data -= np.array([base.x_nd, base.z_nd, base.m_nd])
    tangents = []
    rms = 0.0
    for k in range(3):
        coeffs = np.polynomial.polynomial.polyfit(values, data[:, k], FIT_DEGREE)
        tangents.append(float(coeffs[1]))       # d/dv of the fitted cubic at v = 0
        fitted = np.polynomial.polynomial.polyval(values, coeffs)
        rms = max(rms, float(np.sqrt(np.mean((fitted - data[:, k]) ** 2))))
    return Series(variable, values, data[:, 0], data[:, 1], data[:, 2], rms), tuple(tangents)


def compute_derivatives(insect: InsectParams, trim: TrimResult, model: WingModel | None = None,
                        points=SERIES_POINTS, n_phase: int = DEFAULT_PHASES) -> DerivativeResult:
    """The u-, w- and q-series about ``trim`` and the nine derivatives (local tangents)."""
    trim.require()
    model = model if model is not None else wing_model(insect)
    su, (xu, zu, mu) = _series(model, trim, insect, "u", points, n_phase)
    sw, (xw, zw, mw) = _series(model, trim, insect, "w", points, n_phase)
    sq, (xq, zq, mq) = _series(model, trim, insect, "q", points, n_phase)
    return DerivativeResult(StabilityDerivatives(xu, zu, mu, xw, zw, mw, xq, zq, mq), (su, sw, sq))
