"""The offline analysis as a JSON-ready dict (``insect-hover analyze-bag --json``,
``bag_analysis.json``): numbers as floats, nan/inf as null, complex numbers as [re, im]."""

from __future__ import annotations

from insect_stability.linear_model import STATE_NAMES, eigen_to_json
from insect_stability.offline.records import (AGREEMENT_TOLERANCE, BagAnalysis, LiveComparison, Segment,
                                              paper_table4_eigenvalues)
from insect_stability.reporting.formatting import json_number, json_pair


def to_json_dict(result: BagAnalysis) -> dict:
    """The whole analysis (the keys in the order the JSON shows them)."""
    return {
        "bag": result.path,
        "insect": result.insect.name,
        "insect_from": result.insect_source,
        "steps_per_wingbeat": result.steps_per_wingbeat,
        "wingbeat_period_nd": result.period_nd,
        "wingbeats": result.wingbeats,
        "topics": result.topics,
        "identified": {method: identified_json(result, method) for method in result.identified},
        "derivatives": derivatives_json(result),
        "live_vs_offline": live_json(result.live) if result.live is not None else None,
        "closed_loop_live_vs_offline": closed_loop_json(result.closed_loop) if result.closed_loop is not None else None,
        "segments": [segment_json(result, seg) for seg in result.segments],
        "paper_table4_Uc": [json_pair(z) for z in paper_table4_eigenvalues(result.paper_table4)] or None,
        "notes": list(result.notes),
        "state_order": list(STATE_NAMES),
    }


def identified_json(result: BagAnalysis, method: str) -> dict:
    """The eigenmodes of one identified A and the fit that gave it."""
    est = result.estimates[method]
    d = eigen_to_json(result.identified[method])
    d.update({"method": method, "fit_quality": json_number(est.fit_quality),
              "relative_residual": json_number(est.relative_residual), "n_samples": est.n_samples,
              "n_segments": est.n_segments, "converged": est.converged})
    return d


def derivatives_json(result: BagAnalysis) -> dict | None:
    if result.derivatives is None:
        return None
    d = eigen_to_json(result.derivatives)
    d["from"] = result.derivatives_source
    return d


def live_json(c: LiveComparison) -> dict:
    return {
        "method": c.method, "live_reports": c.live_reports, "matched": c.matched,
        "max_eigenvalue_difference_Uc": json_number(c.max_eigenvalue_difference),
        "max_relative_difference": json_number(c.max_relative_difference),
        "max_a_matrix_difference": json_number(c.max_a_difference),
        "max_a_matrix_relative_difference": json_number(c.max_a_relative_difference),
        "verdict": c.verdict, "identical": c.identical, "agree": c.agree,
        "tolerance_relative": AGREEMENT_TOLERANCE,
        "last_stamp_ns": c.last_stamp_ns,
        "last_live_eigenvalues_Uc": [json_pair(z) for z in c.last_live_eigenvalues_uc],
        "last_offline_eigenvalues_Uc": [json_pair(z) for z in c.last_offline_eigenvalues_uc],
        "converged_live": c.converged_live, "converged_offline": c.converged_offline,
        "differing_stamps_ns": list(c.differing_stamps_ns),
    }


def closed_loop_json(c) -> dict:
    """offline.closed_loop.ClosedLoopComparison"""
    return {
        "live_reports": c.live_reports, "matched": c.matched, "law_verified": c.law_verified,
        "max_relative_difference": json_number(c.max_relative_difference),
        "max_design_relative_difference": json_number(c.max_design_relative_difference),
        "max_closed_matrix_relative_difference": json_number(c.max_matrix_relative_difference),
        "verdict": c.verdict, "tolerance_relative": AGREEMENT_TOLERANCE, "last_wingbeat": c.last_wingbeat,
        "last_live_eigenvalues_Uc": [json_pair(z) for z in c.last_live_uc],
        "last_offline_eigenvalues_Uc": [json_pair(z) for z in c.last_offline_uc],
        "design_eigenvalues_Uc": [json_pair(z) for z in c.last_design_uc],
        "converged_live": c.converged_live, "converged_offline": c.converged_offline,
        "differing_wingbeats": list(c.differing_wingbeats),
    }


def segment_json(result: BagAnalysis, seg: Segment) -> dict:
    return {
        "index": seg.index, "label": seg.label, "event_id": seg.event.event_id,
        "effective_step": seg.event.effective_step, "samples": int(seg.steps.size),
        "excluded_not_ok": seg.excluded,
        "wingbeats": float(seg.steps.size / result.steps_per_wingbeat),
        "initial_deviation_nd": [json_number(v) for v in seg.dx[seg.strobe[0]]] if seg.strobe.size else None,
        "prediction_error": {p.model: json_number(p.strobe_error) for p in seg.predictions},
    }
