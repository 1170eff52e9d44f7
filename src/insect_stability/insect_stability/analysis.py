"""The hover-analysis pipeline (Sun, Wang & Xiong 2007, §2.6-2.7, §3.1-3.4):

insect -> trim (Eq. 24, §3.1) -> derivatives (u-, w-, q-series, §2.6, Table 3) -> system matrix
A (Eq. 28) -> natural modes (§2.7, §3.2, Tables 4-5) -> approximate roots (Eqs. 31, 34-38,
Table 7) -> the rigid-body check of §3.3.1 (largest |lambda| / n against 2 pi); and, for the four
paper insects, the same eigen-analysis fed with the paper's own Table 3
(:func:`insect_stability.paper.eigen_from_paper_derivatives`).

:func:`analyse_insect` returns one frozen :class:`HoverAnalysis`; a trim failure is recorded in it
(``error``), never raised, so a batch goes on with the other insects.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from insect_aero.inflow import NO_INFLOW, InflowModel
from insect_aero.insects import BUILTIN_INSECTS, PAPER_INSECTS, InsectParams, load_insect
from insect_aero.nondim import ReferenceScales, reference_scales

from .approx_roots import ApproximateRoots, approximate_roots
from .derivative_terms import DerivativeTerms, derivative_terms
from .derivatives import (ControlDerivativeResult, DerivativeResult, StabilityDerivatives,
                          compute_control_derivatives, compute_derivatives)
from .linear_model import (STATE_NAMES, EigenAnalysis, analyse_derivatives, eigen_to_json, input_matrix,
                           input_matrix_si)
from .paper import PaperReproduction, eigen_from_paper_derivatives, paper_values
from .trim import TrimResult, solve_trim


@dataclass(frozen=True)
class HoverAnalysis:
    insect: InsectParams
    paper_name: str | None             # the paper's name for a built-in insect, else None
    scales: ReferenceScales
    trim: TrimResult
    derivatives: StabilityDerivatives | None
    eigen: EigenAnalysis | None
    approx: ApproximateRoots | None
    from_paper: PaperReproduction | None
    paper: dict
    error: str | None
    timings_s: dict = field(default_factory=dict)
    inflow: InflowModel = NO_INFLOW
    derivative_result: DerivativeResult | None = None   # series and breakdown behind ``derivatives``
    terms: DerivativeTerms | None = None                 # closed-form terms of the rotational/added-mass parts
    control: ControlDerivativeResult | None = None   # control derivatives (Sun & Wang 2007)

    @property
    def input_matrix_nd(self):
        """B of dx/dt = A x + B u (time unit c/U, inputs in rad), or None without a trim."""
        return None if self.control is None else input_matrix(self.control.matrix(), self.scales)

    @property
    def ok(self) -> bool:
        return self.error is None

    def to_json_dict(self) -> dict:
        t = self.trim
        out = {
            "name": self.insect.name,
            "ok": self.ok,
            "error": self.error,
            "reference_scales": {
                "chord_m": self.scales.chord_m, "velocity_m_s": self.scales.velocity_m_s,
                "time_s": self.scales.time_s, "wingbeat_frequency_hz": self.scales.wingbeat_frequency_hz,
                "mass_nd": self.scales.mass_nd, "inertia_nd": self.scales.inertia_nd,
                "gravity_nd": self.scales.gravity_nd, "weight_coefficient": self.scales.weight_coefficient,
            },
            "trim": {
                "alpha_d_deg": t.alpha_down_deg, "alpha_u_deg": t.alpha_up_deg,
                "mean_stroke_angle_deg": t.mean_stroke_deg,
                "residuals": {"lift": t.residuals[0], "horizontal": t.residuals[1], "moment": t.residuals[2]},
                "weight_coefficient": t.weight_coefficient,
                "success": t.success, "message": t.message,
            },
            "timings_s": dict(self.timings_s),
        }
        if self.derivatives is not None:
            out["derivatives_nd"] = self.derivatives.as_dict()
        if self.derivative_result is not None:
            out["derivative_breakdown_nd"] = {k: v.as_dict() for k, v in self.derivative_result.breakdown.items()}
        if self.terms is not None:
            out["derivative_terms_nd"] = self.terms.as_dict()
        if self.eigen is not None:
            eig = eigen_to_json(self.eigen)
            out.update({k: v for k, v in eig.items() if k != "source"})
        if self.control is not None:
            b_nd = self.input_matrix_nd
            out["control_inputs"] = list(self.control.input_names)
            out["control_derivatives_nd"] = self.control.as_dict()
            out["control_series"] = {
                c.input_name: {"values_rad": [float(v) for v in c.values_rad],
                               "x_nd": [float(v) for v in c.x_nd], "z_nd": [float(v) for v in c.z_nd],
                               "m_nd": [float(v) for v in c.m_nd], "fit_rms": c.fit_rms,
                               "linear_range_rad": c.linear_range_rad} for c in self.control.series}
            out["B_nd"] = [[float(x) for x in row] for row in b_nd]
            out["B_si"] = [[float(x) for x in row] for row in input_matrix_si(b_nd, self.scales)]
            out["B_layout"] = {"rows": list(STATE_NAMES), "columns": list(self.control.input_names),
                               "B_nd_time_unit": "c/U", "B_si_units": "states in m/s, m/s, rad/s, rad; "
                                                                     "time in s; inputs in rad"}
        if self.approx is not None:
            out["approximate_eigenvalues_Uc"] = self.approx.as_dict()
        if self.from_paper is not None:
            out["from_paper_derivatives"] = self.from_paper.to_json_dict()
        if self.paper:
            out["paper"] = self.paper
        return out

    def inflow_json_dict(self) -> dict:
        """The inflow model, its induced velocity at trim (m/s and in U) and the momentum solves."""
        t = self.trim
        out = {"model": self.inflow.name, "label": self.inflow.label,
               "induced_power_factor": self.inflow.induced_power_factor,
               "induced_velocity_m_s": t.induced_velocity_m_s,
               "induced_velocity_U": t.induced_velocity_m_s / self.scales.velocity_m_s,
               "trim_momentum_residual_n": t.inflow_residual_n}
        if self.inflow.name == "local":
            out["n_sectors"] = self.inflow.n_sectors
        dr = self.derivative_result
        if dr is not None and dr.induced_velocity_slopes is not None:
            out["induced_velocity_slopes_U"] = dict(zip(("du", "dw", "dq"), dr.induced_velocity_slopes))
            out["series_solver"] = {
                s.variable: {"iterations": [int(i) for i in s.inflow_iterations],
                             "max_abs_residual_n": float(max(abs(r) for r in s.inflow_residual_n)),
                             "induced_velocity_m_s": [float(v) for v in s.induced_velocity_m_s]}
                for s in dr.series}
        return out


def analyse_insect(insect: InsectParams | str, paper_name: str | None = None,
                   with_paper_check: bool = True, inflow: InflowModel = NO_INFLOW,
                   with_control: bool = True) -> HoverAnalysis:
    """Run the pipeline for one insect (a built-in name, a YAML path, or parameters).

    ``paper_name`` selects the paper's values to compare with; it defaults to the name when a
    built-in name is given (a user's file is never matched to the paper by its 'name' field).
    ``inflow`` selects the induced-velocity model of trim and derivatives (``insect_aero.inflow``).
    ``with_control`` False leaves out the control derivatives (``control`` None), which a
    stability sweep does not use.
    Raises :class:`insect_aero.insects.InsectParameterError` for an unknown name or a bad file.
    """
    if isinstance(insect, str):
        if insect in BUILTIN_INSECTS and paper_name is None:
            paper_name = insect
        insect = load_insect(insect)
    timings = {}
    t0 = time.perf_counter()
    scales = reference_scales(insect)
    trim = solve_trim(insect, inflow=inflow)
    timings["trim"] = time.perf_counter() - t0
    paper = paper_values(paper_name) if paper_name else {}
    from_paper = None
    if with_paper_check and paper_name in PAPER_INSECTS:
        from_paper = eigen_from_paper_derivatives(paper_name)
    if not trim.success:
        return HoverAnalysis(insect, paper_name, scales, trim, None, None, None, from_paper, paper,
                             trim.message, timings, inflow)
    t1 = time.perf_counter()
    derivative_result = compute_derivatives(insect, trim)
    derivatives = derivative_result.derivatives
    terms = derivative_terms(insect, trim)
    control = compute_control_derivatives(insect, trim) if with_control else None
    t2 = time.perf_counter()
    timings["derivatives"] = t2 - t1
    eigen = analyse_derivatives(derivatives, scales, source="derivatives")
    approx = approximate_roots(derivatives, scales)
    timings["eigen"] = time.perf_counter() - t2
    return HoverAnalysis(insect, paper_name, scales, trim, derivatives, eigen, approx, from_paper, paper,
                         None, timings, inflow, derivative_result, terms, control=control)


def paper_derivative_swaps(hover: HoverAnalysis) -> dict[str, EigenAnalysis]:
    """Which derivative moves which mode: the eigen-analysis with one of our nine derivatives
    replaced by the paper's Table 3 value (the others ours), per derivative name; empty without
    our derivatives or the paper's."""
    paper3 = hover.paper.get("table3") if hover.paper else None
    if hover.derivatives is None or not paper3:
        return {}
    ours = hover.derivatives.as_dict()
    out = {}
    for name in ours:
        swapped = dict(ours, **{name: paper3[name]})
        out[name] = analyse_derivatives(StabilityDerivatives.from_mapping(swapped), hover.scales,
                                        source=f"ours with the paper's {name}")
    return out


def relative_difference(ours: float, paper: float) -> float:
    """(ours - paper) / |paper|, nan for a zero paper value."""
    return (ours - paper) / abs(paper) if paper != 0.0 else math.nan
