"""`insect-hover bench dynamics`: wingbeats simulated per wall-second at 64 steps per wingbeat.

* coupled (in-process node functions): wing_angles -> aero_sample -> advance per step (what the
  node graph computes: the loads' geometry stage from the angles every step; no status or record);
* coupled, table loop: the same scheme with the phase table (inertial terms and the loads'
  geometry stage cached per half-step phase; ``stepper.simulate``, one trajectory);
* coupled, BATCHED: B independent trajectories advanced together (aggregate wingbeats/s);
* monolithic RK4: loads in the right-hand side (4 load evaluations per step; ``simulate`` with
  strategy "monolithic");
* plain loop: a per-step Python loop over the same physics with nothing precomputed (kinematics,
  frames, wing inertia and loads recomputed with numpy every stage), the baseline of the ratios.
Plus the cost of one blade-element call for one sample (32 strips): right_wing_loads (frames,
geometry and loads stages), wing_frames, the geometry stage with the frames given, the loads stage
from a cached geometry (one sample and one body state: the compiled loops of
insect_aero/loads_kernel.py, whose first call in the process, compile or cache load, is timed
apart before the rest), and one held-load RK4 step (``stepper.rk4_step``).  One core, wall time
(best of repeats); printed, and as JSON with --json.
"""
from __future__ import annotations

import argparse

import json
import sys
import time

import numpy as np

from insect_sim.cli.arguments import int_range, positive_float


def node_function_loop(system, y0, steps: int, strategy: str = "midpoint") -> np.ndarray:
    """The per-step arithmetic of the node graph in one process: wing_angles (kinematics node)
    -> aero_sample (aero node) -> advance (dynamics node); returns the final state."""
    from insect_aero.kinematics import wing_angles
    from insect_sim.dynamics.stepper import advance, aero_sample, kinematics_time_s
    y = np.asarray(y0, dtype=float)
    dt = system.dt_s
    for k in range(steps):
        angles = wing_angles(system.kinematics, kinematics_time_s(system, k, strategy))
        y = advance(system, y, aero_sample(system, angles, y, breakdown=False), k * dt, dt)
    return y


def _plain_loop(system, y0, steps):
    """The baseline: the coupled scheme written naively (everything recomputed each stage)."""
    from insect_sim.dynamics.body_wing import accelerations
    from insect_sim.dynamics.stepper import load_sample_time
    from insect_aero.blade_element import BodyMotion, both_wing_loads
    from insect_aero.kinematics import wing_angles
    from insect_aero.wing_frames import wing_frames
    y = np.array(y0, float)
    dt = system.dt_s

    def f(t, y, fx, fz, my):
        terms = system.terms_direct(np.array([t])).row(0)
        c, s = np.cos(y[3]), np.sin(y[3])
        ud, wd, qd = accelerations(terms, system.mass_total_kg, system.gravity_m_s2, y[0], y[1], y[2],
                                   c, s, fx, fz, my)
        return np.array([ud, wd, qd, y[2], y[0] * c + y[1] * s, -y[0] * s + y[1] * c])
    for k in range(steps):
        t = k * dt
        a = wing_angles(system.kinematics, np.array([load_sample_time(t, dt)]))
        tot = both_wing_loads(system.model, a, BodyMotion(y[0:1], y[1:2], y[2:3]),
                              wing_frames(a, system.kinematics.stroke_plane_angle_rad)).total
        fx, fz, my = tot.force_n[0, 0], tot.force_n[0, 2], tot.moment_nm[0, 1]
        k1 = f(t, y, fx, fz, my)
        k2 = f(t + dt / 2, y + dt / 2 * k1, fx, fz, my)
        k3 = f(t + dt / 2, y + dt / 2 * k2, fx, fz, my)
        k4 = f(t + dt, y + dt * k3, fx, fz, my)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return y


def _per_call_us(system, y0, number: int = 300, repeat: int = 5) -> dict[str, float]:
    import timeit
    from insect_aero.blade_element import (BodyMotion, body_motion_components, right_wing_load_array,
                                           right_wing_loads, wing_geometry)
    from insect_aero.kinematics import wing_angles
    from insect_sim.dynamics.stepper import rk4_step
    from insect_aero.wing_frames import wing_frames
    angles = wing_angles(system.kinematics, 0.37 * system.period_s)
    beta = system.model.stroke_plane_angle_rad
    frames = wing_frames(angles, beta)
    body = BodyMotion(y0[0:1], y0[1:2], y0[2:3])
    geom = system.aero_geometry(3)
    motion = body_motion_components(body)
    held = (1e-5, -1e-4, 1e-9)
    cases = {
        "right_wing_loads (frames + geometry + loads)": lambda: right_wing_loads(system.model, angles, body),
        "wing_frames (insect_aero.wing_frames)": lambda: wing_frames(angles, beta),
        "geometry stage (frames given)": lambda: wing_geometry(system.model, angles, frames),
        "loads stage (cached geometry)": lambda: right_wing_load_array(system.model, geom, motion),
        "held-load RK4 step (inertia + gravity)": lambda: rk4_step(system, 0.0, y0, system.dt_s, held),
    }
    return {name: min(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e6
            for name, fn in cases.items()}


def _kernel_first_call(system, y0) -> dict:
    """The first call of the compiled one-sample loads (insect_aero/loads_kernel.py) in this
    process, timed before the measurements: numba compiles it, or loads the machine code cached
    beside the module by an earlier process."""
    from insect_aero import loads_kernel
    from insect_aero.blade_element import BodyMotion, body_motion_components, right_wing_load_array, wing_geometry
    from insect_aero.kinematics import wing_angles
    if loads_kernel.one_sample_loads is None:
        return {"compiled": False, "first_call_s": None, "source": "numba not installed: numpy form"}
    import numba
    motion = body_motion_components(BodyMotion(y0[0:1], y0[1:2], y0[2:3]))
    # a geometry of its own: the system's phase table is built inside the timed table loop
    geometry = wing_geometry(system.model, wing_angles(system.kinematics, 0.0))
    started = time.perf_counter()
    right_wing_load_array(system.model, geometry, motion)
    first = time.perf_counter() - started
    stats = loads_kernel.one_sample_loads.stats
    source = "loaded from the cache" if stats.cache_hits else "compiled (now cached)" if stats.cache_misses else "already loaded"
    return {"compiled": True, "first_call_s": first, "source": f"numba {numba.__version__}, {source}"}


def bench_dynamics(args: argparse.Namespace) -> int:
    from insect_aero.insects import load_insect
    from insect_stability.trim import solve_trim
    from insect_sim.dynamics.body_wing import make_system
    from insect_sim.dynamics.stepper import simulate
    insect = load_insect(getattr(args, "insect", None) or "hoverfly")
    wb = float(getattr(args, "wingbeats", None) or 10.0)
    batch = int(getattr(args, "batch", None) or 64)
    trim = solve_trim(insect).require()
    system = make_system(insect, trim.kinematics, 64)
    y0 = np.zeros(6)
    y0[0] = 0.001 * system.scales.velocity_m_s
    steps = int(wb * 64)
    kernel = _kernel_first_call(system, y0)

    def timed(label, fn, wingbeats_done):
        print(f"bench dynamics: {label} ...", file=sys.stderr)
        t0, cpu0 = time.perf_counter(), time.process_time()
        fn()
        el, cpu = time.perf_counter() - t0, time.process_time() - cpu0
        # the CPU time of this process beside the wall time: on a shared machine the wall
        # figure also counts the time other processes had the core
        return {"label": label, "wingbeats": wingbeats_done, "seconds": el, "wingbeats_per_s": wingbeats_done / el,
                "cpu_seconds": cpu, "wingbeats_per_cpu_s": wingbeats_done / cpu}

    rows = [
        timed("plain per-step loop (baseline)", lambda: _plain_loop(system, y0, steps), wb),
        timed("coupled, node functions", lambda: node_function_loop(system, y0, steps), wb),
        timed("coupled, table loop (B=1)", lambda: simulate(system, y0, steps=steps), wb),
        timed(f"coupled, BATCHED B={batch} (aggregate)",
              lambda: simulate(system, np.repeat(y0[:, None], batch, 1), steps=steps), wb * batch),
        timed("monolithic RK4 (B=1)", lambda: simulate(system, y0, steps=steps, strategy="monolithic"), wb),
    ]
    calls = _per_call_us(system, y0)
    base = rows[0]["wingbeats_per_s"]
    for r in rows:
        r["ratio_to_plain"] = r["wingbeats_per_s"] / base
    if getattr(args, "json", False):
        json.dump({"insect": insect.name, "steps_per_wingbeat": 64, "rows": rows, "per_call_us": calls,
                   "loads_kernel": kernel},
                  sys.stdout, indent=2)
        print()
    else:
        print(f"{insect.name}, 64 steps/wingbeat, {wb:g} wingbeats per measurement, one core")
        print(f"{'scheme':<40}{'wingbeats/s':>12}{'x plain':>9}{'per CPU s':>11}")
        for r in rows:
            print(f"{r['label']:<40}{r['wingbeats_per_s']:>12.1f}{r['ratio_to_plain']:>9.2f}"
                  f"{r['wingbeats_per_cpu_s']:>11.1f}")
        if kernel["compiled"]:
            print(f"compiled one-sample loads: first call {kernel['first_call_s']:.2f} s ({kernel['source']}; "
                  "not in the figures)")
        else:
            print(f"one-sample loads: {kernel['source']}")
        print("per call, one sample (us):")
        for name, us in calls.items():
            print(f"  {name:<46}{us:>8.1f}")
    return 0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--insect", default="hoverfly")
    parser.add_argument("--wingbeats", type=positive_float, default=10.0)
    parser.add_argument("--batch", type=int_range(1), default=64)
    parser.add_argument("--json", action="store_true")


def main(argv: list[str] | None = None) -> int:
    from insect_sim.bench import bench_main
    return bench_main("dynamics", argv)


if __name__ == "__main__":
    sys.exit(main())
