"""Benchmark of the Dask sweep (figures printed, never asserted in tests).

``bench_sweep``: points per second of the same sweep (the hoverfly over a range of wingbeat
frequencies; ``--identify`` adds the wingbeat-resolved identification to each point) run in this
process without Dask, then on a LocalCluster of 1 and of 2 worker processes, and the scaling
efficiency (points/s on 2 workers) / (2 x points/s on 1 worker); the aim is >= 0.8 on 2 cores.
Each cluster first runs a warm-up point per worker (imports), which is not timed; the cluster
start-up is printed apart. The timed sweeps alternate between the clusters, ``--repeat`` times,
and the best of each is reported with all of them beside it, and with ``cpu_share``, the workers'
CPU time over (workers x wall time) in that run: below 1, the workers waited for a core. The
load average before and after is printed: other processes on the machine take cores from the
workers and move the efficiency either way (on a loaded machine more worker processes also get a
larger share of the cores, so an efficiency above 1 is possible there).
Registered as ``insect-hover bench sweep``; also ``python3 -m insect_sim.bench.sweep``.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import time

from insect_stability.sweep import load_base, make_grid, parse_vary, variable_fields

TARGET_EFFICIENCY = 0.8
WORKER_COUNTS = (1, 2)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--points", type=int, default=24, help="points per timed sweep (default 24)")
    parser.add_argument("--repeat", type=int, default=3,
                        help="timed sweeps per worker count, alternating; the best is reported "
                             "(default 3)")
    parser.add_argument("--identify", action="store_true",
                        help="add the identification to each point (about 1-2 s of work a point)")


def _grid(count: int, offset_hz: float = 0.0):
    base = load_base("hoverfly")
    vary = parse_vary(f"wingbeat_frequency_hz={140.0 + offset_hz}:{180.0 + offset_hz}:{count}",
                      variable_fields(base))
    return base, make_grid([vary])


def _timed_clusters(base, points, warm, identify: bool, repeat: int) -> dict:
    """{workers: (start-up s, [wall s of each repeat], failed points, CPU share of the best
    run)}: one LocalCluster per
    worker count, all open at once, the timed sweeps alternating between them so that a burst
    of load from other processes falls on both."""
    from insect_sim.sweep.runner import run_sweep, sweep_client
    with contextlib.ExitStack() as stack:
        clients, startup = {}, {}
        for n in WORKER_COUNTS:
            t0 = time.perf_counter()
            client, _ = stack.enter_context(sweep_client(workers=n))
            client.wait_for_workers(n)
            startup[n] = time.perf_counter() - t0
            run_sweep(client, base, warm[:n], identify)
            clients[n] = client
        walls = {n: [] for n in WORKER_COUNTS}
        shares = {n: [] for n in WORKER_COUNTS}
        failed = {}
        for _ in range(repeat):
            for n, client in clients.items():
                t1 = time.perf_counter()
                outcomes, _ = run_sweep(client, base, points, identify)
                wall = time.perf_counter() - t1
                walls[n].append(wall)
                # the share of its n cores the sweep got: the workers' CPU time over n x wall
                cpu = sum(o.result["cpu_s"] for o in outcomes if o.ok)
                shares[n].append(cpu / (n * wall))
                failed[n] = sum(not o.ok for o in outcomes)
    return {n: (startup[n], walls[n], failed[n], shares[n][walls[n].index(min(walls[n]))])
            for n in WORKER_COUNTS}


def bench_sweep(args: argparse.Namespace | None = None) -> int:
    from insect_sim.sweep.task import run_point
    count = int(getattr(args, "points", 24) or 24)
    repeat = int(getattr(args, "repeat", 3) or 3)
    identify = bool(getattr(args, "identify", False))
    if count < 2 or repeat < 1:
        print("bench sweep: --points must be at least 2 and --repeat at least 1", file=sys.stderr)
        return 2
    base, points = _grid(count)
    _, warm = _grid(max(WORKER_COUNTS), offset_hz=1.0)   # other points: nothing cached
    load_before = os.getloadavg()
    run_point(warm[0], base, identify)                   # warm this process too
    serial = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for p in points:
            try:
                run_point(p, base, identify)
            except RuntimeError:
                pass
        serial.append(time.perf_counter() - t0)
    results = _timed_clusters(base, points, warm, identify, repeat)
    load_after = os.getloadavg()

    kind = "trim + derivatives + eigenmodes" + (" + identification" if identify else "")
    print(f"sweep benchmark: {count} hoverfly points ({kind}); best of {repeat} "
          f"(all wall times in parentheses)")
    print(f"{'run':>22}  {'start-up_s':>10}  {'wall_s':>8}  {'points/s':>9}  {'speed-up':>8}  "
          f"{'efficiency':>10}  {'cpu_share':>9}  {'failed':>6}  runs_s")
    print(f"{'in-process, no Dask':>22}  {'':>10}  {min(serial):8.2f}  {count / min(serial):9.2f}  "
          f"{'':>8}  {'':>10}  {'':>9}  {'':>6}  ({', '.join(f'{w:.2f}' for w in serial)})")
    one = count / min(results[1][1])
    for n in WORKER_COUNTS:
        startup, walls, failed, share = results[n]
        rate = count / min(walls)
        print(f"{f'LocalCluster {n} worker' + ('s' if n > 1 else ''):>22}  {startup:10.2f}  "
              f"{min(walls):8.2f}  {rate:9.2f}  {rate / one:8.2f}  {rate / (n * one):10.2f}  "
              f"{share:9.2f}  {failed:6d}  ({', '.join(f'{w:.2f}' for w in walls)})")
    efficiency = (count / min(results[2][1])) / (2 * one)
    verdict = "meets" if efficiency >= TARGET_EFFICIENCY else "BELOW"
    print(f"scaling efficiency on 2 workers: {efficiency:.2f} ({verdict} the {TARGET_EFFICIENCY} aim); "
          f"cores available: {len(os.sched_getaffinity(0))}; load average before "
          f"{load_before[0]:.2f}, after {load_after[0]:.2f} (other processes share the cores)")
    return 0


run = bench_sweep


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="insect-hover bench sweep", description=__doc__.split("\n\n")[0])
    add_arguments(parser)
    return bench_sweep(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
