"""The side-view animation of a recorded run (matplotlib): the body and wings of each frame
(:mod:`insect_sim.render.scene`), the path of the body frame, and a readout of the body state;
written as GIF (pillow, always available) or MP4 (ffmpeg, where installed), with a progress bar
on stderr."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

from insect_sim.render.bag_scene import BagScene
from insect_sim.render.scene import SceneFrame, extent_m, scene_frames

#: figure size (inches) and resolution: a 512 x 320 pixel animation, small enough for a report
FIGURE_SIZE_IN = (6.4, 4.0)
DPI = 80
MM = 1e3


def ffmpeg_available() -> bool:
    from matplotlib import animation
    return animation.writers.is_available("ffmpeg")


class ProgressBar:
    """``render: [#####.....] 12/40 frames`` on one line of ``stream`` (rewritten in place on a
    terminal; elsewhere a line at every tenth)."""

    def __init__(self, total: int, stream=None, width: int = 30):
        self.total = max(1, int(total))
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last_tenth = -1

    def update(self, done: int) -> None:
        filled = int(self.width * done / self.total)
        text = f"render: [{'#' * filled}{'.' * (self.width - filled)}] {done}/{self.total} frames"
        if self.tty:
            self.stream.write("\r" + text + ("\n" if done >= self.total else ""))
        else:
            tenth = 10 * done // self.total
            if tenth == self._last_tenth:
                return
            self._last_tenth = tenth
            self.stream.write(text + "\n")
        self.stream.flush()


def _readout(scene: BagScene, stamp_ns: int) -> str:
    state = scene.states.get(stamp_ns)
    t_ms = stamp_ns * 1e-6
    if state is None:
        return f"t = {t_ms:8.3f} ms"
    return (f"t = {t_ms:8.3f} ms   wingbeat {state.wingbeats:7.3f}\n"
            f"u = {state.u_m_s:+.4f} m/s   w = {state.w_m_s:+.4f} m/s\n"
            f"q = {state.q_rad_s:+.3f} rad/s   \u03b8 = {np.degrees(state.theta_rad):+.3f}\u00b0")


def write_animation(scene: BagScene, stamps_ns: list[int], out: Path, fps: int, progress: ProgressBar | None = None,
                    title: str = "") -> int:
    """Render the frames at ``stamps_ns`` to ``out`` (.gif or .mp4, by its suffix); written to a
    temporary file beside it and renamed, so a failed render leaves nothing. The frame count."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import animation
    from matplotlib.collections import PolyCollection
    from matplotlib.patches import Ellipse

    frames: list[SceneFrame] = scene_frames(scene.tree, scene.shapes, scene.body_frame, scene.root, stamps_ns)
    x0, x1, z0, z1 = (v * MM for v in extent_m(frames))
    margin = 0.08 * max(x1 - x0, z1 - z0)
    fig, ax = plt.subplots(figsize=FIGURE_SIZE_IN, dpi=DPI)
    ax.set_xlim(x0 - margin, x1 + margin)
    ax.set_ylim(z0 - margin, z1 + margin)
    ax.set_aspect("equal")
    ax.set_xlabel(f"x in {scene.root} (mm, forward)")
    ax.set_ylabel(f"z in {scene.root} (mm, up)")
    ax.set_title(title or f"{Path(scene.path).name}: side view from the insect's right", fontsize=9)
    path = np.array([f.body_xz_m for f in frames]) * MM
    ax.plot(path[:, 0], path[:, 1], color="0.6", lw=0.8, ls="--", zorder=0)
    marker, = ax.plot([], [], "o", color="k", ms=2, zorder=50)
    text = ax.text(0.01, 0.99, "", transform=ax.transAxes, va="top", ha="left", family="monospace", fontsize=7)
    artists = {}
    for shape in frames[0].shapes:
        if shape.polygons is not None:
            artists[shape.key] = ax.add_collection(PolyCollection([], facecolors=[shape.rgba], edgecolors="none"))
        else:
            artists[shape.key] = ax.add_patch(Ellipse((0, 0), 0, 0, facecolor=shape.rgba, edgecolor="none"))
    fig.tight_layout()

    def draw(i: int):
        frame = frames[i]
        for rank, shape in enumerate(frame.shapes):     # far to near
            artist = artists[shape.key]
            artist.set_zorder(10 + rank)
            if shape.polygons is not None:
                artist.set_verts(shape.polygons * MM)
            else:
                centre, width, height, angle = shape.ellipse
                artist.set_center(tuple(centre * MM))
                artist.width, artist.height, artist.angle = width * MM, height * MM, angle
        marker.set_data([frame.body_xz_m[0] * MM], [frame.body_xz_m[1] * MM])
        text.set_text(_readout(scene, frame.stamp_ns))
        return [*artists.values(), marker, text]

    anim = animation.FuncAnimation(fig, draw, frames=len(frames), blit=False)
    suffix = out.suffix.lower()
    writer = animation.PillowWriter(fps=fps) if suffix == ".gif" else animation.FFMpegWriter(fps=fps)
    partial = out.with_name(f".{out.stem}.partial{suffix}")
    try:
        anim.save(str(partial), writer=writer, dpi=DPI,
                  progress_callback=(lambda k, n: progress.update(k + 1)) if progress is not None else None)
        os.replace(partial, out)
    finally:
        plt.close(fig)
        if partial.exists():
            partial.unlink()
    return len(frames)
