"""The offline analysis as text or Markdown tables (``insect-hover analyze-bag``; the tables of
the demo's report use the same rows)."""

from __future__ import annotations

import math

from insect_stability.offline.records import AGREEMENT_TOLERANCE, BagAnalysis, Segment
from insect_stability.reporting.formatting import render_table, signed_complex

MODE_HEADER = ["source", "mode", "kind", "λ (U/c)", "λ/n", "period", "t2"]
SEGMENT_HEADER = ["segment", "wingbeats", "left out (status not ok)"]


def mode_rows(result: BagAnalysis) -> list[list[str]]:
    """[source, mode, kind, λ (U/c), λ/n, period (wingbeats), t2 (wingbeats)] rows."""
    rows = []
    sources = []
    if result.derivatives is not None:
        sources.append(("derivatives", result.derivatives))
    for method, eig in result.identified.items():
        sources.append((f"identified {method}", eig))
    for name, eig in sources:
        for m in eig.modes:
            rows.append([name, str(m.number), m.kind, signed_complex(m.eigenvalue_uc), signed_complex(m.eigenvalue_n, 4),
                         f"{m.period_wingbeats:.1f}" if math.isfinite(m.period_wingbeats) else "-",
                         f"{m.time_to_double_or_half_wingbeats:.1f}"
                         + (" (double)" if m.doubles else " (half)")])
    if result.paper_table4:
        p = result.paper_table4
        rows.append(["paper Table 4", "1", "unstable_oscillatory",
                     signed_complex(complex(p["mode1_real_Uc"], p["mode1_imag_Uc"]), 3),
                     signed_complex(complex(p["mode1_real_n"], p["mode1_imag_n"]), 3), "", ""])
        rows.append(["paper Table 4", "2", "fast_subsidence", signed_complex(complex(p["mode2_Uc"], 0), 3),
                     signed_complex(complex(p["mode2_n"], 0), 3), "", ""])
        rows.append(["paper Table 4", "3", "slow_subsidence", signed_complex(complex(p["mode3_Uc"], 0), 3),
                     signed_complex(complex(p["mode3_n"], 0), 3), "", ""])
    return rows


def fit_rows(result: BagAnalysis) -> list[list[str]]:
    """[method, fit quality, relative residual, samples, segments, converged] per identified method."""
    return [[method, f"{est.fit_quality:.6f}", f"{est.relative_residual:.3g}", str(est.n_samples),
             str(est.n_segments), "yes" if est.converged else "no"] for method, est in result.estimates.items()]


def segment_row(result: BagAnalysis, seg: Segment, errs: dict, models: list) -> list[str]:
    return ([seg.label, f"{seg.steps.size / result.steps_per_wingbeat:.0f}",
             f"{seg.excluded} steps" if seg.excluded else "0"]
            + [f"{errs[m]:.3f}" if m in errs and math.isfinite(errs[m]) else "-" for m in models])


def segment_table(result: BagAnalysis) -> tuple[list[str], list[list[str]]]:
    """(header, rows) of the prediction errors: one row per segment, one column per model."""
    models = list(result.models())
    rows = [segment_row(result, seg, {p.model: p.strobe_error for p in seg.predictions}, models)
            for seg in result.segments]
    return SEGMENT_HEADER + models, rows


def live_summary(result: BagAnalysis) -> str:
    c = result.live
    if c is None:
        return "live estimate: none in the bag (no /insect/stability/identified reports)"
    verdict = c.verdict
    if c.differing_stamps_ns:
        shown = ", ".join(f"{t / 1e9:.6f}" for t in c.differing_stamps_ns[:5])
        verdict += f" at {len(c.differing_stamps_ns)} report(s), sim time {shown} s"
    return (f"live vs offline ({c.method}): {c.matched}/{c.live_reports} live reports reproduced; "
            f"max |Δλ| = {c.max_eigenvalue_difference:.3g} U/c (relative {c.max_relative_difference:.3g}), "
            f"max |ΔA| = {c.max_a_difference:.3g} (relative {c.max_a_relative_difference:.3g}): "
            f"{verdict} (rounding tolerance {AGREEMENT_TOLERANCE:g} relative)")


def closed_loop_summary(result: BagAnalysis) -> str | None:
    c = result.closed_loop
    if c is None:
        return None
    verdict = c.verdict
    if c.differing_wingbeats:
        verdict += (f" at {len(c.differing_wingbeats)} report(s), wingbeats "
                    f"{', '.join(str(w) for w in c.differing_wingbeats[:5])}")
    if not c.law_verified:
        verdict += " (the recorded controls are not this law's output: not the run's law)"
    last = ", ".join(signed_complex(z) for z in c.last_offline_uc)
    return (f"closed loop live vs offline: {c.matched}/{c.live_reports} live reports reproduced; max relative "
            f"difference {c.max_relative_difference:.3g} (design {c.max_design_relative_difference:.3g}, closed "
            f"matrix {c.max_matrix_relative_difference:.3g}): {verdict}; wingbeat {c.last_wingbeat}: {last} U/c"
            f"{' [converged]' if c.converged_offline else ''}")


def render_text(result: BagAnalysis, markdown: bool = False) -> str:
    parts = [f"{result.path}: {result.insect.name} (insect from {result.insect_source}), "
             f"{result.steps_per_wingbeat} steps/wingbeat, {result.wingbeats:.0f} wingbeats, "
             f"{len(result.segments)} disturbance segments\n"]
    parts.append(render_table("Eigenmodes: derivative-based, identified offline, paper (U/c; λ/n; "
                              "period and time to double/half in wingbeats)",
                              MODE_HEADER, mode_rows(result), markdown))
    parts.append(render_table("Identification (offline, OnlineEstimator on the bag's states)",
                              ["method", "fit quality", "rel. residual", "samples", "segments", "converged"],
                              fit_rows(result), markdown))
    header, rows = segment_table(result)
    parts.append(render_table("Linear-model prediction error at the phase-0 samples "
                              "(RMS(measured - expm(A t) δx0) / RMS(measured))", header, rows, markdown))
    parts.append(live_summary(result) + "\n")
    closed = closed_loop_summary(result)
    if closed is not None:
        parts.append(closed + "\n")
    for note in result.notes:
        parts.append(f"note: {note}\n")
    return "\n".join(parts)
