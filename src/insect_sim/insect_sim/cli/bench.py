"""`insect-hover bench NAME`: benchmarks that print figures (never timed assertions in tests).

The benchmarks are listed in :data:`insect_sim.bench.BENCHMARKS`; this module only dispatches.
"""

from __future__ import annotations

import argparse
import importlib

from insect_sim.bench import BENCHMARKS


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
