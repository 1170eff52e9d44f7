"""`insect-hover control`: controllability and feedback design of the hovering insect with the
control inputs of Sun & Wang (2007) (dPhi, dphibar, dalpha1, dalpha2): B, PBH test per mode and
per input set, the comparison with Sun & Wang's conclusions, the continuous designs (their
structure, or LQR) with closed-loop modes and margins, and the loop sampled once per wingbeat
with the sensory delay in the model (discrete LQR), with the delays it tolerates.

    insect-hover control --insect NAME|all|PATH.yaml [--design paper|lqr]
                         [--delay-wingbeats D] [--input-weight-scale S]
                         [--plant wingbeat|cycle_average] [--steps-per-wingbeat N] [--json]

The sampled loop's design plant (docs/control.md §5): ``wingbeat`` (default, as the flight
controller node) the linearised once-per-wingbeat map of the wingbeat-resolved simulation at
``--steps-per-wingbeat`` (the graph's default 64; blade-element loads, no inflow, the default
load mode), or ``cycle_average`` from the derivatives' A and B. The continuous designs are on
A and B in either case.

In the JSON, null stands for an infinite value (a gain margin with no crossing, a loop whose gain
never reaches 1) or an undefined one.
Exit codes: 0 designed; 1 no trim or no design for some insect of 'all' (reported); 2 bad input
(an option, an insect file, or an insect without a hovering trim), with a one-line error on stderr. The logic is in insect_stability.control and .control_design.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from insect_aero.insects import BUILTIN_INSECTS, InsectParameterError

from insect_stability.analysis import analyse_insect
from insect_stability.control_design import (DESIGNS, INPUT_MAX_RAD, MAX_CHECKED_DELAY, STATE_MAX,
                                             ControlDesignError, ControlStudy, control_study, study_to_json)
from insect_stability.linear_model import STATE_NAMES

from insect_stability.control_law import DEFAULT_PLANT, PLANTS, ControlLawError

from insect_sim.graph.contract import DEFAULT_STEPS_PER_WINGBEAT
from insect_sim.graph.process import ParameterError

from .arguments import STEPS_PER_WINGBEAT, int_range, positive_float, resolve_insects

PROG = "insect-hover control"
MAX_DELAY_WINGBEATS = 20
DELAY_WINGBEATS = int_range(0, MAX_DELAY_WINGBEATS)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--insect", default="hoverfly", metavar="NAME|all|PATH.yaml",
                        help=f"a built-in insect ({', '.join(BUILTIN_INSECTS)}), 'all', or the path of a "
                             "YAML parameter file (default: hoverfly)")
    parser.add_argument("--design", choices=DESIGNS, default="paper",
                        help="paper: Sun & Wang's structure (theta, q, u -> dphibar or dalpha2; w -> dPhi or "
                             "dalpha1), structured-LQR gains; lqr: full-state LQR on all four inputs "
                             "(default: paper)")
    parser.add_argument("--delay-wingbeats", type=DELAY_WINGBEATS, default=1, metavar="D",
                        help="sensory delay of the sampled loop, in wingbeats (default: 1)")
    parser.add_argument("--input-weight-scale", type=positive_float, default=1.0, metavar="S",
                        help="multiplier of the input weight R of the sampled design (default: 1; "
                             "larger: gentler, more delay-tolerant)")
    parser.add_argument("--plant", choices=PLANTS, default=DEFAULT_PLANT,
                        help="design plant of the sampled loop: wingbeat (the linearised once-per-wingbeat map "
                             "of the wingbeat-resolved simulation) or cycle_average (e^(AT), B held over a "
                             f"wingbeat) (default: {DEFAULT_PLANT}, as the flight controller)")
    parser.add_argument("--steps-per-wingbeat", type=STEPS_PER_WINGBEAT, default=None, metavar="N",
                        help=f"steps per wingbeat of the wingbeat plant's simulation, 8-4096 (default "
                             f"{DEFAULT_STEPS_PER_WINGBEAT}, the graph's)")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of tables")


# ---------------------------------------------------------------- text

def _f(x, digits=3) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "inf" if x == math.inf else "-"
    return f"{x:.{digits}g}"


def _c(z, digits=4) -> str:
    z = complex(z)
    if abs(z.imag) < 1e-15:
        return f"{z.real:+.{digits}g}"
    return f"{z.real:+.{digits}g}±{abs(z.imag):.{digits}g}i"


def _table(title: str, header: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(header)]
    lines = [title, "  ".join(h.rjust(w) for h, w in zip(header, widths)), "  ".join("-" * w for w in widths)]
    lines += ["  ".join(c.rjust(w) for c, w in zip(r, widths)) for r in rows]
    return "\n".join(lines) + "\n"


def render(study: ControlStudy) -> str:
    names = list(study.input_names)
    period = study.wingbeat_period_uc
    parts = [f"== {study.insect}: hover control (inputs in rad; state {', '.join(STATE_NAMES)}; "
             f"time unit c/U; one wingbeat = {period:.4g} c/U)\n"]
    parts.append(_table("Input matrix B (non-dimensional | SI: m/s^2, m/s^2, rad/s^2, rad/s per rad)",
                        ["state"] + [f"{n} nd" for n in names] + [f"{n} SI" for n in names],
                        [[STATE_NAMES[i]] + [f"{x:+.3e}" for x in study.b_nd[i]] + [f"{x:+.3e}" for x in study.b_si[i]]
                         for i in range(4)]))
    parts.append(_table("PBH test per mode: |w^H b| / (|w| |b|) (w left eigenvector; reached if > 1e-6)",
                        ["mode", "kind", "λ (U/c)"] + names,
                        [[str(m.mode_number), m.kind, _c(m.eigenvalue_uc)] + [f"{c:.3g}" for c in m.cosines]
                         for m in study.modes]))
    parts.append(_table("Controllability per input set", ["inputs", "rank ctrb", "controllable"]
                        + [f"mode {m.mode_number}" for m in study.modes],
                        [[" + ".join(s.inputs), str(s.rank), "yes" if s.controllable else "NO"]
                         + ["yes" if r else "no" for r in s.modes_reached] for s in study.sets]))
    parts.append(_table("Sun & Wang (2007) conclusions against ours", ["Sun & Wang", "ours", "agrees"],
                        [[a, b, "yes" if c else "NO"] for a, b, c in study.comparisons()]))
    for d in study.continuous:
        parts.append(_table(f"Design {d.name}: gains u = -K x (rad per unit state); cost {d.cost:.5g} "
                            f"(full-state LQR on the same inputs: {d.cost_full_lqr:.5g})",
                            ["input"] + list(STATE_NAMES),
                            [[n] + [f"{x:+.4g}" for x in row] for n, row in zip(d.inputs, d.gain)]))
        parts.append(_table(f"Design {d.name}: closed-loop modes ({'stable' if d.closed_loop.stable else 'UNSTABLE'})",
                            ["mode", "kind", "λ (U/c)", "λ (n)", "t½ (wingbeats)", "period (wingbeats)"],
                            [[str(m.number), m.kind, _c(m.eigenvalue_uc), _c(m.eigenvalue_n, 3),
                              _f(m.time_to_double_or_half_wingbeats), _f(m.period_wingbeats)]
                             for m in d.closed_loop.modes]))
        parts.append(_table(f"Design {d.name}: margins per loop (loop broken at the input, others closed)",
                            ["loop", "GM lower", "GM upper", "PM (deg)", "crossover (U/c)", "delay margin (wingbeats)"],
                            [[lm.loop, _f(lm.gain_margin_lower), _f(lm.gain_margin_upper), _f(lm.phase_margin_deg),
                              _f(lm.crossover_uc), _f(lm.delay_margin_uc / period)] for lm in d.loops]))
        parts.append(f"Design {d.name}: delay margin, one delay in all loops: {_f(d.delay_margin_wingbeats)} "
                     f"wingbeats ({_f(d.delay_margin_uc)} c/U); applied once per wingbeat from x_(k-D): "
                     f"stable for D = {list(d.sampled_tolerated_delays) or 'none'} (checked 0..{MAX_CHECKED_DELAY})\n")
    s = study.sampled
    parts.append(f"Sampled loop as the node runs it: once per wingbeat, inputs {', '.join(s.inputs)}, "
                 f"measurement {s.delay_wingbeats} wingbeat(s) old, discrete LQR on the augmented {s.plant} map "
                 f"(input weight x {s.input_weight_scale:g}): spectral radius {s.spectral_radius:.4f} per "
                 f"wingbeat -> {'STABLE' if s.stable else 'UNSTABLE'}\n")
    parts.append(_table("Sampled loop: gains on the delayed state (u_k = -K_x x_(k-D) - sum K_i u_(k-M+i), M the inputs remembered)",
                        ["input"] + list(STATE_NAMES),
                        [[n] + [f"{x:+.4g}" for x in row] for n, row in zip(s.inputs, s.controller.k_state)]))
    shown = [z for z in s.eigenvalues_z if abs(z) >= 1e-3]
    small = len(s.eigenvalues_z) - len(shown)
    parts.append("Sampled loop: closed-loop eigenvalues per wingbeat: "
                 + ", ".join(f"{_c(z)} (|z| {abs(z):.4f})" for z in shown if z.imag >= 0.0)
                 + (f"; and {small} at |z| < 1e-3 (the delayed-state and input memory)" if small else "") + "\n")
    parts.append(_table("Sampled loop designed for D, run with an actual delay D'", ["D'", "spectral radius", "stable"],
                        [[str(k), f"{r:.4f}", "yes" if r < 1.0 else "no"] for k, r in enumerate(s.radius_per_delay)]))
    parts.append(f"Weights (Bryson): |u+|, |w+|, |q+| <= {STATE_MAX[0]}, |theta| <= {STATE_MAX[3]} rad, "
                 f"|input| <= {math.degrees(INPUT_MAX_RAD):.0f} deg.\n")
    return "\n".join(parts)


# ---------------------------------------------------------------- entry points

def _plant(args, name: str):
    """The sampled loop's design plant for the insect ``name`` (None: cycle average)."""
    if args.plant == "cycle_average":
        return None
    from insect_sim.dynamics.stepper import DEFAULT_LOAD_STRATEGY
    from insect_sim.dynamics.wingbeat_plant import simulation_plant
    from insect_sim.graph.sim_setup import build_setup
    setup = build_setup(name, args.steps_per_wingbeat or DEFAULT_STEPS_PER_WINGBEAT, DEFAULT_LOAD_STRATEGY)
    return simulation_plant("wingbeat", setup.system, setup.load_mode)


def run(args: argparse.Namespace) -> int:
    if args.plant == "cycle_average" and args.steps_per_wingbeat is not None:
        print(f"{PROG}: error: --steps-per-wingbeat: needs --plant wingbeat", file=sys.stderr)
        return 2
    try:
        insects = resolve_insects(args.insect)
    except InsectParameterError as error:
        print(f"{PROG}: error: {error}", file=sys.stderr)
        return 2
    studies, failures = [], []
    for insect, paper_name in insects:
        analysis = analyse_insect(insect, paper_name=paper_name, with_paper_check=False)
        if not analysis.trim.success and len(insects) == 1:
            print(f"{PROG}: error: {args.insect}: {analysis.trim.message}", file=sys.stderr)
            return 2
        try:
            plant = _plant(args, paper_name or args.insect) if analysis.trim.success else None
            studies.append(control_study(analysis, args.design, args.delay_wingbeats, args.input_weight_scale,
                                         plant))
        except (ControlDesignError, ControlLawError, ParameterError) as error:
            failures.append((insect.name, str(error)))
    if args.json:
        doc = {"insects": {s.insect: study_to_json(s) for s in studies},
               "failures": {name: message for name, message in failures}}
        print(json.dumps(doc, indent=2, allow_nan=False))
    else:
        np.set_printoptions(precision=4)
        print("\n".join(render(s) for s in studies))
        for name, message in failures:
            print(f"NO DESIGN for {name}: {message}")
    return 1 if failures else 0


def main(argv: list[str] | None = None) -> int:
    from insect_sim.cli.main import run_module
    return run_module(sys.modules[__name__], argv)


if __name__ == "__main__":
    sys.exit(main())
