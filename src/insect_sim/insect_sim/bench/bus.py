"""`insect-hover bench bus`: lock-step steps per wall-second of the node graph on the bus, side by
side with the in-process coupled scheme at the same step count, and the real-time factor
(simulated seconds per wall second), for the hoverfly and the hawkmoth.

The bus figure is timed between the first and the last stroboscopic state (once per wingbeat)
seen by a watcher node in this process (:mod:`insect_sim.bench.clock_watch`; so node start-up,
trim and periodic-orbit solving are not counted). The
transport limit (:mod:`insect_sim.bench.round_trip`) is measured after each run, in the same
invocation, so the fraction of it compares figures taken under the same machine load.
"""

from __future__ import annotations

import argparse

import sys
import time

from insect_sim.bench.clock_watch import ClockWatch, with_extra_clock_subscriber
from insect_sim.cli.arguments import STEPS_PER_WINGBEAT, int_range


def bus_steps_per_s(insect: str, steps_per_wingbeat: int, wingbeats: int) -> tuple[float, float]:
    """(steps per wall second, wall seconds) of a lock-step bus run (kinematics, aero, dynamics)."""
    from insect_sim.graph.launcher import Launcher, hover_graph
    steps = wingbeats * steps_per_wingbeat
    watch = ClockWatch().start()
    specs = with_extra_clock_subscriber(hover_graph(insect, steps_per_wingbeat, steps, [], estimator=False))
    try:
        result = Launcher(specs, echo=lambda line: None).run(timeout_s=600)
    finally:
        watch.stop()
    if result.exit_code != 0:
        raise RuntimeError(f"bus run failed: {result.message}")
    if watch.steps < steps_per_wingbeat:
        raise RuntimeError(f"the run completed but this process's watcher saw {watch.count} stroboscopic "
                           f"states of {wingbeats + 1}, so it cannot be timed")
    return watch.steps / watch.seconds, watch.seconds


def in_process_steps_per_s(insect: str, steps_per_wingbeat: int, wingbeats: int) -> float:
    from insect_aero.insects import load_insect
    from insect_stability.trim import solve_trim

    from insect_sim.bench.dynamics import node_function_loop
    from insect_sim.dynamics.body_wing import make_system
    from insect_sim.dynamics.orbit import find_periodic_orbit
    ins = load_insect(insect)
    system = make_system(ins, solve_trim(ins).kinematics, steps_per_wingbeat)
    y0 = find_periodic_orbit(system, scheme="coupled").samples[0]
    started = time.perf_counter()
    node_function_loop(system, y0, wingbeats * steps_per_wingbeat)
    return wingbeats * steps_per_wingbeat / (time.perf_counter() - started)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--insects", nargs="+", default=["hoverfly", "hawkmoth"])
    parser.add_argument("--steps-per-wingbeat", type=STEPS_PER_WINGBEAT, default=64)
    parser.add_argument("--wingbeats", type=int_range(1), default=40)


def bench_bus(args: argparse.Namespace) -> int:
    from insect_aero.insects import load_insect
    for insect in args.insects:      # every insect checked before a node starts
        load_insect(insect)
    spw, wb = args.steps_per_wingbeat, args.wingbeats
    print(f"bus benchmark: {wb} wingbeats at {spw} steps/wingbeat; kinematics, aero and dynamics "
          "nodes in separate processes (Fast DDS, localhost)")
    from insect_sim.bench.round_trip import round_trip_s
    print(f"{'insect':>10} {'bus steps/s':>12} {'in-process steps/s':>19} {'bus/in-process':>15} "
          f"{'real-time factor (bus)':>23} {'round trip ms':>14} {'of the transport limit':>23}")
    for insect in args.insects:
        bus, _wall = bus_steps_per_s(insect, spw, wb)
        local = in_process_steps_per_s(insect, spw, wb)
        # the transport limit, measured beside the run: a step needs at least one round trip
        rt_s = round_trip_s()
        n_hz = load_insect(insect).wingbeat_frequency_hz
        rtf = bus / (spw * n_hz)              # simulated seconds per wall second
        print(f"{insect:>10} {bus:12.0f} {local:19.0f} {bus / local:15.2f} {rtf:23.4f} {rt_s * 1e3:14.3f} "
              f"{bus * rt_s:23.2f}", flush=True)
    print("aim: at least 2000 lock-step steps/s on the bus; the transport limit is 1 / round trip "
          "(one small message there and back between two rclpy processes, lock-step QoS)")
    return 0


def main(argv: list[str] | None = None) -> int:
    from insect_sim.bench import bench_main
    return bench_main("bus", argv)


if __name__ == "__main__":
    sys.exit(main())
