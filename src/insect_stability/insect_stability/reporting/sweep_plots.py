"""PNG figures of a parameter sweep (matplotlib, Agg backend), drawn from the flat rows of
:mod:`insect_stability.sweep` (or the table read back):

* :func:`plot_stability_map`: the eigenvalues of the modes (paper numbering, §3.2; units of the
  wingbeat frequency n) over the varied fields: for two fields a map per panel (mode-1 growth
  rate Re λ1/n with its zero contour, mode-1 Im λ1/n, then Re λ/n of modes 2, 3 and 4 where a
  point has them), for one field a line plot; failed points are crosses;
* :func:`plot_rigid_body`: the rigid-body difference (largest relative difference between the
  eigenvalues of A identified from the wingbeat-resolved responses and of A from the
  cycle-averaged derivatives) against max|λ|/n (§3.3.1), for the built-in insects and the points.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .plots import _pyplot, _save


def _value(row: dict, column: str) -> float:
    v = row.get(column) if row.get("ok") else None
    return math.nan if v is None else float(v)


def _panels(rows: list[dict]) -> list[tuple[str, str]]:
    """(column, title) of each panel: mode-1 Re and Im, then Re of every further mode present."""
    panels = [("mode1_re_n", "mode 1: growth rate Re λ/n"), ("mode1_im_n", "mode 1: Im λ/n")]
    for k in range(2, 5):
        if any(r.get("ok") and r.get(f"mode{k}_re_n") is not None for r in rows):
            panels.append((f"mode{k}_re_n", f"mode {k}: Re λ/n"))
    return panels


def _kinds(rows: list[dict], column: str) -> str:
    kinds = sorted({r[column.replace("_re_n", "_kind").replace("_im_n", "_kind")]
                    for r in rows if r.get("ok") and r.get(column) is not None})
    return ", ".join(k.replace("_", " ") for k in kinds)


def plot_stability_map(rows: list[dict], fields: list[str], path, title: str = "") -> Path:
    """The stability map over one or two varied fields (``fields``, the grid's order)."""
    if len(fields) not in (1, 2):
        raise ValueError(f"a stability map needs one or two varied fields, got {len(fields)}")
    plt = _pyplot()
    panels = _panels(rows)
    if len(fields) == 1:
        return _line_plot(plt, rows, fields[0], panels, path, title)
    fx, fy = fields[1], fields[0]          # the first field varies slowest: rows of the map
    xs = sorted({r[fx] for r in rows})
    ys = sorted({r[fy] for r in rows})
    cols = 2
    nrows = math.ceil(len(panels) / cols)
    fig, axes = plt.subplots(nrows, cols, figsize=(10, 4 * nrows), squeeze=False)
    failed = [(r[fx], r[fy]) for r in rows if not r.get("ok")]
    for ax, (column, label) in zip(axes.flat, panels):
        grid = np.full((len(ys), len(xs)), np.nan)
        for r in rows:
            grid[ys.index(r[fy]), xs.index(r[fx])] = _value(r, column)
        finite = grid[np.isfinite(grid)]
        if column.endswith("_re_n") and finite.size:
            # diverging colours centred on zero: red grows, blue decays
            lim = float(np.max(np.abs(finite))) or 1.0
            mesh = ax.pcolormesh(xs, ys, grid, shading="nearest", cmap="RdBu_r", vmin=-lim, vmax=lim)
            if finite.min() < 0.0 < finite.max() and len(xs) > 1 and len(ys) > 1:
                ax.contour(xs, ys, grid, levels=[0.0], colors="k", linewidths=1.2)
        else:
            mesh = ax.pcolormesh(xs, ys, grid, shading="nearest", cmap="viridis")
        fig.colorbar(mesh, ax=ax, label="λ/n")
        if failed:
            ax.plot(*zip(*failed), "kx", ms=8, label="failed point")
            ax.legend(loc="best", fontsize=7)
        kinds = _kinds(rows, column)
        ax.set_title(f"{label}\n({kinds})" if kinds else label, fontsize=9)
        ax.set_xlabel(fx)
        ax.set_ylabel(fy)
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title)
    return _save(plt, fig, path)


def _line_plot(plt, rows, field, panels, path, title) -> Path:
    fig, ax = plt.subplots(figsize=(8, 5))
    xs = [r[field] for r in rows]
    for k, (column, label) in enumerate(panels):
        ys = [_value(r, column) for r in rows]
        kinds = _kinds(rows, column)
        ax.plot(xs, ys, ls="--" if column.endswith("_im_n") else "-", marker="o", ms=4,
                color=f"C{k}", label=f"{label} ({kinds})" if kinds else label)
    failed = [r[field] for r in rows if not r.get("ok")]
    if failed:
        ax.plot(failed, [0.0] * len(failed), "kx", ms=9, label="failed point")
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel(field)
    ax.set_ylabel("λ / n")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title or "eigenvalues of the modes")
    return _save(plt, fig, path)


def plot_rigid_body(rows: list[dict], references: list[dict], path, colour_field: str | None = None,
                    title: str = "") -> Path:
    """Rigid-body difference against max|λ|/n: the reference insects (labelled) and the points
    (coloured by ``colour_field``)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 5.5))
    points = [r for r in rows if r.get("ok") and r.get("rigid_body_difference") is not None]
    if points:
        x = [r["largest_eigenvalue_over_n"] for r in points]
        y = [r["rigid_body_difference"] for r in points]
        if colour_field:
            sc = ax.scatter(x, y, c=[r[colour_field] for r in points], cmap="viridis", s=22,
                            label="sweep points")
            fig.colorbar(sc, ax=ax, label=colour_field)
        else:
            ax.scatter(x, y, s=22, label="sweep points")
    for r in references:
        if r.get("ok") and r.get("rigid_body_difference") is not None:
            ax.plot(r["largest_eigenvalue_over_n"], r["rigid_body_difference"], "s", color="k", ms=7)
            ax.annotate(r.get("insect") or r["key"], (r["largest_eigenvalue_over_n"],
                                                      r["rigid_body_difference"]),
                        textcoords="offset points", xytext=(6, 4), fontsize=8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("max |λ| / n  (A from the derivatives; §3.3.1 compares it with 2π)")
    ax.set_ylabel("rigid-body difference: max relative difference of the\n"
                  "identified (stroboscopic) eigenvalues to the derivative ones")
    ax.grid(alpha=0.3, which="both")
    if points:
        ax.legend(fontsize=8)
    ax.set_title(title or "where the rigid-body (cycle-averaged) model stops holding")
    return _save(plt, fig, path)
