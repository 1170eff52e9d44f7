"""Offline analysis of a recorded run (pure: no rclpy, no mcap; ``insect-hover analyze-bag`` reads
the MCAP file in :mod:`insect_sim.cli.analyze_bag` and hands the decoded streams to
:func:`analyse_bag` as plain arrays, :class:`BagStreams`).

What it does with the streams of one run (``/insect/body_state``, ``/insect/disturbance_events``,
``/insect/stability/identified``, ``/insect/stability/derivatives``):

* **Replays the estimator.** The estimator node's pure core,
  :class:`insect_stability.online_estimator.OnlineEstimator`, is fed the body states and events
  in the bag's order exactly as the node does (every state's deviation from the orbit; an
  estimate is made after each phase-0 state once an event was seen), for both methods
  (``stroboscopic``, ``equation_error``). Each offline estimate of the method the live
  estimator ran is paired with the live report of the same header stamp: same code and same
  data give the same A and eigenvalues, to the last bit on the machine that recorded the bag
  and to within rounding (:data:`AGREEMENT_TOLERANCE`) on another.
* **Reconstructs the disturbance responses.** A segment runs from one event's effective step to
  the next event's. The deviation from the periodic (trim) orbit is the BodyState's
  ``du_nd``... fields (the dynamics node's own, against the orbit it integrates).
* **Linear-model predictions.** From the segment's first phase-0 sample δx_0 (the sample at the
  event step, or the first phase-0 step after it): δx(t) = expm(A t) δx_0 for A from the
  derivatives, and for each identified A; the mismatch at the phase-0 samples is reported
  relative to the response's RMS.
* **Eigenmodes** of every A (:func:`insect_stability.linear_model.analyse_matrix`) and, for the
  paper's insects, Table 4 of Sun, Wang & Xiong (2007).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import expm

from insect_aero.insects import PAPER_INSECTS, InsectParams
from insect_aero.nondim import ReferenceScales, reference_scales

from insect_stability.linear_model import STATE_NAMES, EigenAnalysis, analyse_matrix, eigen_to_json
from insect_stability.online_estimator import METHODS, OnlineEstimate, OnlineEstimator

STATUS_OK = "ok"
SOURCE_DERIVATIVES = 0
SOURCE_IDENTIFIED = 1
#: Live and offline estimates agree within rounding when every live report is reproduced (same
#: stamp, n_samples and converged flag) and the eigenvalues (relative to the largest |lambda|)
#: and A (relative to its largest entry) differ by at most this. The live numbers may come from
#: another machine, where least squares, logm and BLAS round differently. Measured sensitivity to
#: rounding (docs/offline_analysis.md, "Rounding"; bags/hoverfly_seg10.mcap, stroboscopic, 37
#: reports): every recorded deviation perturbed by 1 ulp moves the eigenvalues by up to 8e-13 and
#: A by up to 3.8e-12 (4 ulps: 1.2e-12 and 5e-12); one sample changed by 1e-9 (relative) moves
#: them by 1.6e-6 and 6.7e-6. The tolerance sits ~200x above the first, ~1000x below the second.
AGREEMENT_TOLERANCE = 1e-9
#: verdicts of the live-vs-offline comparison
VERDICT_IDENTICAL = "IDENTICAL"                      # every difference exactly 0
VERDICT_WITHIN_ROUNDING = "IDENTICAL WITHIN ROUNDING"  # nonzero, within AGREEMENT_TOLERANCE
VERDICT_DIFFERENT = "DIFFERENT"


class BagAnalysisError(ValueError):
    """The streams of the bag cannot be analysed (missing data, another insect, ...)."""


# ------------------------------------------------------------------------------ input records

@dataclass(frozen=True)
class StateStream:
    """``/insect/body_state`` in bag order; ``order`` = the message's position in the file."""
    order: np.ndarray            # (N,) int
    stamp_ns: np.ndarray         # (N,) int
    step: np.ndarray             # (N,) int
    wingbeat_index: np.ndarray   # (N,) int
    phase: np.ndarray            # (N,)
    x_nd: np.ndarray             # (N, 4): u_nd, w_nd, q_nd, theta_rad
    time_nd: np.ndarray          # (N,)
    status: tuple                # (N,) str
    #: (N, 4) BodyState du_nd, dw_nd, dq_nd, dtheta_rad (the dynamics node's own deviation from
    #: the periodic orbit)
    dx_nd: np.ndarray

    def __len__(self) -> int:
        return int(self.step.shape[0])


@dataclass(frozen=True)
class EventRecord:
    order: int
    stamp_ns: int
    event_id: int
    effective_step: int
    du_nd: float
    dw_nd: float
    dq_nd: float
    dtheta_rad: float
    description: str


@dataclass(frozen=True)
class ReportRecord:
    """One ``StabilityReport``."""
    order: int
    stamp_ns: int
    insect: str
    source: int
    method: str
    a_matrix_nd: np.ndarray      # (4, 4)
    eigenvalues_uc: tuple        # complex, one per mode (pairs by their Im > 0 member)
    kinds: tuple
    fit_quality: float
    converged: bool
    n_samples: int


@dataclass(frozen=True)
class BagStreams:
    path: str
    states: StateStream
    events: tuple                # EventRecord, bag order
    identified: tuple            # ReportRecord, bag order
    derivatives: tuple           # ReportRecord
    topics: dict = field(default_factory=dict)   # name -> {"type": ..., "messages": ...}

    @property
    def insect_name(self) -> str | None:
        for rep in self.derivatives + self.identified:
            if rep.insect:
                return rep.insect
        return None


# ------------------------------------------------------------------------------ results

@dataclass(frozen=True)
class Prediction:
    model: str                   # "derivatives", "identified (stroboscopic)", ...
    t_nd: np.ndarray             # (M,) from the segment's first phase-0 sample
    dx: np.ndarray               # (M, 4)
    strobe_error: float          # RMS(measured - predicted) / RMS(measured) at phase-0 samples


@dataclass(frozen=True)
class Segment:
    index: int
    event: EventRecord
    steps: np.ndarray
    t_nd: np.ndarray             # time since the event step, c/U
    dx: np.ndarray               # (K, 4) deviation from the periodic orbit
    strobe: np.ndarray           # indices into steps of the phase-0 samples
    predictions: tuple           # Prediction
    excluded: int = 0            # states of the segment left out: status not "ok" (nonlinear, diverged)

    @property
    def label(self) -> str:
        d = self.event
        for name, v in (("du", d.du_nd), ("dw", d.dw_nd), ("dq", d.dq_nd), ("dθ", d.dtheta_rad)):
            if v != 0.0:
                return f"segment {self.index + 1}: {name} = {v:g}"
        return f"segment {self.index + 1}: {d.description}"


@dataclass(frozen=True)
class LiveComparison:
    method: str
    live_reports: int
    matched: int
    max_eigenvalue_difference: float      # max |Δλ| (U/c) over matched reports
    max_a_difference: float               # max |ΔA| entries
    max_relative_difference: float        # max |Δλ| / max|λ|
    max_a_relative_difference: float      # max |ΔA| / max|A|
    verdict: str                          # VERDICT_IDENTICAL, _WITHIN_ROUNDING or _DIFFERENT
    last_live_eigenvalues_uc: tuple
    last_offline_eigenvalues_uc: tuple
    last_stamp_ns: int | None
    converged_live: bool | None
    converged_offline: bool | None
    differing_stamps_ns: tuple = ()       # stamps of live reports not reproduced (or unmatched)

    @property
    def identical(self) -> bool:
        """Bit for bit (expected where the bag was recorded)."""
        return self.verdict == VERDICT_IDENTICAL

    @property
    def agree(self) -> bool:
        """Identical, or within the rounding sensitivity (another machine, another BLAS)."""
        return self.verdict in (VERDICT_IDENTICAL, VERDICT_WITHIN_ROUNDING)


@dataclass(frozen=True)
class BagAnalysis:
    path: str
    insect: InsectParams
    insect_source: str                    # "bag" or "--insect"
    scales: ReferenceScales
    steps_per_wingbeat: int
    period_nd: float
    wingbeats: float
    estimates: dict                       # method -> OnlineEstimate (all data)
    identified: dict                      # method -> EigenAnalysis
    derivatives: EigenAnalysis | None
    derivatives_source: str
    live: LiveComparison | None
    segments: tuple
    paper_table4: dict | None
    topics: dict
    notes: tuple = ()

    def models(self) -> dict:
        """label -> A for the predictions / comparison: derivatives first."""
        out = {}
        if self.derivatives is not None:
            out["derivatives"] = self.derivatives.system_matrix_nd
        for method, eig in self.identified.items():
            out[f"identified ({method})"] = eig.system_matrix_nd
        return out


# ------------------------------------------------------------------------------ helpers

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


def _replay(streams: BagStreams, estimator: OnlineEstimator, spw: int, every_wingbeat: bool):
    """Feed the estimator as the node does (the deviation from the periodic orbit of every body
    state, ``du_nd``, ``dw_nd``, ``dq_nd``, ``dtheta_rad``, and the events); (stamp_ns, estimate)
    of each estimate it made."""
    st = streams.states
    merged = [(int(o), 0, i) for i, o in enumerate(st.order)]
    merged += [(e.order, 1, e) for e in streams.events]
    merged.sort(key=lambda t: t[0])
    out = []
    for _order, kind, item in merged:
        if kind == 1:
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


def _compare(live: list[ReportRecord], offline: list, scales: ReferenceScales, method: str) -> LiveComparison:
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
    period_nd = 1.0 / (insect.wingbeat_frequency_hz * scales.time_s)
    return _replay(streams, OnlineEstimator(spw, period_nd, method=method, **(estimator_options or {})),
                   spw, every_wingbeat=True)


def live_comparison(streams: BagStreams, insect: InsectParams, steps_per_wingbeat: int | None = None,
                    estimator_options: dict | None = None) -> LiveComparison | None:
    """Only the live-vs-offline comparison of :func:`analyse_bag` (the replay of the method the
    live estimator ran), e.g. to measure its sensitivity to rounding; None without live reports."""
    live_methods = sorted({r.method for r in streams.identified} & set(METHODS))
    if not live_methods:
        return None
    method = live_methods[0]
    replay = replay_estimates(streams, insect, method, steps_per_wingbeat, estimator_options)
    return _compare([r for r in streams.identified if r.method == method], replay,
                    reference_scales(insect), method)


def _segment_bounds(streams: BagStreams) -> list[tuple[EventRecord, int, int | None]]:
    events = sorted(streams.events, key=lambda e: e.effective_step)
    out = []
    for k, e in enumerate(events):
        stop = events[k + 1].effective_step if k + 1 < len(events) else None
        out.append((e, e.effective_step, stop))
    return out


def _propagate(a: np.ndarray, x0: np.ndarray, t_end: float, period_nd: float, per_wingbeat: int = 16):
    dt = period_nd / per_wingbeat
    n = int(math.ceil(t_end / dt)) + 1
    step = expm(np.asarray(a) * dt)
    out = np.empty((n, 4))
    out[0] = x0
    for k in range(1, n):
        out[k] = step @ out[k - 1]
    return np.arange(n) * dt, out


def _segments(streams: BagStreams, spw: int, period_nd: float, models: dict) -> tuple:
    st = streams.states
    order = np.argsort(st.step, kind="stable")
    steps_sorted = st.step[order]
    dt_nd = period_nd / spw
    segments = []
    for k, (event, start, stop) in enumerate(_segment_bounds(streams)):
        sel = order[(steps_sorted >= start) & ((steps_sorted < stop) if stop is not None else True)]
        everything = sel.size
        sel = np.array([i for i in sel if st.status[i] == STATUS_OK], dtype=int)
        if sel.size < 2:
            continue
        steps = st.step[sel]
        t_nd = (steps - start) * dt_nd
        dx = st.dx_nd[sel]
        strobe = np.nonzero(steps % spw == 0)[0]
        preds = []
        if strobe.size >= 2 and np.all(np.isfinite(dx[strobe[0]])):
            i0 = strobe[0]
            t0 = t_nd[i0]
            meas = dx[strobe]
            rms = float(np.sqrt(np.nanmean(meas ** 2)))
            for label, a in models.items():
                tp, xp = _propagate(a, dx[i0], t_nd[-1] - t0, period_nd)
                # the prediction at the phase-0 samples: every per_wingbeat-th point of the grid
                at = xp[np.round((t_nd[strobe] - t0) / (period_nd / 16)).astype(int)]
                err = float(np.sqrt(np.nanmean((meas - at) ** 2))) / rms if rms > 0 else math.nan
                preds.append(Prediction(label, tp + t0, xp, err))
        segments.append(Segment(k, event, steps, t_nd, dx, strobe, tuple(preds), int(everything - sel.size)))
    return tuple(segments)


# ------------------------------------------------------------------------------ the pipeline

def analyse_bag(streams: BagStreams, insect: InsectParams, insect_source: str = "bag",
                steps_per_wingbeat: int | None = None, methods=METHODS,
                estimator_options: dict | None = None) -> BagAnalysis:
    """The offline analysis of one run (see the module docstring)."""
    st = streams.states
    if len(st) < 2:
        raise BagAnalysisError(f"{streams.path}: the body-state topic has {len(st)} messages; nothing to analyse")
    if not streams.events:
        raise BagAnalysisError(f"{streams.path}: no disturbance events in the bag: no response to identify")
    spw = int(steps_per_wingbeat) if steps_per_wingbeat else infer_steps_per_wingbeat(st)
    scales = reference_scales(insect)
    period_nd = scales.wingbeat_period_nd   # as the estimator node
    notes = []
    # the bag's own clock must agree with the insect: time_nd advances period_nd per wingbeat
    order = np.argsort(st.step, kind="stable")
    dsteps = np.diff(st.step[order])
    dtime = np.diff(st.time_nd[order])
    good = dsteps > 0
    if np.any(good):
        per_step = float(np.median(dtime[good] / dsteps[good]))
        if per_step > 0 and abs(per_step * spw / period_nd - 1.0) > 1e-6:
            raise BagAnalysisError(
                f"{streams.path}: the bag's time_nd advances {per_step * spw:.6g} c/U per wingbeat, "
                f"but {insect.name}'s wingbeat period is {period_nd:.6g} c/U (with {spw} steps per "
                "wingbeat): the bag was recorded for another insect or step count (give --insect / "
                "--steps-per-wingbeat)")
    options = dict(estimator_options or {})
    live_methods = {r.method for r in streams.identified}
    estimates, identified, replays = {}, {}, {}
    for method in methods:
        replay = _replay(streams, OnlineEstimator(spw, period_nd, method=method, **options), spw,
                         every_wingbeat=method in live_methods)
        replays[method] = replay
        if not replay:
            notes.append(f"{method}: no estimate (too little data)")
            continue
        est: OnlineEstimate = replay[-1][1]
        estimates[method] = est
        try:
            identified[method] = analyse_matrix(est.a_matrix_nd, scales, source=f"identified ({method}, offline)")
        except ValueError as exc:
            notes.append(f"{method}: {exc}")
    derivatives, dsource = None, "none"
    if streams.derivatives:
        derivatives = analyse_matrix(streams.derivatives[-1].a_matrix_nd, scales, source="derivatives")
        dsource = "bag (/insect/stability/derivatives)"
    live = None
    for method in sorted(live_methods):
        if method in replays:
            live = _compare([r for r in streams.identified if r.method == method], replays[method], scales, method)
            break
    notes.append("responses: the deviation from the periodic orbit recorded in BodyState (du_nd, ...)")
    models = {}
    if derivatives is not None:
        models["derivatives"] = derivatives.system_matrix_nd
    for method, eig in identified.items():
        models[f"identified ({method})"] = eig.system_matrix_nd
    segments = _segments(streams, spw, period_nd, models)
    paper = None
    key = insect.name if insect.name in PAPER_INSECTS else None
    if key:
        from insect_stability.paper import paper_values
        paper = paper_values(key).get("table4")
    wingbeats = float((int(np.max(st.step)) - int(np.min(st.step))) / spw)
    return BagAnalysis(streams.path, insect, insect_source, scales, spw, period_nd, wingbeats, estimates,
                       identified, derivatives, dsource, live, segments, paper, dict(streams.topics),
                       tuple(notes))


# ------------------------------------------------------------------------------ output

def paper_table4_eigenvalues(table4: dict | None) -> list[complex]:
    """Table 4 (U/c) as eigenvalues: the pair (both signs), mode 2, mode 3."""
    if not table4:
        return []
    lam = complex(table4["mode1_real_Uc"], table4["mode1_imag_Uc"])
    return [lam, lam.conjugate(), complex(table4["mode2_Uc"], 0.0), complex(table4["mode3_Uc"], 0.0)]


def _pair(z: complex) -> list:
    return [float(z.real), float(z.imag)]


def _num(x):
    return float(x) if x is not None and math.isfinite(x) else None


def to_json_dict(result: BagAnalysis) -> dict:
    out = {
        "bag": result.path,
        "insect": result.insect.name,
        "insect_from": result.insect_source,
        "steps_per_wingbeat": result.steps_per_wingbeat,
        "wingbeat_period_nd": result.period_nd,
        "wingbeats": result.wingbeats,
        "topics": result.topics,
        "identified": {},
        "derivatives": None,
        "live_vs_offline": None,
        "segments": [],
        "paper_table4_Uc": [_pair(z) for z in paper_table4_eigenvalues(result.paper_table4)] or None,
        "notes": list(result.notes),
    }
    for method, eig in result.identified.items():
        est = result.estimates[method]
        d = eigen_to_json(eig)
        d.update({"method": method, "fit_quality": _num(est.fit_quality),
                  "relative_residual": _num(est.relative_residual), "n_samples": est.n_samples,
                  "n_segments": est.n_segments, "converged": est.converged})
        out["identified"][method] = d
    if result.derivatives is not None:
        out["derivatives"] = eigen_to_json(result.derivatives)
        out["derivatives"]["from"] = result.derivatives_source
    if result.live is not None:
        c = result.live
        out["live_vs_offline"] = {
            "method": c.method, "live_reports": c.live_reports, "matched": c.matched,
            "max_eigenvalue_difference_Uc": _num(c.max_eigenvalue_difference),
            "max_relative_difference": _num(c.max_relative_difference),
            "max_a_matrix_difference": _num(c.max_a_difference),
            "max_a_matrix_relative_difference": _num(c.max_a_relative_difference),
            "verdict": c.verdict, "identical": c.identical, "agree": c.agree,
            "tolerance_relative": AGREEMENT_TOLERANCE,
            "last_stamp_ns": c.last_stamp_ns,
            "last_live_eigenvalues_Uc": [_pair(z) for z in c.last_live_eigenvalues_uc],
            "last_offline_eigenvalues_Uc": [_pair(z) for z in c.last_offline_eigenvalues_uc],
            "converged_live": c.converged_live, "converged_offline": c.converged_offline,
            "differing_stamps_ns": list(c.differing_stamps_ns),
        }
    for seg in result.segments:
        out["segments"].append({
            "index": seg.index, "label": seg.label, "event_id": seg.event.event_id,
            "effective_step": seg.event.effective_step, "samples": int(seg.steps.size),
            "excluded_not_ok": seg.excluded,
            "wingbeats": float(seg.steps.size / result.steps_per_wingbeat),
            "initial_deviation_nd": [_num(v) for v in seg.dx[seg.strobe[0]]] if seg.strobe.size else None,
            "prediction_error": {p.model: _num(p.strobe_error) for p in seg.predictions},
        })
    out["state_order"] = list(STATE_NAMES)
    return out


def _c(z: complex, digits: int = 5) -> str:
    if z.imag == 0.0:
        return f"{z.real:+.{digits}f}"
    return f"{z.real:+.{digits}f}{'+' if z.imag >= 0 else '-'}{abs(z.imag):.{digits}f}i"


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
            rows.append([name, str(m.number), m.kind, _c(m.eigenvalue_uc), _c(m.eigenvalue_n, 4),
                         f"{m.period_wingbeats:.1f}" if math.isfinite(m.period_wingbeats) else "-",
                         f"{m.time_to_double_or_half_wingbeats:.1f}"
                         + (" (double)" if m.doubles else " (half)")])
    if result.paper_table4:
        p = result.paper_table4
        rows.append(["paper Table 4", "1", "unstable_oscillatory",
                     _c(complex(p["mode1_real_Uc"], p["mode1_imag_Uc"]), 3),
                     _c(complex(p["mode1_real_n"], p["mode1_imag_n"]), 3), "", ""])
        rows.append(["paper Table 4", "2", "fast_subsidence", _c(complex(p["mode2_Uc"], 0), 3),
                     _c(complex(p["mode2_n"], 0), 3), "", ""])
        rows.append(["paper Table 4", "3", "slow_subsidence", _c(complex(p["mode3_Uc"], 0), 3),
                     _c(complex(p["mode3_n"], 0), 3), "", ""])
    return rows


def render_table(title: str, header: list[str], rows: list[list[str]], markdown: bool = False) -> str:
    if markdown:
        lines = [f"**{title}**", "", "| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
        lines += ["| " + " | ".join(r) + " |" for r in rows]
        return "\n".join(lines) + "\n"
    widths = [max([len(h)] + [len(r[i]) for r in rows]) for i, h in enumerate(header)]
    lines = [title, "  ".join(h.ljust(w) for h, w in zip(header, widths)), "  ".join("-" * w for w in widths)]
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths)) for r in rows]
    return "\n".join(lines) + "\n"


SEGMENT_HEADER = ["segment", "wingbeats", "left out (status not ok)"]


def segment_row(result: BagAnalysis, seg: Segment, errs: dict, models: list) -> list[str]:
    return ([seg.label, f"{seg.steps.size / result.steps_per_wingbeat:.0f}",
             f"{seg.excluded} steps" if seg.excluded else "0"]
            + [f"{errs[m]:.3f}" if m in errs and math.isfinite(errs[m]) else "-" for m in models])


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


def render_text(result: BagAnalysis, markdown: bool = False) -> str:
    parts = [f"{result.path}: {result.insect.name} (insect from {result.insect_source}), "
             f"{result.steps_per_wingbeat} steps/wingbeat, {result.wingbeats:.0f} wingbeats, "
             f"{len(result.segments)} disturbance segments\n"]
    parts.append(render_table("Eigenmodes: derivative-based, identified offline, paper (U/c; λ/n; "
                              "period and time to double/half in wingbeats)",
                              ["source", "mode", "kind", "λ (U/c)", "λ/n", "period", "t2"],
                              mode_rows(result), markdown))
    fit_rows = []
    for method, est in result.estimates.items():
        fit_rows.append([method, f"{est.fit_quality:.6f}", f"{est.relative_residual:.3g}", str(est.n_samples),
                         str(est.n_segments), "yes" if est.converged else "no"])
    parts.append(render_table("Identification (offline, OnlineEstimator on the bag's states)",
                              ["method", "fit quality", "rel. residual", "samples", "segments", "converged"],
                              fit_rows, markdown))
    seg_rows = []
    models = list(result.models())
    for seg in result.segments:
        errs = {p.model: p.strobe_error for p in seg.predictions}
        seg_rows.append(segment_row(result, seg, errs, models))
    parts.append(render_table("Linear-model prediction error at the phase-0 samples "
                              "(RMS(measured - expm(A t) δx0) / RMS(measured))",
                              SEGMENT_HEADER + models, seg_rows, markdown))
    parts.append(live_summary(result) + "\n")
    for note in result.notes:
        parts.append(f"note: {note}\n")
    return "\n".join(parts)
