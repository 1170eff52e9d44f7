"""The estimator's closed-loop identification replayed on a bag (a run with the flight controller
and the estimator told its law), and the comparison with the live ``ClosedLoopReport``\\ s.

:func:`replay_closed_loop` feeds :class:`insect_stability.closed_loop_identification.OnlineClosedLoop`
what the estimator node feeds it (the phase-0 deviations in step order, a step's events before
its state; the controls applied) and asks for the estimate of every wingbeat in order, as the
node does once x_0..x_W and u_0..u_W are in. An estimate of wingbeat W reads only x_0..x_W,
u_0..u_W and the events before x_W, so the order in which the node received them does not
change it. It also checks the law as the node does: every recorded control's ``unsaturated_rad``
against the law's output for the recorded states (:func:`insect_stability.control_law.control_update`).
:func:`compare_closed_loop` pairs each live report with the offline estimate of its wingbeat:
identical to the bit where the bag was recorded (the same code on the same floats), within
:data:`~insect_stability.offline.records.AGREEMENT_TOLERANCE` on another machine. A law other
than the run's (another weight, plant or load model) shows in the design eigenvalues, which the
report carries: the comparison is then DIFFERENT.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from insect_stability.closed_loop_identification import OnlineClosedLoop, OnlineClosedLoopEstimate
from insect_stability.control_law import ControlLaw, control_update, initial_memory, startup_outputs
from insect_stability.offline.records import (AGREEMENT_TOLERANCE, VERDICT_DIFFERENT, VERDICT_IDENTICAL,
                                              VERDICT_WITHIN_ROUNDING, BagStreams)

#: the node's tolerance on a control against the law's output (estimator_node._check_law)
LAW_TOLERANCE_RAD = 1e-12
STATUS_DIVERGED = "diverged"           # BodyState.STATUS_DIVERGED


@dataclass(frozen=True)
class ControlRecord:
    """One ``FlightControl``."""
    order: int
    wingbeat: int
    inputs_rad: tuple            # (dPhi, dphibar, dalpha1, dalpha2) applied, after the limits
    unsaturated_rad: tuple       # the law's output before the limits
    input_limit_rad: float


@dataclass(frozen=True)
class ClosedLoopRecord:
    """One ``ClosedLoopReport`` (the fields the comparison reads)."""
    order: int
    wingbeat: int
    design: str
    delay_wingbeats: int
    dither_rad: float
    law_verified: bool
    converged: bool
    closed_uc: tuple             # complex, matched to design_uc
    design_uc: tuple
    closed_matrix: np.ndarray    # (n, n)


@dataclass(frozen=True)
class ClosedLoopComparison:
    live_reports: int
    matched: int                          # live reports with an offline estimate of their wingbeat
    law_verified: bool                    # every recorded control is the law's output (offline)
    max_relative_difference: float        # max |Δλ| / max|λ| of the closed loop, over matched reports
    max_design_relative_difference: float # the same for the design eigenvalues (another law: > 0)
    max_matrix_relative_difference: float # max |Δ closed matrix| / max|closed matrix|
    verdict: str                          # VERDICT_IDENTICAL, _WITHIN_ROUNDING or _DIFFERENT
    last_wingbeat: int | None
    last_live_uc: tuple
    last_offline_uc: tuple
    last_design_uc: tuple
    converged_live: bool | None
    converged_offline: bool | None
    differing_wingbeats: tuple = ()


def replay_closed_loop(streams: BagStreams, law: ControlLaw, spw: int, min_events: int = 4,
                       tolerance: float = 0.01) -> tuple[list[OnlineClosedLoopEstimate], bool]:
    """(every estimate the node would make, in wingbeat order; whether every recorded control
    is the law's output for the recorded states)."""
    st = streams.states
    online = OnlineClosedLoop(law, spw, min_events=min_events, tolerance=tolerance)
    # the node uses no state from the divergence on (estimator_node._on_state)
    diverged = [int(st.step[i]) for i in range(len(st)) if st.status[i] == STATUS_DIVERGED]
    end = min(diverged, default=None)
    merged = [(int(st.step[i]), 1, int(o), i) for i, o in enumerate(st.order)
              if int(st.step[i]) % spw == 0 and (end is None or int(st.step[i]) < end)]
    merged += [(int(e.effective_step), 0, e.order, e) for e in streams.events]
    merged.sort(key=lambda t: t[:3])
    memory = initial_memory(law)
    expected = {o.wingbeat_index: o.unsaturated_rad for o in startup_outputs(law)}
    last_wingbeat = -1
    for step, kind, _order, item in merged:
        if kind == 0:
            online.add_event(item.effective_step)
            continue
        x = st.dx_nd[item]
        online.add_state(step, x)
        memory, out = control_update(law, memory, step // spw, x)
        expected[out.wingbeat_index] = out.unsaturated_rad
        last_wingbeat = step // spw
    verified = True
    for c in streams.controls:
        online.add_control(c.wingbeat, c.inputs_rad)
        want = expected.get(c.wingbeat)
        if want is not None and not np.allclose(want, c.unsaturated_rad, rtol=0.0, atol=LAW_TOLERANCE_RAD):
            verified = False
    estimates = []
    for w in range(last_wingbeat + 1):
        if not online.ready(w):
            break
        est = online.estimate(w)
        if est is not None:
            estimates.append(est)
    return estimates, verified


def _relative(a, b) -> float:
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        return float("inf")
    if a.size == 0:
        return 0.0
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1e-300))


def compare_closed_loop(live: list[ClosedLoopRecord], offline: list[OnlineClosedLoopEstimate],
                        law_verified: bool, diverged: bool = False) -> ClosedLoopComparison:
    """Each live report against the offline estimate of its wingbeat (see the module docstring).
    ``diverged``: the run diverged, after which the node re-sends its last report unconverged;
    the converged flags are then not compared."""
    by_wingbeat = {e.wingbeat: e for e in offline}
    max_ev = max_design = max_matrix = 0.0
    matched, differing, last = 0, [], None
    for rep in live:
        est = by_wingbeat.get(rep.wingbeat)
        if est is None:
            differing.append(rep.wingbeat)
            continue
        matched += 1
        ident = est.identification
        ev = _relative(rep.closed_uc, ident.closed_eigenvalues_uc)
        design = _relative(rep.design_uc, ident.design_eigenvalues_uc)
        matrix = _relative(rep.closed_matrix, ident.closed_matrix)
        # the node's flag is the estimate's and its law check's so far; offline the whole run's
        converged_offline = bool(est.converged and law_verified)
        if (max(ev, design, matrix) > AGREEMENT_TOLERANCE
                or (not diverged and rep.law_verified and law_verified
                    and bool(rep.converged) != converged_offline)):
            differing.append(rep.wingbeat)
        max_ev, max_design, max_matrix = max(max_ev, ev), max(max_design, design), max(max_matrix, matrix)
        last = (rep, est, converged_offline)
    if matched == 0 or differing or not law_verified or any(not r.law_verified for r in live):
        verdict = VERDICT_DIFFERENT
    elif max_ev == max_design == max_matrix == 0.0:
        verdict = VERDICT_IDENTICAL
    else:
        verdict = VERDICT_WITHIN_ROUNDING
    return ClosedLoopComparison(
        live_reports=len(live), matched=matched, law_verified=law_verified, max_relative_difference=max_ev,
        max_design_relative_difference=max_design, max_matrix_relative_difference=max_matrix, verdict=verdict,
        last_wingbeat=last[0].wingbeat if last else None,
        last_live_uc=tuple(last[0].closed_uc) if last else (),
        last_offline_uc=tuple(complex(v) for v in last[1].identification.closed_eigenvalues_uc) if last else (),
        last_design_uc=tuple(complex(v) for v in last[1].identification.design_eigenvalues_uc) if last else (),
        converged_live=bool(last[0].converged) if last else None,
        converged_offline=last[2] if last else None, differing_wingbeats=tuple(differing))
