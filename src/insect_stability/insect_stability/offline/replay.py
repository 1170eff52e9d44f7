"""The estimator replayed on a bag, and the comparison with the live reports.

:func:`replay` feeds :class:`insect_stability.online_estimator.OnlineEstimator` the body states
and events in the bag's order exactly as the estimator node does; :func:`compare_live` pairs each
offline estimate with the live report of the same header stamp (same code and same data: the
same A and eigenvalues, bit for bit where the bag was recorded and within
:data:`~insect_stability.offline.records.AGREEMENT_TOLERANCE` on another machine).
"""

from __future__ import annotations

import math

import numpy as np

from insect_aero.insects import InsectParams
from insect_aero.nondim import ReferenceScales, reference_scales

from insect_stability.linear_model import EigenAnalysis, analyse_matrix
from insect_stability.offline.records import (AGREEMENT_TOLERANCE, VERDICT_DIFFERENT, VERDICT_IDENTICAL,
                                              VERDICT_WITHIN_ROUNDING, BagAnalysisError, BagStreams,
                                              LiveComparison, ReportRecord, StateStream)
from insect_stability.online_estimator import METHODS, OnlineEstimator


def infer_steps_per_wingbeat(states: StateStream) -> int:
    """Steps per wingbeat from the bag: the step spacing of the wingbeat_index changes, else the
    phase spacing."""
    if len(states) < 2:
        raise BagAnalysisError("fewer than two body states in the bag")
    order = np.argsort(states.step, kind="stable")
    steps, wb = states.step[order], states.wingbeat_index[order]
    starts = steps[np.nonzero(np.diff(wb) > 0)[0] + 1]
    if starts.size >= 2:
        spacing = np.unique(np.diff(starts) // np.maximum(np.diff(wb[np.isin(steps, starts)]), 1))
        if spacing.size == 1 and spacing[0] > 0:
            return int(spacing[0])
    dphase = np.diff(states.phase[order]) / np.maximum(np.diff(steps), 1)
    dphase = dphase[dphase > 0]
    if dphase.size == 0:
        raise BagAnalysisError("cannot infer the steps per wingbeat from the body states' phase")
    return int(round(1.0 / float(np.median(dphase))))


def replay(streams: BagStreams, estimator: OnlineEstimator, spw: int, every_wingbeat: bool):
    """Feed the estimator as the node does (the deviation from the periodic orbit of every body
    state, ``du_nd``, ``dw_nd``, ``dq_nd``, ``dtheta_rad``, and the events) in step order, a
    step's events before its state, whatever order the bag received them in (the node holds a
    state until the events up to its step are in: BodyState.events_applied); (stamp_ns,
    estimate) of each estimate it made."""
    st = streams.states
    merged = [(int(st.step[i]), 1, int(o), i) for i, o in enumerate(st.order)]
    merged += [(int(e.effective_step), 0, e.order, e) for e in streams.events]
    merged.sort(key=lambda t: t[:3])
    out = []
    for _step, kind, _order, item in merged:
        if kind == 0:
            estimator.add_event(item.effective_step)
            continue
        i = item
        step = int(st.step[i])
        estimator.add_state(step, st.dx_nd[i])
        if not every_wingbeat or step % spw != 0 or estimator.n_events == 0:
            continue
        est = estimator.estimate()
        if est is not None:
            out.append((int(st.stamp_ns[i]), est))
    if not every_wingbeat and estimator.n_events:
        est = estimator.estimate()
        if est is not None:
            out.append((int(st.stamp_ns[-1]), est))
    return out


def _mode_eigenvalues(analysis: EigenAnalysis) -> tuple:
    return tuple(m.eigenvalue_uc for m in analysis.modes)


def compare_live(live: list[ReportRecord], offline: list, scales: ReferenceScales, method: str) -> LiveComparison:
    by_stamp = {stamp: est for stamp, est in offline}
    max_ev = max_a = max_rel = max_a_rel = 0.0
    matched = 0
    last = None
    mismatch = False            # something no rounding explains: counts, flags, mode count
    differing = []
    for rep in live:
        est = by_stamp.get(rep.stamp_ns)
        if est is None:
            differing.append(rep.stamp_ns)
            continue
        try:
            eig = analyse_matrix(est.a_matrix_nd, scales)
        except ValueError:
            continue
        offline_ev = _mode_eigenvalues(eig)
        matched += 1
        a_rel = float(np.max(np.abs(est.a_matrix_nd - rep.a_matrix_nd))
                      / max(float(np.max(np.abs(est.a_matrix_nd))), 1e-300))
        if (len(offline_ev) != len(rep.eigenvalues_uc) or est.n_samples != rep.n_samples
                or bool(est.converged) != bool(rep.converged)):
            mismatch = True
            differing.append(rep.stamp_ns)
            if len(offline_ev) != len(rep.eigenvalues_uc):
                max_ev = max_rel = math.inf
        else:
            d = max((abs(a - b) for a, b in zip(offline_ev, rep.eigenvalues_uc)), default=0.0)
            scale = max(max(abs(v) for v in offline_ev), 1e-300)
            if d / scale > AGREEMENT_TOLERANCE or a_rel > AGREEMENT_TOLERANCE:
                differing.append(rep.stamp_ns)
            max_ev, max_rel = max(max_ev, d), max(max_rel, d / scale)
        max_a = max(max_a, float(np.max(np.abs(est.a_matrix_nd - rep.a_matrix_nd))))
        max_a_rel = max(max_a_rel, a_rel)
        last = (rep, est, offline_ev)
    if mismatch or matched == 0 or matched != len(live) or differing:
        verdict = VERDICT_DIFFERENT
    elif max_ev == 0.0 and max_a == 0.0:
        verdict = VERDICT_IDENTICAL
    else:
        verdict = VERDICT_WITHIN_ROUNDING
    return LiveComparison(
        method=method, live_reports=len(live), matched=matched, max_eigenvalue_difference=max_ev,
        max_a_difference=max_a, max_relative_difference=max_rel, max_a_relative_difference=max_a_rel,
        verdict=verdict,
        last_live_eigenvalues_uc=tuple(last[0].eigenvalues_uc) if last else (),
        last_offline_eigenvalues_uc=tuple(last[2]) if last else (),
        last_stamp_ns=last[0].stamp_ns if last else None,
        converged_live=bool(last[0].converged) if last else None,
        converged_offline=bool(last[1].converged) if last else None,
        differing_stamps_ns=tuple(differing))


def replay_estimates(streams: BagStreams, insect: InsectParams, method: str,
                     steps_per_wingbeat: int | None = None, estimator_options: dict | None = None) -> list:
    """(stamp_ns, OnlineEstimate) of every estimate the estimator node would publish for the
    bag's streams (one per phase-0 state after the first event), as :func:`analyse_bag` replays
    them."""
    spw = int(steps_per_wingbeat) if steps_per_wingbeat else infer_steps_per_wingbeat(streams.states)
    scales = reference_scales(insect)
    period_nd = scales.wingbeat_period_nd   # as the estimator node
    return replay(streams, OnlineEstimator(spw, period_nd, method=method, **(estimator_options or {})),
                   spw, every_wingbeat=True)


def live_comparison(streams: BagStreams, insect: InsectParams, steps_per_wingbeat: int | None = None,
                    estimator_options: dict | None = None) -> LiveComparison | None:
    """Only the live-vs-offline comparison of :func:`analyse_bag` (the replay of the method the
    live estimator ran), e.g. to measure its sensitivity to rounding; None without live reports."""
    live_methods = sorted({r.method for r in streams.identified} & set(METHODS))
    if not live_methods:
        return None
    method = live_methods[0]
    replayed = replay_estimates(streams, insect, method, steps_per_wingbeat, estimator_options)
    return compare_live([r for r in streams.identified if r.method == method], replayed,
                        reference_scales(insect), method)
