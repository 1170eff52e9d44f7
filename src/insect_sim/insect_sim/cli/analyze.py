"""`insect-hover analyze`: trim, derivatives, eigenmodes and approximate roots of hovering insects,
compared table by table with Sun, Wang & Xiong (2007) (Tables 2, 3, 4, 5, 7 and §3.3.1).

    insect-hover analyze --insect hoverfly|dronefly|cranefly|hawkmoth|bumblebee|all|PATH.yaml
                         [--json | --markdown]

Human output: the paper-style tables, ours | paper | diff, the check of Tables 4/5/7 recomputed
from the paper's own Table 3 (with the known misprint flagged) and the §3.3.1 rigid-body check.
``--json`` prints one JSON object ``{"insects": {name: {...}}}``; ``--markdown`` prints the
comparison tables as Markdown (used for docs/paper_comparison.md).

Exit codes: 0 all analysed; 1 a trim failed for some insect (reported, the others analysed);
2 bad input (unknown insect, unreadable or invalid YAML), with a one-line error on stderr.
Also runnable as ``python3 -m insect_sim.cli.analyze``.
"""

from __future__ import annotations

import argparse
import json
import sys

from insect_aero.insects import BUILTIN_INSECTS, InsectParameterError, load_insect

from insect_stability.analysis import HoverAnalysis, analyse_insect
from insect_stability.derivatives import DERIVATIVE_NAMES
from insect_stability.linear_model import (KIND_FAST_SUBSIDENCE, KIND_SLOW_SUBSIDENCE, KIND_STABLE_OSCILLATORY,
                           KIND_UNSTABLE_OSCILLATORY, WINGBEAT_CIRCULAR_FREQUENCY_N)
from insect_stability.reporting.formatting import complex_pm as _c
from insect_stability.reporting.formatting import number as _f
from insect_stability.reporting.formatting import ours_paper_diff as _triple
from insect_stability.reporting.formatting import render_table

PROG = "insect-hover analyze"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--insect", default="hoverfly", metavar="NAME|all|PATH.yaml",
                        help=f"a built-in insect ({', '.join(BUILTIN_INSECTS)}), 'all', or the path "
                             "of a YAML parameter file (default: hoverfly)")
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


def table2(results: list[HoverAnalysis], markdown: bool) -> str:
    rows = []
    for r in results:
        p = r.paper.get("table2", {})
        t = r.trim
        rows.append([r.insect.name] + _triple(r.scales.weight_coefficient, p.get("CG"), 2)
                    + _triple(t.alpha_down_deg, p.get("alpha_d_deg"), 1)
                    + _triple(t.alpha_up_deg, p.get("alpha_u_deg"), 1)
                    + _triple(t.mean_stroke_deg, p.get("mean_stroke_angle_deg"), 1)
                    + ["yes" if t.success else "NO"])
    header = ["insect", "C_G", "paper", "diff", "α_d°", "paper", "diff", "α_u°", "paper", "diff",
              "φ̄°", "paper", "diff", "trim"]
    return _render("Table 2 - equilibrium (trim): ours | paper | diff", header, rows, markdown)


def table3(results: list[HoverAnalysis], markdown: bool) -> str:
    rows = []
    for r in results:
        p = r.paper.get("table3", {})
        ours = r.derivatives.as_dict() if r.derivatives is not None else {}
        for tag, source in (("ours", ours), ("paper", p)):
            if source:
                rows.append([r.insect.name, tag] + [_f(source[n], 2) for n in DERIVATIVE_NAMES])
        if ours and p:
            rows.append([r.insect.name, "diff"] + [_f(ours[n] - p[n], 2) for n in DERIVATIVE_NAMES])
    header = ["insect", ""] + [f"{n}+" for n in DERIVATIVE_NAMES]
    return _render("Table 3 - non-dimensional derivatives", header, rows, markdown)


def table4(results: list[HoverAnalysis], markdown: bool) -> str:
    rows = []
    for r in results:
        p = r.paper.get("table4", {})
        modes = _paper_modes(r.eigen)
        if r.eigen is None:
            continue
        if modes is None:
            rows.append([r.insect.name, "ours", "modes: " + ", ".join(f"{m.kind} {_c(m.eigenvalue_uc)}"
                                                                       for m in r.eigen.modes)] + [""] * 6)
            continue
        m1, m2, m3 = modes
        rows.append([r.insect.name, "ours (U/c)", _c(m1.eigenvalue_uc, 4), _f(m2.eigenvalue_uc.real, 4),
                     _f(m3.eigenvalue_uc.real, 4), "ours (n)", _c(m1.eigenvalue_n, 3),
                     _f(m2.eigenvalue_n.real, 3), _f(m3.eigenvalue_n.real, 3)])
        if p:
            rows.append([r.insect.name, "paper (U/c)", _c(complex(p["mode1_real_Uc"], p["mode1_imag_Uc"]), 3),
                         _f(p["mode2_Uc"], 3), _f(p["mode3_Uc"], 3), "paper (n)",
                         _c(complex(p["mode1_real_n"], p["mode1_imag_n"]), 3), _f(p["mode2_n"], 3),
                         _f(p["mode3_n"], 3)])
            rows.append([r.insect.name, "diff (U/c)",
                         f"{_f(m1.eigenvalue_uc.real - p['mode1_real_Uc'], 4)} , "
                         f"{_f(m1.eigenvalue_uc.imag - p['mode1_imag_Uc'], 4)}i",
                         _f(m2.eigenvalue_uc.real - p["mode2_Uc"], 4), _f(m3.eigenvalue_uc.real - p["mode3_Uc"], 4),
                         "diff (n)",
                         f"{_f(m1.eigenvalue_n.real - p['mode1_real_n'], 3)} , "
                         f"{_f(m1.eigenvalue_n.imag - p['mode1_imag_n'], 3)}i",
                         _f(m2.eigenvalue_n.real - p["mode2_n"], 3), _f(m3.eigenvalue_n.real - p["mode3_n"], 3)])
    header = ["insect", "", "mode 1 λ1,2", "mode 2 λ3", "mode 3 λ4", "", "mode 1 λ1,2", "mode 2 λ3", "mode 3 λ4"]
    return _render("Table 4 - eigenvalues, units U/c and (right) n", header, rows, markdown)


def table5(results: list[HoverAnalysis], markdown: bool) -> str:
    rows = []
    for r in results:
        modes = _paper_modes(r.eigen)
        p = r.paper.get("table5", {})
        if modes is None:
            continue
        for k, m in enumerate(modes, start=1):
            cells = [f"{_f(mag, 4 if mag < 1 else 1)} ({ph:.0f})" for mag, ph in zip(m.magnitude, m.phase_deg)]
            rows.append([r.insect.name, str(k), "ours"] + cells[:3] + [f"{m.normalised_to}=1"])
            if p:
                pc = [f"{mag} ({ph})" for mag, ph in p[f"mode{k}"]]
                rows.append([r.insect.name, str(k), "paper"] + pc[:3] + [""])
    header = ["insect", "mode", "", "δu/U", "δw/U", "δq c/U", "norm."]
    return _render("Table 5 - eigenvectors, magnitude (phase deg), normalised to δθ = 1", header, rows,
                   markdown)


def table7(results: list[HoverAnalysis], markdown: bool) -> str:
    rows = []
    for r in results:
        a = r.approx
        if a is None:
            continue
        p = r.paper.get("table7", {})
        rows.append([r.insect.name, "ours", _c(a.oscillatory_uc, 4), _f(a.lambda3_uc, 4), _f(a.lambda4_uc, 4),
                     _f(a.j, 3), _c(a.exact_cubic_oscillatory_uc, 4), _f(a.exact_cubic_lambda3_uc, 4)])
        if p:
            rows.append([r.insect.name, "paper", _c(complex(p["mode1_real"], p["mode1_imag"]), 3),
                         _f(p["mode2"], 3), _f(p["mode3"], 3), "", "", ""])
    header = ["insect", "", "λ1,2 Eqs.34-36", "λ3 Eq.37", "λ4 Eq.31", "j Eq.38", "cubic (33) exact λ1,2",
              "exact λ3"]
    return _render("Table 7 - approximate eigenvalues (U/c)", header, rows, markdown)


def rigid_body(results: list[HoverAnalysis], markdown: bool) -> str:
    rows = []
    for r in results:
        ours = r.eigen.largest_eigenvalue_over_n if r.eigen else None
        ratio = r.eigen.rigid_body_ratio if r.eigen else None
        fp = r.from_paper.analysis if r.from_paper else None
        rows.append([r.insect.name, _f(ours, 3), _f(ratio, 1),
                     _f(fp.largest_eigenvalue_over_n, 3) if fp else "-",
                     _f(fp.rigid_body_ratio, 1) if fp else "-"])
    header = ["insect", "max|λ|/n ours", "2π/(max|λ|/n)", "from paper Table 3", "2π/(...)"]
    return _render(f"§3.3.1 rigid-body check: largest |λ|/n against 2π = {WINGBEAT_CIRCULAR_FREQUENCY_N:.2f} "
                   "(paper: < 0.2 for HF/DF/BB, ~0.8 for CF/HM)", header, rows, markdown)


def from_paper_check(results: list[HoverAnalysis], markdown: bool) -> str:
    rows, details = [], []
    for r in results:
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


def render_all(results: list[HoverAnalysis], markdown: bool = False) -> str:
    parts = [table2(results, markdown), table3(results, markdown), table4(results, markdown),
             table5(results, markdown), table7(results, markdown), from_paper_check(results, markdown),
             rigid_body(results, markdown)]
    failures = [r for r in results if not r.ok]
    for r in failures:
        parts.append(f"TRIM FAILED for {r.insect.name}: {r.error}\n")
    return "\n".join(parts)


# ---------------------------------------------------------------- entry points

def _resolve(selection: str):
    """[(insect params, paper name or None)], or raise InsectParameterError."""
    if selection == "all":
        return [(load_insect(n), n) for n in BUILTIN_INSECTS]
    if selection in BUILTIN_INSECTS:
        return [(load_insect(selection), selection)]
    return [(load_insect(selection), None)]


def run(args: argparse.Namespace) -> int:
    try:
        insects = _resolve(args.insect)
    except InsectParameterError as error:
        print(f"{PROG}: error: {error}", file=sys.stderr)
        return 2
    results = []
    for insect, paper_name in insects:
        results.append(analyse_insect(insect, paper_name=paper_name))
    if getattr(args, "json", False):
        doc = {"insects": {r.insect.name: r.to_json_dict() for r in results}}
        print(json.dumps(doc, indent=2, allow_nan=False))
    else:
        print(render_all(results, markdown=getattr(args, "markdown", False)))
    return 0 if all(r.ok for r in results) else 1


def main(argv: list[str] | None = None) -> int:
    from insect_sim.cli.main import run_module
    return run_module(sys.modules[__name__], argv)


if __name__ == "__main__":
    sys.exit(main())
