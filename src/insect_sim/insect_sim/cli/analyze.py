"""`insect-hover analyze`: trim, derivatives, eigenmodes and approximate roots of hovering insects,
compared table by table with Sun, Wang & Xiong (2007) (Tables 2, 3, 4, 5, 7 and §3.3.1).

    insect-hover analyze --insect hoverfly|dronefly|cranefly|hawkmoth|bumblebee|all|PATH.yaml
                         [--inflow MODEL[,MODEL...]] [--json | --markdown]

``--inflow``: the induced-velocity models (``insect_aero.inflow``): ``none`` (default; the plain
quasi-steady model), ``uniform`` (actuator-disk momentum theory, Ellington's k = 1), ``uniform:K``,
``local`` (blade-element momentum theory per annulus x stroke sector, 16 sectors) or
``local:K[:N]`` (N sectors); several, comma-separated, are analysed side by side (the first one fills the
top-level JSON keys, each one its entry under ``inflow.models``).

Human output: the paper-style tables, ours | paper | diff, the check of Tables 4/5/7 recomputed
from the paper's own Table 3 (with the known misprint flagged) and the §3.3.1 rigid-body check.
Then the control derivatives of X+, Z+, M+ in the four inputs of Sun & Wang (2007) (dPhi, dphibar,
dalpha1, dalpha2; series, tangents, linearity range) and the input matrix B (JSON keys
``control_derivatives_nd``, ``B_nd``, ``B_si``, ``control_series``).
``--json`` prints one JSON object ``{"insects": {name: {...}}}``; ``--markdown`` prints the
comparison tables as Markdown (used for docs/paper_comparison.md).

Exit codes: 0 all analysed; 1 a trim failed for some insect (reported, the others analysed);
2 bad input (unknown insect, unreadable or invalid YAML), with a one-line error on stderr.
Also runnable as ``python3 -m insect_sim.cli.analyze``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from insect_aero.cycle_means import LOAD_PARTS
from insect_aero.inflow import inflow_from_spec
from insect_aero.insects import BUILTIN_INSECTS, InsectParameterError

from insect_stability.analysis import HoverAnalysis, analyse_insect, paper_derivative_swaps, relative_difference
from insect_stability.derivatives import DERIVATIVE_NAMES
from insect_stability.linear_model import (KIND_FAST_SUBSIDENCE, KIND_SLOW_SUBSIDENCE, KIND_STABLE_OSCILLATORY,
                           KIND_UNSTABLE_OSCILLATORY, WINGBEAT_CIRCULAR_FREQUENCY_N)
from insect_stability.reporting.formatting import complex_pm as _c
from insect_stability.reporting.formatting import number as _f
from insect_stability.reporting.formatting import ours_paper_diff as _triple
from insect_stability.reporting.formatting import render_table

from .arguments import resolve_insects

PROG = "insect-hover analyze"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--insect", default="hoverfly", metavar="NAME|all|PATH.yaml",
                        help=f"a built-in insect ({', '.join(BUILTIN_INSECTS)}), 'all', or the path "
                             "of a YAML parameter file (default: hoverfly)")
    parser.add_argument("--inflow", default="none", metavar="MODEL[,MODEL...]",
                        help="induced-velocity model(s): none (default), uniform, uniform:K, local, local:K:N "
                             "(K = Ellington's induced-power factor, N = stroke sectors of the local cells); "
                             "comma-separated models are compared side by side")
    out = parser.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    out.add_argument("--markdown", action="store_true",
                     help="print the paper-comparison tables as Markdown")


# ---------------------------------------------------------------- table rendering
# the shared formatters (insect_stability.reporting.formatting) under this module's short names

def _render(title: str, header: list[str], rows: list[list[str]], markdown: bool) -> str:
    return render_table(title, header, rows, markdown, align="right")


def _paper_modes(eigen):
    if eigen is None:
        return None
    osc = [m for m in eigen.modes if m.kind in (KIND_UNSTABLE_OSCILLATORY, KIND_STABLE_OSCILLATORY)]
    fast = eigen.modes_of_kind(KIND_FAST_SUBSIDENCE)
    slow = eigen.modes_of_kind(KIND_SLOW_SUBSIDENCE)
    if len(osc) == 1 and len(fast) == 1 and len(slow) == 1:
        return osc[0], fast[0], slow[0]
    return None


def _tag(r: HoverAnalysis, unit: str = "") -> str:
    return r.inflow.label + (f" ({unit})" if unit else "")


def table2(groups: list[list[HoverAnalysis]], markdown: bool) -> str:
    rows = []
    for group in groups:
        for r in group:
            p = r.paper.get("table2", {})
            t = r.trim
            rows.append([r.insect.name, _tag(r)] + _triple(r.scales.weight_coefficient, p.get("CG"), 2)
                        + _triple(t.alpha_down_deg, p.get("alpha_d_deg"), 1)
                        + _triple(t.alpha_up_deg, p.get("alpha_u_deg"), 1)
                        + _triple(t.mean_stroke_deg, p.get("mean_stroke_angle_deg"), 1)
                        + [_f(t.induced_velocity_m_s, 3), _f(t.induced_velocity_m_s / r.scales.velocity_m_s, 3),
                           "yes" if t.success else "NO"])
    header = ["insect", "inflow", "C_G", "paper", "diff", "α_d°", "paper", "diff", "α_u°", "paper", "diff",
              "φ̄°", "paper", "diff", "v m/s", "v/U", "trim"]
    return _render("Table 2 - equilibrium (trim): ours | paper | diff", header, rows, markdown)


def table3(groups: list[list[HoverAnalysis]], markdown: bool) -> str:
    rows = []
    for group in groups:
        p = group[0].paper.get("table3", {})
        for r in group:
            ours = r.derivatives.as_dict() if r.derivatives is not None else {}
            if ours:
                rows.append([r.insect.name, _tag(r)] + [_f(ours[n], 2) for n in DERIVATIVE_NAMES])
        if p:
            rows.append([group[0].insect.name, "paper"] + [_f(p[n], 2) for n in DERIVATIVE_NAMES])
            for r in group:
                if r.derivatives is not None:
                    ours = r.derivatives.as_dict()
                    rows.append([r.insect.name, f"{_tag(r)} diff"] + [_f(ours[n] - p[n], 2) for n in DERIVATIVE_NAMES])
    header = ["insect", ""] + [f"{n}+" for n in DERIVATIVE_NAMES]
    return _render("Table 3 - non-dimensional derivatives", header, rows, markdown)


def breakdown_table(groups: list[list[HoverAnalysis]], markdown: bool) -> str:
    rows = []
    for group in groups:
        for r in group:
            dr = r.derivative_result
            if dr is None:
                continue
            for key in LOAD_PARTS + ("frozen_inflow", "inflow_response"):
                if key in dr.breakdown:
                    d = dr.breakdown[key].as_dict()
                    rows.append([r.insect.name, _tag(r), key.replace("_", " ")] + [_f(d[n], 2) for n in DERIVATIVE_NAMES])
            d = dr.derivatives.as_dict()
            rows.append([r.insect.name, _tag(r), "total"] + [_f(d[n], 2) for n in DERIVATIVE_NAMES])
    header = ["insect", "inflow", "part"] + [f"{n}+" for n in DERIVATIVE_NAMES]
    return _render("Derivative breakdown - translational + rotational + added mass = total; frozen inflow "
                   "(induced velocity held at trim) + inflow response = total", header, rows, markdown)


def terms_table(groups: list[list[HoverAnalysis]], markdown: bool) -> str:
    rows = []
    for group in groups:
        for r in group:
            t = r.terms
            if t is None:
                continue
            rb, cv = t.rotational_body_rate, t.rotational_chordwise_velocity
            am, munk, air = t.added_mass_rotating_frame, t.added_mass_munk, t.added_mass_munk_air
            rows.append([r.insect.name, _tag(r), _f(cv["Xq"], 2), _f(rb["Xq"], 2), _f(am["Xq"], 2),
                         _f(cv["Mu"], 2), _f(munk["Mu"], 2), _f(air["Mu"], 2), _f(cv["Mq"], 2), _f(rb["Mq"], 2),
                         _f(air["Mq"], 2)])
    header = ["insect", "inflow", "Xq+ rot. v_c (R2)", "Xq+ rot. body q in Ω_s (R1)", "Xq+ a.m. −ω×P",
              "Mu+ rot. v_c (R2)", "Mu+ a.m. Munk −V×P", "Mu+ a.m. air a×P (A2)", "Mq+ rot. v_c (R2)",
              "Mq+ rot. body q (R1)", "Mq+ a.m. air a×P (A2)"]
    return _render("Closed-form terms of the rotational and added-mass parts at trim (docs/physics.md; "
                   "with an inflow model: induced velocity frozen)", header, rows, markdown)


def table4(groups: list[list[HoverAnalysis]], markdown: bool) -> str:
    rows = []
    for group in groups:
        p = group[0].paper.get("table4", {})
        for r in group:
            modes = _paper_modes(r.eigen)
            if r.eigen is None:
                continue
            if modes is None:
                rows.append([r.insect.name, _tag(r), "modes: " + ", ".join(f"{m.kind} {_c(m.eigenvalue_uc)}"
                                                                           for m in r.eigen.modes)] + [""] * 6)
                continue
            m1, m2, m3 = modes
            rows.append([r.insect.name, _tag(r, "U/c"), _c(m1.eigenvalue_uc, 4), _f(m2.eigenvalue_uc.real, 4),
                         _f(m3.eigenvalue_uc.real, 4), _tag(r, "n"), _c(m1.eigenvalue_n, 3),
                         _f(m2.eigenvalue_n.real, 3), _f(m3.eigenvalue_n.real, 3)])
        if p:
            rows.append([group[0].insect.name, "paper (U/c)", _c(complex(p["mode1_real_Uc"], p["mode1_imag_Uc"]), 3),
                         _f(p["mode2_Uc"], 3), _f(p["mode3_Uc"], 3), "paper (n)",
                         _c(complex(p["mode1_real_n"], p["mode1_imag_n"]), 3), _f(p["mode2_n"], 3),
                         _f(p["mode3_n"], 3)])
            for r in group:
                modes = _paper_modes(r.eigen)
                if modes is None:
                    continue
                m1, m2, m3 = modes
                rows.append([r.insect.name, _tag(r, "diff U/c"),
                             f"{_f(m1.eigenvalue_uc.real - p['mode1_real_Uc'], 4)} , "
                             f"{_f(m1.eigenvalue_uc.imag - p['mode1_imag_Uc'], 4)}i",
                             _f(m2.eigenvalue_uc.real - p["mode2_Uc"], 4), _f(m3.eigenvalue_uc.real - p["mode3_Uc"], 4),
                             _tag(r, "diff n"),
                             f"{_f(m1.eigenvalue_n.real - p['mode1_real_n'], 3)} , "
                             f"{_f(m1.eigenvalue_n.imag - p['mode1_imag_n'], 3)}i",
                             _f(m2.eigenvalue_n.real - p["mode2_n"], 3), _f(m3.eigenvalue_n.real - p["mode3_n"], 3)])
    header = ["insect", "", "mode 1 λ1,2", "mode 2 λ3", "mode 3 λ4", "", "mode 1 λ1,2", "mode 2 λ3", "mode 3 λ4"]
    return _render("Table 4 - eigenvalues, units U/c and (right) n", header, rows, markdown)


def relative_gap_values(r: HoverAnalysis) -> dict | None:
    """(ours - paper) / |paper| of the Table 4 roots (U/c) and of Z_w, or None without both."""
    p4 = r.paper.get("table4", {})
    p3 = r.paper.get("table3", {})
    modes = _paper_modes(r.eigen)
    if not p4 or modes is None:
        return None
    m1, m2, m3 = modes
    out = {"mode1_real": relative_difference(m1.eigenvalue_uc.real, p4["mode1_real_Uc"]),
           "mode1_imag": relative_difference(m1.eigenvalue_uc.imag, p4["mode1_imag_Uc"]),
           "mode2": relative_difference(m2.eigenvalue_uc.real, p4["mode2_Uc"]),
           "mode3": relative_difference(m3.eigenvalue_uc.real, p4["mode3_Uc"])}
    if p3 and r.derivatives is not None:
        out["Zw"] = relative_difference(r.derivatives.Zw, p3["Zw"])
    return out


def relative_gap_table(groups: list[list[HoverAnalysis]], markdown: bool) -> str:
    rows = []
    for group in groups:
        for r in group:
            gap = relative_gap_values(r)
            if gap is None:
                continue
            p2 = r.paper.get("table2", {})
            trim_gap = "-"
            if "alpha_d_deg" in p2:
                trim_gap = (f"{r.trim.alpha_down_deg - p2['alpha_d_deg']:+.1f}° / "
                            f"{r.trim.alpha_up_deg - p2['alpha_u_deg']:+.1f}°")
            rows.append([r.insect.name, _tag(r), trim_gap] + [
                f"{100 * gap[k]:+.0f}%" if k in gap and math.isfinite(gap[k]) else "-"
                for k in ("Zw", "mode1_real", "mode1_imag", "mode2", "mode3")])
    header = ["insect", "inflow", "Δα_d / Δα_u", "Z_w+", "Re λ1,2", "Im λ1,2", "λ3 (mode 2)", "λ4 (mode 3)"]
    return _render("Relative gap to the paper (ours - paper) / |paper|: trim angles in degrees, Z_w (Table 3), "
                   "roots (Table 4, U/c)", header, rows, markdown)


def swap_table(groups: list[list[HoverAnalysis]], markdown: bool) -> str:
    rows = []
    for group in groups:
        for r in group:
            swaps = paper_derivative_swaps(r)
            base = _paper_modes(r.eigen)
            if not swaps or base is None:
                continue
            for name, eigen in [("(ours)", r.eigen)] + list(swaps.items()):
                modes = _paper_modes(eigen)
                if modes is None:
                    rows.append([r.insect.name, _tag(r), name, "modes: " + ", ".join(
                        f"{m.kind} {_c(m.eigenvalue_uc)}" for m in eigen.modes), "", ""])
                    continue
                m1, m2, m3 = modes
                rows.append([r.insect.name, _tag(r), name, _c(m1.eigenvalue_uc, 4), _f(m2.eigenvalue_uc.real, 4),
                             _f(m3.eigenvalue_uc.real, 4)])
    header = ["insect", "inflow", "paper's value for", "mode 1 λ1,2", "mode 2 λ3", "mode 3 λ4"]
    return _render("Which derivative moves which mode: roots (U/c) with one of our derivatives replaced by "
                   "the paper's Table 3 value", header, rows, markdown)


def table5(groups: list[list[HoverAnalysis]], markdown: bool) -> str:
    rows = []
    for group in groups:
        p = group[0].paper.get("table5", {})
        for k in (1, 2, 3):
            for r in group:
                modes = _paper_modes(r.eigen)
                if modes is None:
                    continue
                m = modes[k - 1]
                cells = [f"{_f(mag, 4 if mag < 1 else 1)} ({ph:.0f})" for mag, ph in zip(m.magnitude, m.phase_deg)]
                rows.append([r.insect.name, str(k), _tag(r)] + cells[:3] + [f"{m.normalised_to}=1"])
            if p and any(_paper_modes(r.eigen) is not None for r in group):
                pc = [f"{mag} ({ph})" for mag, ph in p[f"mode{k}"]]
                rows.append([group[0].insect.name, str(k), "paper"] + pc[:3] + [""])
    header = ["insect", "mode", "", "δu/U", "δw/U", "δq c/U", "norm."]
    return _render("Table 5 - eigenvectors, magnitude (phase deg), normalised to δθ = 1", header, rows,
                   markdown)


def table7(groups: list[list[HoverAnalysis]], markdown: bool) -> str:
    rows = []
    for group in groups:
        p = group[0].paper.get("table7", {})
        for r in group:
            a = r.approx
            if a is None:
                continue
            rows.append([r.insect.name, _tag(r), _c(a.oscillatory_uc, 4), _f(a.lambda3_uc, 4), _f(a.lambda4_uc, 4),
                         _f(a.j, 3), _c(a.exact_cubic_oscillatory_uc, 4), _f(a.exact_cubic_lambda3_uc, 4)])
        if p and any(r.approx is not None for r in group):
            rows.append([group[0].insect.name, "paper", _c(complex(p["mode1_real"], p["mode1_imag"]), 3),
                         _f(p["mode2"], 3), _f(p["mode3"], 3), "", "", ""])
    header = ["insect", "", "λ1,2 Eqs.34-36", "λ3 Eq.37", "λ4 Eq.31", "j Eq.38", "cubic (33) exact λ1,2",
              "exact λ3"]
    return _render("Table 7 - approximate eigenvalues (U/c)", header, rows, markdown)


def rigid_body(groups: list[list[HoverAnalysis]], markdown: bool) -> str:
    rows = []
    for group in groups:
        for r in group:
            ours = r.eigen.largest_eigenvalue_over_n if r.eigen else None
            ratio = r.eigen.rigid_body_ratio if r.eigen else None
            fp = r.from_paper.analysis if r.from_paper else None
            rows.append([r.insect.name, _tag(r), _f(ours, 3), _f(ratio, 1),
                         _f(fp.largest_eigenvalue_over_n, 3) if fp else "-",
                         _f(fp.rigid_body_ratio, 1) if fp else "-"])
    header = ["insect", "inflow", "max|λ|/n ours", "2π/(max|λ|/n)", "from paper Table 3", "2π/(...)"]
    return _render(f"§3.3.1 rigid-body check: largest |λ|/n against 2π = {WINGBEAT_CIRCULAR_FREQUENCY_N:.2f} "
                   "(paper: < 0.2 for HF/DF/BB, ~0.8 for CF/HM)", header, rows, markdown)


def from_paper_check(groups: list[list[HoverAnalysis]], markdown: bool) -> str:
    rows, details = [], []
    for r in (group[0] for group in groups):
        fp = r.from_paper
        if fp is None:
            continue
        m1, m2, m3 = _paper_modes(fp.analysis)
        gross = ", ".join(f"{c.table}.{c.quantity}" for c in fp.gross_inconsistencies) or "none"
        if fp.flagged_known_misprints:
            gross += " (known misprint, flagged)"
        marginal = [c for c in fp.inconsistencies if not c.gross]
        rows.append([r.insect.name, _c(m1.eigenvalue_uc, 4), _f(m2.eigenvalue_uc.real, 4),
                     _f(m3.eigenvalue_uc.real, 4), _c(m1.eigenvalue_n, 3),
                     f"{len(fp.checks) - len(fp.inconsistencies)}/{len(fp.checks)}", gross, str(len(marginal))])
        for c in fp.inconsistencies:
            details.append([r.insect.name, f"{c.table}.{c.quantity}", _f(c.printed, 4), _f(c.computed, 4),
                            _f(c.tolerance, 4), f"{c.severity:.1f}", "gross" if c.gross else "marginal",
                            "yes" if c.known_misprint else ""])
    header = ["insect", "λ1,2 (U/c)", "λ3", "λ4", "λ1,2 (n)", "within tol.", "gross (>10 tol.)", "marginal"]
    text = _render("Tables 2/4/5/7 recomputed from the paper's Table 3 + Table 1 "
                   "(tolerance: Table 1 and 3 rounding propagated + half a printed unit)",
                   header, rows, markdown)
    if details:
        text += "\n" + _render("Printed values outside the tolerance", [
            "insect", "value", "printed", "recomputed", "tolerance", "tol. out", "kind", "known misprint"],
            details, markdown)
    return text


def control_tables(results: list[HoverAnalysis], markdown: bool) -> str:
    rows, b_rows = [], []
    for r in results:
        if r.control is None:
            continue
        b_nd = r.input_matrix_nd
        for j, c in enumerate(r.control.series):
            reach = (f"{math.degrees(c.linear_range_rad):.1f}" if c.linear_range_rad > 0.0
                     else f"<{math.degrees(float(np.min(np.abs(c.values_rad[c.values_rad != 0])))):.1f}")
            rows.append([r.insect.name, c.input_name] + [_f(x, 3) for x in c.tangents]
                        + [_f(c.fit_rms, 2), reach])
            b_rows.append([r.insect.name, c.input_name] + [f"{x:+.3e}" for x in b_nd[:, j]])
    header = ["insect", "input", "X+/rad", "Z+/rad", "M+/rad", "fit rms", "linear to °"]
    text = _render("Control derivatives (Sun & Wang 2007 inputs; series +-2.5, 5, 10°, cubic fit, tangent "
                   "at 0; linear to: largest |input| with every main output within 10 % of the tangent)",
                   header, rows, markdown)
    text += "\n" + _render("Input matrix B (non-dimensional, time unit c/U, per rad), one column per input",
                           ["insect", "input", "δu+", "δw+", "δq+", "δθ"], b_rows, markdown)
    return text


def render_all(groups: list[list[HoverAnalysis]] | list[HoverAnalysis], markdown: bool = False) -> str:
    """All tables; ``groups`` holds per insect the analyses of each inflow model (a flat list of
    analyses is read as one model per insect)."""
    groups = [g if isinstance(g, (list, tuple)) else [g] for g in groups]
    parts = [table2(groups, markdown), table3(groups, markdown), breakdown_table(groups, markdown),
             terms_table(groups, markdown),
             table4(groups, markdown), relative_gap_table(groups, markdown), swap_table(groups, markdown),
             table5(groups, markdown),
             table7(groups, markdown), from_paper_check(groups, markdown), rigid_body(groups, markdown)]
    # --markdown is the paper comparison (docs/paper_comparison.md); the control tables are
    # not in the paper (docs/control.md has them); they are those of each insect's first model
    if not markdown:
        parts.append(control_tables([group[0] for group in groups], markdown))
    for r in (r for group in groups for r in group if not r.ok):
        parts.append(f"TRIM FAILED for {r.insect.name} (inflow {r.inflow.label}): {r.error}\n")
    return "\n".join(parts)


def insect_json(group: list[HoverAnalysis]) -> dict:
    """The first model's keys at the top level (as without --inflow), each model's under inflow.models."""
    out = group[0].to_json_dict()
    models = {}
    for r in group:
        entry = r.inflow_json_dict()
        entry.update({k: v for k, v in r.to_json_dict().items() if k not in ("paper", "from_paper_derivatives", "name")})
        gap = relative_gap_values(r)
        if gap is not None:
            entry["relative_gap_to_paper"] = {k: (v if math.isfinite(v) else None) for k, v in gap.items()}
        swaps = paper_derivative_swaps(r)
        if swaps:
            entry["paper_derivative_swaps_Uc"] = {name: [[float(z.real), float(z.imag)] for z in e.eigenvalues_uc]
                                                  for name, e in swaps.items()}
        models[r.inflow.label] = entry
    out["inflow"] = dict(group[0].inflow_json_dict(), models=models)
    return out


# ---------------------------------------------------------------- entry points

def _inflow_models(text: str):
    """The --inflow list, or raise ValueError naming the bad entry."""
    specs = [x for x in text.split(",") if x.strip()]
    if not specs:
        raise ValueError("--inflow: give at least one model (none, uniform[:K], local[:K[:N]])")
    try:
        models = [inflow_from_spec(x) for x in specs]
    except ValueError as error:
        raise ValueError(f"--inflow: {error}") from None
    labels = [m.label for m in models]
    if len(set(labels)) != len(labels):
        raise ValueError(f"--inflow: a model is listed twice ({text})")
    return models


def run(args: argparse.Namespace) -> int:
    try:
        models = _inflow_models(getattr(args, "inflow", "none"))
    except ValueError as error:
        print(f"{PROG}: error: {error}", file=sys.stderr)
        return 2
    try:
        insects = resolve_insects(args.insect)
    except InsectParameterError as error:
        print(f"{PROG}: error: {error}", file=sys.stderr)
        return 2
    groups = [[analyse_insect(insect, paper_name=paper_name, inflow=model) for model in models]
              for insect, paper_name in insects]
    if getattr(args, "json", False):
        doc = {"insects": {group[0].insect.name: insect_json(group) for group in groups}}
        print(json.dumps(doc, indent=2, allow_nan=False))
    else:
        print(render_all(groups, markdown=getattr(args, "markdown", False)))
    return 0 if all(r.ok for group in groups for r in group) else 1


def main(argv: list[str] | None = None) -> int:
    from insect_sim.cli.main import run_module
    return run_module(sys.modules[__name__], argv)


if __name__ == "__main__":
    sys.exit(main())
