"""PNG figures of an offline bag analysis (matplotlib, Agg backend; no display needed).

* :func:`plot_segment`: δu, δw, δq, δθ of one disturbance segment (deviations from the identified
  periodic orbit, every step, and the phase-0 samples) with the linear-model predictions
  expm(A t) δx0 of each A (derivatives, identified) from the segment's first phase-0 sample;
* :func:`plot_eigenvalues`: the eigenvalue map in U/c (derivatives, identified, paper Table 4);
* :func:`plot_mode_shapes`: eigenvector magnitude (log scale) and phase of each mode, normalised
  to δθ = 1, beside paper Table 5 for the paper's insects.

:func:`write_all` writes them all into a directory and returns {name: path}.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from insect_stability.offline import BagAnalysis, Segment, paper_table4_eigenvalues

_LABELS = ("δu/U", "δw/U", "δq c/U", "δθ (rad)")
_STYLE = {
    "derivatives": dict(color="tab:blue", ls="--", marker="o"),
    "identified (stroboscopic)": dict(color="tab:red", ls="-", marker="x"),
    "identified (equation_error)": dict(color="tab:green", ls=":", marker="+"),
    "paper Table 4": dict(color="black", ls="", marker="s"),
}


def _pyplot():
    import matplotlib
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt
    return plt


def _save(plt, fig, path) -> Path:
    """Lay out, write (PNG, 90 dpi) and close the figure; its path."""
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def plot_segment(result: BagAnalysis, seg: Segment, path) -> Path:
    plt = _pyplot()
    per_wb = result.period_nd
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    t_wb = seg.t_nd / per_wb
    for k, ax in enumerate(axes):
        ax.plot(t_wb, seg.dx[:, k], color="0.6", lw=0.8, label="simulated (every step)")
        ax.plot(t_wb[seg.strobe], seg.dx[seg.strobe, k], "k.", ms=5, label="simulated, phase 0")
        for p in seg.predictions:
            st = _STYLE.get(p.model, {})
            ax.plot(p.t_nd / per_wb, p.dx[:, k], color=st.get("color"), ls=st.get("ls", "-"), lw=1.2,
                    label=f"expm(A t) δx0, A {p.model} (err {p.strobe_error:.3f})")
        ax.set_ylabel(_LABELS[k])
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("wingbeats since the disturbance")
    axes[0].set_title(f"{result.insect.name}, {seg.label}: deviation from the periodic orbit")
    axes[0].legend(fontsize=7, loc="best")
    return _save(plt, fig, path)


def plot_eigenvalues(result: BagAnalysis, path) -> Path:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 5.5))
    sets = []
    if result.derivatives is not None:
        sets.append(("derivatives", result.derivatives.eigenvalues_uc))
    for method, eig in result.identified.items():
        sets.append((f"identified ({method})", eig.eigenvalues_uc))
    table4 = paper_table4_eigenvalues(result.paper_table4)
    if table4:
        sets.append(("paper Table 4", np.array(table4)))
    for label, values in sets:
        st = _STYLE.get(label, {})
        ax.plot(np.real(values), np.imag(values), ls="", marker=st.get("marker", "o"), color=st.get("color"),
                ms=9 if st.get("marker") != "s" else 6, mfc="none" if st.get("marker") in ("o", "s") else None,
                label=label)
    ax.axvline(0.0, color="0.5", lw=0.8)
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel("Re λ (U/c)")
    ax.set_ylabel("Im λ (U/c)")
    ax.set_title(f"{result.insect.name}: eigenvalues of the longitudinal system (U/c units)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(plt, fig, path)


def _paper_table5(result: BagAnalysis):
    from insect_aero.insects import PAPER_INSECTS
    if result.insect.name not in PAPER_INSECTS:
        return None
    from insect_stability.paper import paper_values
    return paper_values(result.insect.name).get("table5") or None


def plot_mode_shapes(result: BagAnalysis, path) -> Path:
    plt = _pyplot()
    sources = []
    if result.derivatives is not None:
        sources.append(("derivatives", result.derivatives))
    for method, eig in result.identified.items():
        sources.append((f"identified ({method})", eig))
    n_modes = max((len(e.modes) for _, e in sources), default=0)
    table5 = _paper_table5(result)
    fig, axes = plt.subplots(2, max(n_modes, 1), figsize=(4 * max(n_modes, 1), 6), squeeze=False)
    names = ["δu", "δw", "δq", "δθ"]
    x = np.arange(4)
    columns = [(label, eig) for label, eig in sources] + ([("paper Table 5", None)] if table5 else [])
    width = 0.8 / max(len(columns), 1)
    for j in range(n_modes):
        ax_m, ax_p = axes[0, j], axes[1, j]
        title = None
        for c, (label, eig) in enumerate(columns):
            if eig is None:
                rows = table5.get(f"mode{j + 1}")
                if not rows:
                    continue
                mag = np.array([r[0] for r in rows], float)
                ph = np.array([r[1] for r in rows], float)
            else:
                if j >= len(eig.modes):
                    continue
                mode = eig.modes[j]
                mag, ph = mode.magnitude, mode.phase_deg
                title = title or f"mode {mode.number}: {mode.kind.replace('_', ' ')}"
            color = _STYLE.get(label, {}).get("color") if label != "paper Table 5" else "black"
            ax_m.bar(x + (c - (len(columns) - 1) / 2) * width, mag, width, color=color, alpha=0.8, label=label)
            ax_p.bar(x + (c - (len(columns) - 1) / 2) * width, ph, width, color=color, alpha=0.8, label=label)
        ax_m.set_yscale("log")
        ax_m.set_title(title or f"mode {j + 1}", fontsize=10)
        ax_m.set_ylabel("|eigenvector| (δθ = 1)")
        ax_p.set_ylabel("phase (deg)")
        ax_p.set_ylim(0, 360)
        ax_p.set_yticks([0, 90, 180, 270, 360])
        for ax in (ax_m, ax_p):
            ax.set_xticks(x)
            ax.set_xticklabels(names)
            ax.grid(alpha=0.3, axis="y")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"{result.insect.name}: mode shapes (order δu/U, δw/U, δq c/U, δθ)")
    return _save(plt, fig, path)


def write_all(result: BagAnalysis, out_dir) -> dict:
    out = Path(out_dir)
    files = {}
    for seg in result.segments:
        files[f"segment_{seg.index + 1}"] = plot_segment(result, seg, out / f"responses_segment_{seg.index + 1}.png")
    files["eigenvalues"] = plot_eigenvalues(result, out / "eigenvalues.png")
    files["mode_shapes"] = plot_mode_shapes(result, out / "mode_shapes.png")
    return files
