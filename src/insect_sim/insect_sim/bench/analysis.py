"""Benchmarks of the analysis library (figures printed, never asserted in tests).

``bench_analysis``: wall time of trim (§3.1), derivatives (§2.6) and eigen-analysis with the
approximate roots (Eq. 28, §3.4) for each of the five insects, and the total (target < 2 s on
one core). Registered as ``insect-hover bench analysis``; also ``python3 -m
insect_sim.bench.analysis [--repeat N] [--inflow none|uniform[:K]|local[:K[:N]]]``.
"""

from __future__ import annotations

import argparse
import sys
import time

from insect_aero.inflow import NO_INFLOW, InflowModel, inflow_from_spec
from insect_aero.insects import BUILTIN_INSECTS, load_insect
from insect_aero.nondim import reference_scales

from insect_stability.approx_roots import approximate_roots
from insect_stability.derivatives import compute_derivatives
from insect_stability.linear_model import analyse_derivatives
from insect_stability.trim import TrimError, solve_trim

TARGET_TOTAL_S = 2.0


def _at_least_one(text: str) -> int:
    """argparse type: an integer >= 1 (this pure library does not import the CLI's helpers)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--repeat", type=_at_least_one, default=1,
                        help="run the whole set N times and report the fastest (default 1)")
    parser.add_argument("--inflow", default="none", metavar="MODEL",
                        help="induced-velocity model of trim and derivatives: none (default), uniform[:K], local[:K[:N]]")


def _once(name: str, inflow: InflowModel = NO_INFLOW) -> tuple[float, float, float]:
    insect = load_insect(name)
    scales = reference_scales(insect)
    t0 = time.perf_counter()
    trim = solve_trim(insect, inflow=inflow).require()
    t1 = time.perf_counter()
    derivatives = compute_derivatives(insect, trim).derivatives
    t2 = time.perf_counter()
    analyse_derivatives(derivatives, scales)
    approximate_roots(derivatives, scales)
    t3 = time.perf_counter()
    return t1 - t0, t2 - t1, t3 - t2


def bench_analysis(args: argparse.Namespace | None = None) -> int:
    repeat = max(1, int(getattr(args, "repeat", 1) or 1))
    try:
        inflow = inflow_from_spec(getattr(args, "inflow", "none") or "none")
    except ValueError as error:
        print(f"bench analysis: error: --inflow: {error}", file=sys.stderr)
        return 2
    best: dict[str, tuple[float, float, float]] = {}
    for _ in range(repeat):
        for name in BUILTIN_INSECTS:
            try:
                t = _once(name, inflow)
            except TrimError as error:
                print(f"bench analysis: {name}: {error}", file=sys.stderr)
                return 1
            if name not in best or sum(t) < sum(best[name]):
                best[name] = t
    print(f"analysis benchmark (wall time, best of {repeat}; trim + derivatives + eigen-analysis; "
          f"inflow {inflow.label})")
    print(f"{'insect':>10}  {'trim_s':>8}  {'deriv_s':>8}  {'eigen_s':>8}  {'total_s':>8}")
    total = 0.0
    for name in BUILTIN_INSECTS:
        tr, de, ei = best[name]
        total += tr + de + ei
        print(f"{name:>10}  {tr:8.3f}  {de:8.3f}  {ei:8.4f}  {tr + de + ei:8.3f}")
    verdict = "within" if total < TARGET_TOTAL_S else "ABOVE"
    print(f"{'total':>10}  {'':>8}  {'':>8}  {'':>8}  {total:8.3f}   ({verdict} the {TARGET_TOTAL_S:.0f} s target)")
    return 0


run = bench_analysis


def main(argv: list[str] | None = None) -> int:
    from insect_sim.bench import bench_main
    return bench_main("analysis", argv)


if __name__ == "__main__":
    sys.exit(main())
