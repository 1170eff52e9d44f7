"""`insect-hover bench NAME`: benchmarks that print figures (never timed assertions in tests).

Each benchmark lives beside the code it measures; this module only dispatches:

=========== ============================================ ==========================================
name        what it measures                             module
=========== ============================================ ==========================================
analysis    trim + derivatives + eigen-analysis, 5 insects insect_sim.bench.analysis
dynamics    wingbeats per wall-second, per scheme        insect_sim.bench.dynamics
bus         lock-step steps per second on the bus        insect_sim.bench.bus
recorder    recorder throughput and lock-step overhead   insect_sim.bench.recorder
=========== ============================================ ==========================================
"""

from __future__ import annotations

import argparse
import importlib

BENCHMARKS: dict[str, tuple[str, str, str]] = {
    "analysis": ("insect_sim.bench.analysis", "bench_analysis",
                 "wall time of trim + derivatives + eigen-analysis for the five insects"),
    "dynamics": ("insect_sim.bench.dynamics", "bench_dynamics",
                 "wingbeats per wall-second: monolithic, coupled and a plain per-step loop"),
    "bus": ("insect_sim.bench.bus", "bench_bus",
            "lock-step steps per second of the node graph against the in-process coupled scheme"),
    "recorder": ("insect_sim.bench.recorder", "bench_recorder",
                 "recorder throughput against the raw mcap writer, and its lock-step overhead"),
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="benchmark", metavar="NAME", required=True)
    for name, (module_path, _func, help_text) in BENCHMARKS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        try:
            module = importlib.import_module(module_path)
        except ImportError as exc:
            p.set_defaults(_unavailable=f"{module_path}: {exc}")
            continue
        adder = getattr(module, "add_arguments", None)
        if adder is not None:
            adder(p)


def run(args: argparse.Namespace) -> int:
    unavailable = getattr(args, "_unavailable", None)
    if unavailable:
        print(f"insect-hover bench {args.benchmark}: unavailable ({unavailable})")
        return 1
    module_path, func, _ = BENCHMARKS[args.benchmark]
    return int(getattr(importlib.import_module(module_path), func)(args))
