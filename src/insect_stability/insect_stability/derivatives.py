"""Non-dimensional stability derivatives by u-, w- and q-series about trim (paper §2.6, §3.1).

Each series varies one of u+, w+, q+ over ``SERIES_POINTS`` (the others and theta held at zero,
the wing kinematics held at trim), computes the cycle-mean X+, Z+, M+ with the quasi-steady
blade-element model, fits a cubic polynomial through the points (the paper fits curves to its
CFD series, Fig. 5) and takes the local tangent at zero. The nine derivatives are those of
Table 3; :mod:`insect_stability.linear_model` builds the system matrix (Eq. 28) from them.

Breakdown: the fits are linear in the data, so the tangents of the translational, rotational
and added-mass parts of the series (``insect_aero.cycle_means.LOAD_PARTS``) add up to the
derivative (to rounding). With an inflow model the induced velocity is re-solved at every
series point (so the derivative includes the inflow's response); the same series with the
induced velocity frozen at its trim value gives the ``frozen_inflow`` derivatives, and the
difference is the ``inflow_response``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from insect_aero.blade_element import WingModel, wing_model
from insect_aero.cycle_means import DEFAULT_PHASES, LOAD_PARTS, MeanCoefficients, cycle_geometry, mean_coefficients
from insect_aero.inflow import InflowModel, mean_loads
from insect_aero.insects import InsectParams
from insect_aero.kinematics import CONTROL_NAMES, ControlInputs, apply_control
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
    #: induced velocity (m/s) re-solved at each point; None without inflow
    induced_velocity_m_s: np.ndarray | None = None
    inflow_iterations: np.ndarray | None = None     # thrust evaluations of each momentum solve
    inflow_residual_n: np.ndarray | None = None     # momentum residual (N) at each point


@dataclass(frozen=True)
class DerivativeResult:
    derivatives: StabilityDerivatives
    series: tuple[Series, Series, Series]
    #: the derivatives of each load part (translational, rotational, added_mass); with an inflow
    #: model also frozen_inflow (induced velocity held at trim) and inflow_response (the rest)
    breakdown: dict = field(default_factory=dict)
    inflow: InflowModel | None = None
    #: d(v/U)/d(u+, w+, q+) of the induced velocity, from the same cubic fits; None without inflow
    induced_velocity_slopes: tuple[float, float, float] | None = None
    #: ``local``: d(v_ij/U)/d(u+, w+, q+) of every cell, (3, S, J), from the same cubic fits of
    #: the cell fields along the series (the disk mean's slopes are their area-weighted means)
    induced_field_slopes: np.ndarray | None = None


def _tangents(values: np.ndarray, data: np.ndarray) -> tuple[tuple[float, ...], float]:
    """Local tangents at 0 of cubic fits to the columns of ``data``, and the largest RMS residual."""
    tangents = []
    rms = 0.0
    for k in range(data.shape[1]):
        coeffs = np.polynomial.polynomial.polyfit(values, data[:, k], FIT_DEGREE)
        tangents.append(float(coeffs[1]))       # d/dv of the fitted cubic at v = 0
        fitted = np.polynomial.polynomial.polyval(values, coeffs)
        rms = max(rms, float(np.sqrt(np.mean((fitted - data[:, k]) ** 2))))
    return tuple(tangents), rms


def _row(mc: MeanCoefficients) -> tuple[float, float, float]:
    return (mc.x_nd, mc.z_nd, mc.m_nd)


def _series(model: WingModel, trim: TrimResult, insect: InsectParams, variable: str,
            points, n_phase: int, inflow: InflowModel):
    scales = reference_scales(insect)
    values = np.asarray(points, dtype=float)
    kin = trim.kinematics
    induced = trim.inflow_state if inflow.active else None
    geometry = cycle_geometry(model, kin, n_phase)     # the kinematics stay at trim along the series
    parts = ("total",) + LOAD_PARTS
    rows = {p: [] for p in parts}
    frozen, v_rows, iters, resid, fields = [], [], [], [], []
    for v in values:
        kwargs = {f"{variable}_nd": float(v)}
        means, solution = mean_loads(inflow, insect, model, kin, scales, n_phase=n_phase,
                                     start_m_s=induced, geometry=geometry, **kwargs)
        for p in parts:
            rows[p].append(_row(means.part(p)))
        if solution is not None:
            v_rows.append(solution.induced_velocity_m_s)
            iters.append(solution.iterations)
            resid.append(solution.residual_n)
            fields.append(solution.field_m_s)
            frozen.append(_row(mean_loads(inflow, insect, model, kin, scales, n_phase=n_phase,
                                          induced_m_s=induced, geometry=geometry, **kwargs)[0].total))
    base_means, _ = mean_loads(inflow, insect, model, kin, scales, n_phase=n_phase, induced_m_s=induced,
                               geometry=geometry)
    data = {p: np.array(rows[p]) - np.array(_row(base_means.part(p))) for p in parts}
    tangents = {}
    tangents["total"], rms = _tangents(values, data["total"])
    for p in LOAD_PARTS:
        tangents[p] = _tangents(values, data[p])[0]
    slope = None
    if inflow.active:
        tangents["frozen_inflow"] = _tangents(values, np.array(frozen) - np.array(_row(base_means.total)))[0]
        tangents["inflow_response"] = tuple(a - b for a, b in zip(tangents["total"], tangents["frozen_inflow"]))
        v_nd = (np.array(v_rows) - trim.induced_velocity_m_s) / scales.velocity_m_s
        slope = _tangents(values, v_nd[:, None])[0][0]
        if inflow.name == "local":
            cells = (np.array(fields) - trim.induced_field_m_s) / scales.velocity_m_s     # (P, S, J)
            coeffs = np.polynomial.polynomial.polyfit(values, cells.reshape(len(values), -1), FIT_DEGREE)
            slope = (slope, coeffs[1].reshape(cells.shape[1:]))
    d = data["total"]
    series = Series(variable, values, d[:, 0], d[:, 1], d[:, 2], rms,
                    np.array(v_rows) if inflow.active else None,
                    np.array(iters) if inflow.active else None,
                    np.array(resid) if inflow.active else None)
    return series, tangents, slope


def compute_derivatives(insect: InsectParams, trim: TrimResult, model: WingModel | None = None,
                        points=SERIES_POINTS, n_phase: int = DEFAULT_PHASES,
                        inflow: InflowModel | None = None) -> DerivativeResult:
    """The u-, w- and q-series about ``trim`` and the nine derivatives (local tangents), with
    their breakdown. ``inflow`` defaults to the model the trim was solved with (it must match)."""
    trim.require()
    inflow = inflow if inflow is not None else trim.inflow
    if inflow != trim.inflow:
        raise ValueError(f"derivatives with inflow {inflow.label!r} about a trim solved with {trim.inflow.label!r}")
    model = model if model is not None else wing_model(insect)
    out = [_series(model, trim, insect, var, points, n_phase, inflow) for var in ("u", "w", "q")]
    series = tuple(s for s, _t, _v in out)
    breakdown = {}
    for key in out[0][1]:
        (xu, zu, mu), (xw, zw, mw), (xq, zq, mq) = (t[key] for _s, t, _v in out)
        breakdown[key] = StabilityDerivatives(xu, zu, mu, xw, zw, mw, xq, zq, mq)
    total = breakdown.pop("total")
    slopes, field_slopes = None, None
    if inflow.name == "local":
        slopes = tuple(v[0] for _s, _t, v in out)
        field_slopes = np.stack([v[1] for _s, _t, v in out])
    elif inflow.active:
        slopes = tuple(v for _s, _t, v in out)
    return DerivativeResult(total, series, breakdown, inflow, slopes, field_slopes)


# ---------------------------------------------------------------- control derivatives
#
# Sun & Wang (2007, J Exp Biol 210:2714) compute the control derivatives as the stability ones:
# one input varied at a time about trim (body at rest), cycle-mean X+, Z+, M+, local tangent.
# Here the inputs are the four of insect_aero.kinematics.CONTROL_NAMES, in rad.

#: Input values of each control series (rad): +-2.5, 5, 10 degrees (the u-, w-, q-series span
#: +-0.1 U, which moves the strip angles of attack by a few degrees too).
CONTROL_SERIES_POINTS_RAD = tuple(float(np.radians(d)) for d in (-10.0, -5.0, -2.5, 0.0, 2.5, 5.0, 10.0))
#: The linearity range is the largest |input| of the series up to which the tangent predicts every
#: output that matters (|tangent| >= 10 % of the input's largest) within this fraction.
LINEARITY_TOLERANCE = 0.10


@dataclass(frozen=True)
class ControlSeries:
    input_name: str               # one of CONTROL_NAMES
    values_rad: np.ndarray
    x_nd: np.ndarray              # X+ minus its trim value
    z_nd: np.ndarray
    m_nd: np.ndarray
    tangents: tuple[float, float, float]   # dX+/d, dZ+/d, dM+/d at zero (per rad)
    fit_rms: float
    linear_range_rad: float       # see LINEARITY_TOLERANCE


@dataclass(frozen=True)
class ControlDerivativeResult:
    input_names: tuple[str, ...]
    series: tuple[ControlSeries, ...]

    def as_dict(self) -> dict[str, dict[str, float]]:
        """{input: {"X": dX+/d, "Z": dZ+/d, "M": dM+/d}} per rad."""
        return {s.input_name: dict(zip("XZM", s.tangents)) for s in self.series}

    def matrix(self) -> np.ndarray:
        """(3, n_inputs): rows X+, Z+, M+; columns the inputs (per rad)."""
        return np.array([s.tangents for s in self.series]).T


def _linear_range(values: np.ndarray, data: np.ndarray, tangents) -> float:
    slopes = np.abs(np.asarray(tangents))
    matters = slopes >= 0.1 * slopes.max() if slopes.max() > 0.0 else np.zeros(3, bool)
    order = np.argsort(np.abs(values))
    reach = 0.0
    for i in order:
        v = values[i]
        if v == 0.0:
            continue
        linear = np.asarray(tangents) * v
        dev = np.abs(data[i] - linear)[matters] / np.abs(linear[matters])
        if np.all(dev <= LINEARITY_TOLERANCE):
            reach = max(reach, abs(float(v)))
        else:
            break
    return reach


def compute_control_derivatives(insect: InsectParams, trim: TrimResult, model: WingModel | None = None,
                                points=CONTROL_SERIES_POINTS_RAD,
                                n_phase: int = DEFAULT_PHASES) -> ControlDerivativeResult:
    """The series in each control input about ``trim`` (body at rest) and the tangents."""
    trim.require()
    model = model if model is not None else wing_model(insect)
    scales = reference_scales(insect)
    values = np.asarray(points, dtype=float)
    base = mean_coefficients(model, trim.kinematics, scales, n_phase=n_phase)
    base_v = np.array([base.x_nd, base.z_nd, base.m_nd])
    out = []
    for name in CONTROL_NAMES:
        rows = []
        for v in values:
            kin = apply_control(trim.kinematics, ControlInputs.single(name, float(v)))
            mc = mean_coefficients(model, kin, scales, n_phase=n_phase)
            rows.append((mc.x_nd, mc.z_nd, mc.m_nd))
        data = np.array(rows) - base_v
        tangents, rms = [], 0.0
        for k in range(3):
            coeffs = np.polynomial.polynomial.polyfit(values, data[:, k], FIT_DEGREE)
            tangents.append(float(coeffs[1]))
            fitted = np.polynomial.polynomial.polyval(values, coeffs)
            rms = max(rms, float(np.sqrt(np.mean((fitted - data[:, k]) ** 2))))
        out.append(ControlSeries(name, values, data[:, 0], data[:, 1], data[:, 2], tuple(tangents), rms,
                                 _linear_range(values, data, tangents)))
    return ControlDerivativeResult(CONTROL_NAMES, tuple(out))
