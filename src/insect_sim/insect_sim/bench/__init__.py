"""Benchmarks that print figures (`insect-hover bench NAME`; never timed assertions in tests).

Each benchmark module lives here and is listed once in :data:`BENCHMARKS`.
"""

#: name -> (module, function taking the parsed arguments, one-line help)
BENCHMARKS: dict[str, tuple[str, str, str]] = {
    "analysis": ("insect_sim.bench.analysis", "bench_analysis",
                 "wall time of trim + derivatives + eigen-analysis for the five insects"),
    "dynamics": ("insect_sim.bench.dynamics", "bench_dynamics",
                 "wingbeats per wall-second: monolithic, coupled and a plain per-step loop"),
    "bus": ("insect_sim.bench.bus", "bench_bus",
            "lock-step steps per second of the node graph against the in-process coupled scheme"),
    "recorder": ("insect_sim.bench.recorder", "bench_recorder",
                 "recorder throughput against the raw mcap writer, and its lock-step overhead"),
    "sweep": ("insect_sim.bench.sweep", "bench_sweep",
              "sweep points per second on 1 and 2 Dask workers and the scaling efficiency"),
}


def bench_main(name: str, argv: list[str] | None = None) -> int:
    """``python3 -m insect_sim.bench.NAME``: the benchmark's own parser (its module's
    ``add_arguments``), then its function of :data:`BENCHMARKS`."""
    import argparse
    import importlib

    module_path, func, _help = BENCHMARKS[name]
    module = importlib.import_module(module_path)
    parser = argparse.ArgumentParser(prog=f"python3 -m {module_path}", description=module.__doc__.split("\n\n")[0])
    module.add_arguments(parser)
    return int(getattr(module, func)(parser.parse_args(argv)))
