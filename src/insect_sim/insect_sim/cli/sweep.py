"""`insect-hover sweep`: how the hover stability changes with the insect's parameters, on Dask.

    insect-hover sweep --insect NAME|FILE --vary FIELD=LO:HI:N [--vary ...] [--identify]
                       [--scheduler ADDRESS | --workers N] --out DIR [--force]

Each grid point (the Cartesian product of the ``--vary`` ranges) is the insect with those fields
set, validated as a file is; a task on dask.distributed runs its trim, derivatives and eigenmodes
and, with ``--identify``, the wingbeat-resolved identification of A and the rigid-body
difference (then the five built-in insects are run too, as references). Tasks run on a new
LocalCluster (``--workers`` processes, default one per core) or on the cluster of
``--scheduler``. A point that fails is reported on stderr with its key and reason; the others go
on. DIR receives sweep.csv (one row per point), sweep.json (the rows with the modes and the
identification detail), stability_map.png and, with ``--identify``, rigid_body.png.

Exit status: 0 every point done; 1 some points failed (reported, the files written);
2 bad input (one line on stderr, nothing written). docs/sweeps.md has the details.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import time
from pathlib import Path

from insect_aero.insects import BUILTIN_INSECTS, InsectParameterError

from insect_sim.cli.arguments import UsageError, check_output_dir, int_range

PROG = "insect-hover sweep"
STABILITY_MAP = "stability_map.png"
RIGID_BODY_PLOT = "rigid_body.png"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--insect", required=True, metavar="NAME|FILE",
                        help=f"the base insect: {', '.join(BUILTIN_INSECTS)} or a YAML parameter file")
    parser.add_argument("--vary", action="append", required=True, metavar="FIELD=LO:HI:N",
                        help="N values of FIELD from LO to HI inclusive (repeatable: the grid is the "
                             "product); FIELD is a field of the insect file or isometric_scale")
    parser.add_argument("--identify", action="store_true",
                        help="also identify A from wingbeat-resolved responses at each point and "
                             "report the rigid-body difference (about 1-2 s of work per point)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="address of a running dask scheduler (e.g. tcp://host:8786) whose "
                            "workers have this project installed")
    where.add_argument("--workers", type=int_range(1), metavar="N",
                       help="worker processes of the local cluster (default: one per core)")
    parser.add_argument("--out", required=True, metavar="DIR", help="directory for the results (new)")
    parser.add_argument("--force", action="store_true", help="write into DIR even if it exists")


def _fail(message: str) -> int:
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return 2


def _check_out(out: Path, force: bool) -> str | None:
    """Why ``--out`` cannot be used, or None: it is a new directory (or, with ``force``, an
    existing one) in a directory that exists and can be written."""
    if out.exists() and not out.is_dir():
        return f"--out {out}: exists and is not a directory"
    if out.exists() and not force:
        return f"--out {out}: exists (use --force to replace it)"
    parent = out.absolute().parent
    if not parent.is_dir():
        return f"--out {out}: directory {parent} does not exist"
    try:
        check_output_dir(out, "--out", force=True)      # writable (a real write, as root too)
    except UsageError as error:
        return str(error)
    return None


class Progress:
    """A progress bar on stderr (redrawn in place on a terminal; elsewhere one line per tenth),
    with messages printed above it."""

    WIDTH = 30

    def __init__(self, total: int, stream=sys.stderr):
        self.total = total
        self.stream = stream
        self.tty = stream.isatty()
        self.t0 = time.perf_counter()
        self.done = self.failed = 0
        self._shown_tenth = 0

    def _line(self) -> str:
        filled = self.WIDTH * self.done // max(self.total, 1)
        rate = self.done / max(time.perf_counter() - self.t0, 1e-9)
        return (f"[{'#' * filled}{'.' * (self.WIDTH - filled)}] {self.done}/{self.total} tasks, "
                f"{self.failed} failed, {rate:.2f}/s")

    def message(self, text: str) -> None:
        """A line above the bar (the next :meth:`update` draws the bar again)."""
        if self.tty:
            self.stream.write("\r\033[K")
        self.stream.write(text + "\n")

    def update(self, done: int, failed: int) -> None:
        self.done, self.failed = done, failed
        if self.tty:
            self.stream.write("\r\033[K" + self._line())
        else:
            tenth = 10 * done // max(self.total, 1)
            if tenth > self._shown_tenth:
                self._shown_tenth = tenth
                self.stream.write(f"{PROG}: {self._line()}\n")
        self.stream.flush()

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


def _document(base, varies, identify, cluster, wall_s, columns, outcomes, rows, ref_outcomes,
              ref_rows) -> dict:
    def entries(outs, table):
        return [dict(row, eigen=(o.result or {}).get("eigen"),
                     identification=(o.result or {}).get("identification"),
                     compute_s=(o.result or {}).get("compute_s")) for o, row in zip(outs, table)]
    return {
        "insect": base.params.name, "origin": base.origin, "identify": identify,
        "vary": [{"field": v.field, "low": v.low, "high": v.high, "count": v.count,
                  "values": list(v.values)} for v in varies],
        "cluster": cluster, "wall_s": wall_s, "points_total": len(rows),
        "points_failed": sum(not r["ok"] for r in rows), "columns": columns,
        "points": entries(outcomes, rows), "references": entries(ref_outcomes, ref_rows),
    }


def _rows(outcomes) -> list[dict]:
    from insect_stability.sweep import failed_row
    return [o.result["row"] if o.ok else failed_row(o.point, o.error) for o in outcomes]


def write_plots(out: Path, base, varies, rows, ref_rows, identify) -> list[Path]:
    """The stability map (over the first two varied fields; further fields at their first
    value) and, with the identification, the rigid-body plot."""
    from insect_stability.reporting.sweep_plots import plot_rigid_body, plot_stability_map
    fields = [v.field for v in varies[:2]]
    fixed = {v.field: v.values[0] for v in varies[2:]}
    shown = [r for r in rows if all(r[f] == value for f, value in fixed.items())]
    title = f"{base.params.name}" + "".join(f", {f}={v:g}" for f, v in fixed.items())
    paths = [plot_stability_map(shown, fields, out / STABILITY_MAP, title=title)]
    if identify:
        paths.append(plot_rigid_body(rows, ref_rows, out / RIGID_BODY_PLOT,
                                     colour_field=varies[0].field,
                                     title=f"rigid-body difference: {base.params.name} sweep and "
                                           "the built-in insects"))
    return paths


def _execute(args, base, points, references):
    """Run the tasks: (point outcomes, reference outcomes, cluster description, wall time), or
    the exit status of a scheduler that cannot be reached."""
    from insect_sim.sweep.runner import run_sweep, sweep_client
    with contextlib.ExitStack() as stack:
        try:
            client, cluster = stack.enter_context(sweep_client(args.scheduler, args.workers))
        except (OSError, TimeoutError) as error:
            return _fail(f"--scheduler {args.scheduler}: cannot connect: {error}")
        print(f"{PROG}: {len(points)} points of {base.params.name}"
              + (f" + {len(references)} reference insects" if references else "")
              + f" on a {cluster}", file=sys.stderr)
        progress = stack.enter_context(Progress(len(points) + len(references)))
        failed = 0

        def on_done(outcome, done, _total):
            nonlocal failed
            if not outcome.ok:
                failed += 1
                progress.message(f"{PROG}: point failed: {outcome.error}")
            progress.update(done, failed)

        t0 = time.perf_counter()
        outcomes, ref_outcomes = run_sweep(client, base, points, args.identify, references, on_done)
        return outcomes, ref_outcomes, cluster, time.perf_counter() - t0


def run(args: argparse.Namespace) -> int:
    from insect_stability.sweep import (SweepError, load_base, make_grid, parse_vary,
                                        result_columns, variable_fields)
    out = Path(args.out)
    problem = _check_out(out, args.force)
    if problem:
        return _fail(problem)
    try:
        base = load_base(args.insect)
    except InsectParameterError as error:
        return _fail(f"--insect: {error}")
    try:
        fields = variable_fields(base)
        varies = [parse_vary(text, fields) for text in args.vary]
        points = make_grid(varies)
    except SweepError as error:
        return _fail(str(error))

    from insect_sim.sweep.results import JSON_NAME, TABLE_NAME, write_json, write_table
    from insect_sim.sweep.task import IDENTIFY_COLUMNS
    references = tuple(BUILTIN_INSECTS) if args.identify else ()
    created = not out.exists()
    try:
        out.mkdir(exist_ok=True)
    except OSError as error:
        return _fail(f"--out {out}: cannot create: {error.strerror}")

    def discard() -> None:
        # nothing left behind by a run that did not get as far as writing
        if created and out.is_dir() and not any(out.iterdir()):
            out.rmdir()
    try:
        ran = _execute(args, base, points, references)
    except BaseException:
        discard()
        raise
    if isinstance(ran, int):
        discard()
        return ran
    outcomes, ref_outcomes, cluster, wall_s = ran

    columns = result_columns(varies, IDENTIFY_COLUMNS if args.identify else ())
    rows, ref_rows = _rows(outcomes), _rows(ref_outcomes)
    written = [write_table(out / TABLE_NAME, rows, columns),
               write_json(out / JSON_NAME, _document(base, varies, args.identify, cluster, wall_s,
                                                     columns, outcomes, rows, ref_outcomes,
                                                     ref_rows))]
    written += write_plots(out, base, varies, rows, ref_rows, args.identify)
    failed = sum(not r["ok"] for r in rows)
    ref_failed = sum(not r["ok"] for r in ref_rows)
    tasks = len(rows) + len(ref_rows)
    print(f"{len(rows)} points: {len(rows) - failed} done, {failed} failed"
          + (f"; reference insects: {len(ref_rows) - ref_failed} done, {ref_failed} failed"
             if ref_rows else "")
          + f"; {tasks} tasks in {wall_s:.1f} s ({tasks / wall_s:.2f}/s) on a {cluster}")
    for path in written:
        print(f"wrote {path}")
    return 1 if failed or ref_failed else 0


def main(argv: list[str] | None = None) -> int:
    from insect_sim.cli.main import run_module
    return run_module(sys.modules[__name__], argv)


if __name__ == "__main__":
    sys.exit(main())
