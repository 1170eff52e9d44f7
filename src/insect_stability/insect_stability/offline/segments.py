"""The disturbance responses of a bag and the linear-model predictions of each segment.

A segment runs from one event's effective step to the next event's; its response is the
BodyState deviation from the periodic orbit (``du_nd``...). From the segment's first phase-0
sample δx_0: δx(t) = expm(A t) δx_0 for each A; the mismatch at the phase-0 samples is reported
relative to the response's RMS.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

from insect_stability.offline.records import STATUS_OK, BagStreams, EventRecord, Prediction, Segment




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


def disturbance_segments(streams: BagStreams, spw: int, period_nd: float, models: dict) -> tuple:
    """One :class:`Segment` per event with at least two "ok" states, with a :class:`Prediction`
    for each model (label -> A) where the segment has two phase-0 samples."""
    st = streams.states
    order = np.argsort(st.step, kind="stable")
    steps_sorted = st.step[order]
    dt_nd = period_nd / spw
    out = []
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
        out.append(Segment(k, event, steps, t_nd, dx, strobe, tuple(preds), int(everything - sel.size)))
    return tuple(out)
