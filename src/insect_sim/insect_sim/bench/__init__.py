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
