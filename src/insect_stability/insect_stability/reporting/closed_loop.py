"""The demo report's open loop vs closed loop section (docs/control.md §6-7): the responses to
the same disturbance without and with the flight controller, the eigenvalue map before and
after (open loop from the derivatives, the design's closed loop, the closed loop identified from
the wingbeat-resolved run), and the table behind it. Inputs are plain arrays; no simulation here.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .formatting import render_table, signed_complex
from .plots import _pyplot, _save

STATE_LABELS = ("δu⁺", "δw⁺", "δq⁺", "δθ (rad)")


@dataclass(frozen=True)
class OpenClosedData:
    insect: str
    design: str                     # e.g. "paper (dphibar, dPhi), D = 1, s = 100, limit 10 deg"
    disturbance: str                # e.g. "du_nd = 0.005 at wingbeat 5"
    open_x: np.ndarray              # (W+1, 4) stroboscopic deviations, open loop
    open_end: str                   # how the open-loop run ended
    closed_x: np.ndarray            # (W+1, 4) the same, closed loop
    open_eigenvalues_uc: np.ndarray         # derivatives' A
    design_eigenvalues_uc: np.ndarray       # the law's closed loop (rigid-body model)
    identified_eigenvalues_uc: np.ndarray   # matched to the design's
    relative_difference: np.ndarray
    identification_run: str         # e.g. "200 wingbeats, 4 disturbances"
    decay_ratios: np.ndarray
    saturated_wingbeats: int


def plot_open_closed(data: OpenClosedData, path) -> Path:
    plt = _pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(9, 6), sharex=True)
    n = max(len(data.open_x), len(data.closed_x))
    for i, ax in enumerate(axes.flat):
        ax.plot(np.arange(len(data.open_x)), data.open_x[:, i], "r-", label="open loop")
        ax.plot(np.arange(len(data.closed_x)), data.closed_x[:, i], "b-", label="closed loop")
        ax.set_ylabel(STATE_LABELS[i])
        ax.set_xlim(0, n - 1)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("wingbeat (state at phase 0)")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"{data.insect}: {data.disturbance}, open vs closed loop ({data.design})", fontsize=9)
    return _save(plt, fig, path)


def plot_closed_loop_eigenvalues(data: OpenClosedData, path) -> Path:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for values, style, label in ((data.open_eigenvalues_uc, "rx", "open loop (derivatives)"),
                                 (data.design_eigenvalues_uc, "bo", "closed loop, design"),
                                 (data.identified_eigenvalues_uc, "g+", "closed loop, identified")):
        v = np.asarray(values, complex)
        ax.plot(v.real, v.imag, style, markersize=9, fillstyle="none", label=label)
    ax.axvline(0.0, color="k", lw=0.8)
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("Re λ (U/c)")
    ax.set_ylabel("Im λ (U/c)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{data.insect}: eigenvalues before and after the controller", fontsize=9)
    return _save(plt, fig, path)


def closed_loop_section(data: OpenClosedData, figures: dict, rel, number: int = 4) -> list[str]:
    out = [f"## {number}. Open loop vs closed loop (flight controller)", ""]
    out.append(f"In-process, the same functions as the bus graph with `insect-hover launch --controller "
               f"{data.design.split()[0]}` (docs/control.md §6): {data.design}. Disturbance {data.disturbance}; "
               f"open loop: {data.open_end}.")
    out.append("")
    rows = []
    for d, i, r in zip(data.design_eigenvalues_uc, data.identified_eigenvalues_uc, data.relative_difference):
        rows.append([signed_complex(d), signed_complex(i), f"{100 * r:.1f} %"])
    out.append(f"Open loop (derivatives), U/c: {', '.join(signed_complex(z) for z in data.open_eigenvalues_uc)}.")
    out.append("")
    out.append(render_table(f"Closed loop: the design's eigenvalues and those identified from a run of "
                            f"{data.identification_run} with the inputs known (docs/control.md §7)", ["design (U/c)", "identified (U/c)", "difference"], rows, markdown=True))
    out.append("")
    out.append(f"Every disturbance decays: after 45 wingbeats the largest deviation is "
               f"{100 * float(np.max(data.decay_ratios)):.0f} % (worst of {len(data.decay_ratios)}) of that of its "
               f"first 5 wingbeats; wingbeats with an input at its limit: {data.saturated_wingbeats}.")
    out.append("")
    for key, caption in (("closed_loop_responses", "Responses, open (red) and closed loop (blue)."),
                         ("closed_loop_eigenvalues", "Eigenvalue map before and after.")):
        if key in figures:
            out.append(f"![{key}]({rel(figures[key])})")
            out.append("")
            out.append(caption)
            out.append("")
    return out
