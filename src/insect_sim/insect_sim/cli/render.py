"""`insect-hover render BAG --out hover.gif|hover.mp4`: the insect of a recorded run, side view.

    insect-hover render RUN.mcap --out hover.gif [--force] [--start-wingbeat S] [--wingbeats N]
                        [--fps F] [--state-topic T]

Draws what the bag holds (no bus, no insect file): the visualizer node's body and wing markers
(visualization_msgs/MarkerArray) placed by the recorded frame tree (/tf, /tf_static) at each
body pose of the wingbeats S .. S+N, seen from the insect's right (x forward, z up in ``odom``),
with the path of the body and a readout of u, w, q, θ from the body states. GIF with pillow
(always available); MP4 with ffmpeg, where it is installed. A progress bar goes to stderr.
Exit codes: 0 written; 2 bad input (missing or corrupt bag, a bag without markers, frame tree or
body states, an output that exists without --force, an extension other than .gif/.mp4, .mp4
without ffmpeg, a window outside the bag) -- then nothing is written.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from insect_sim.cli.arguments import UsageError, check_output_file, int_range, positive_float

PROG = "insect-hover render"
FORMATS = (".gif", ".mp4")
DEFAULT_WINGBEATS = 2.0
DEFAULT_FPS = 12


def non_negative_float(text: str) -> float:
    from insect_sim.cli.arguments import finite_float
    value = finite_float(text)
    if value < 0.0:
        raise argparse.ArgumentTypeError(f"must be at least 0, got {text!r}")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", metavar="RUN.mcap", help="a bag recorded from the node graph (insect-hover launch --record)")
    parser.add_argument("--out", required=True, metavar="FILE.gif|FILE.mp4",
                        help="the animation to write (.gif: pillow; .mp4: needs ffmpeg)")
    parser.add_argument("--force", action="store_true", help="replace --out if it exists")
    parser.add_argument("--start-wingbeat", type=non_negative_float, default=0.0, metavar="S",
                        help="first wingbeat drawn (default 0)")
    parser.add_argument("--wingbeats", type=positive_float, default=DEFAULT_WINGBEATS, metavar="N",
                        help=f"wingbeats drawn (default {DEFAULT_WINGBEATS:g})")
    parser.add_argument("--fps", type=int_range(1, 60), default=DEFAULT_FPS,
                        help=f"frames per second of the animation, 1-60 (default {DEFAULT_FPS})")
    parser.add_argument("--state-topic", default=None, metavar="TOPIC",
                        help="the insect_msgs/BodyState topic (default: the bag's only one)")


def check_output(out: str, force: bool) -> Path:
    """The output path: a known extension, the tool for it installed, writable, not there
    unless ``force``. Raises UsageError."""
    path = Path(out)
    if path.suffix.lower() not in FORMATS:
        raise UsageError(f"--out {path}: the extension must be .gif or .mp4, not {path.suffix or '(none)'!r}")
    if path.suffix.lower() == ".mp4":
        from insect_sim.render.animate import ffmpeg_available
        if not ffmpeg_available():
            raise UsageError(f"--out {path}: .mp4 needs ffmpeg, which is not installed; write a .gif instead")
    return check_output_file(path, "--out", force=force)


def render(bag: str, out: Path, start_wingbeat: float = 0.0, wingbeats: float = DEFAULT_WINGBEATS,
           fps: int = DEFAULT_FPS, state_topic: str | None = None, progress: bool = True) -> int:
    """Render ``bag`` to ``out`` (checked by :func:`check_output`); the number of frames."""
    from insect_sim.render.animate import ProgressBar, write_animation
    from insect_sim.render.bag_scene import read_scene, window_stamps
    scene = read_scene(bag, state_topic)
    stamps = window_stamps(scene, start_wingbeat, wingbeats)
    return write_animation(scene, stamps, out, fps, ProgressBar(len(stamps)) if progress else None)


def report_animation(bag, out_dir: Path) -> Path:
    """The demo report's animation, ``out_dir/hover.gif``: the first two wingbeats of the bag
    (replaced if it exists: the demo's folder is its own)."""
    path = Path(out_dir) / "hover.gif"
    render(bag, path)
    return path


def run(args: argparse.Namespace) -> int:
    out = check_output(args.out, args.force)
    frames = render(args.bag, out, args.start_wingbeat, args.wingbeats, args.fps, args.state_topic)
    print(f"render: wrote {out} ({frames} frames, {out.stat().st_size / 1e3:.0f} kB)")
    return 0


def main(argv: list[str] | None = None) -> int:
    from insect_sim.cli.main import run_module
    return run_module(sys.modules[__name__], argv)


if __name__ == "__main__":
    sys.exit(main())
