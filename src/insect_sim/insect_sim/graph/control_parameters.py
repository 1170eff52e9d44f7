"""The flight controller's law from node parameters: one declaration and one construction for
the two nodes that need the law (the flight controller, which runs it, and the estimator, which
is told it to identify the closed loop), so both build the same law from the same values."""

from __future__ import annotations

import math
import time

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node

from insect_stability.analysis import analyse_insect
from insect_stability.control_design import DESIGNS
from insect_stability.control_law import (DEFAULT_INPUT_LIMIT_RAD, DEFAULT_INPUT_WEIGHT_SCALE, DEFAULT_PLANT,
                                          MAX_DELAY_WINGBEATS, MAX_DITHER_RAD, MAX_INPUT_LIMIT_RAD,
                                          MIN_DELAY_WINGBEATS, PLANTS, ControlLaw, ControlLawError, check_dither,
                                          check_input_limit, check_plant, make_law)
from insect_sim.dynamics.stepper import DEFAULT_LOAD_STRATEGY
from insect_sim.dynamics.wingbeat_plant import simulation_plant
from insect_sim.graph.process import parameter_value
from insect_sim.graph.sim_setup import build_setup

def declare_control_law(node: Node, insect: str, steps_per_wingbeat: int, inflow: str, aero: str,
                        what: str = "") -> tuple[ControlLaw, str, float]:
    """Declare the law's parameters (read-only, with descriptors; ``what`` is appended to each
    description) and build the law; (law, plant name, seconds to build). A bad value raises the
    ParameterError of :func:`insect_sim.graph.process.parameter_value` naming it."""
    def declare(name, default, description, **ranges):
        return node.declare_parameter(name, default, ParameterDescriptor(
            description=description + what, read_only=True, **ranges)).value

    load_mode = declare("load_mode", DEFAULT_LOAD_STRATEGY,
                        "kinematics sample time of the held loads (the wingbeat plant's simulation)")
    plant = declare("plant", DEFAULT_PLANT,
                    f"the design plant: one of {', '.join(PLANTS)} (wingbeat: the linearised once-per-wingbeat "
                    "map of the graph's simulation, built at start-up; cycle_average: e^(AT) and B held over a "
                    "wingbeat, from the derivatives; docs/control.md §5)")
    design = declare("design", "paper", f"the sampled design: one of {', '.join(DESIGNS)} (paper: dphibar and "
                     "dPhi; lqr: all four inputs)")
    delay = declare("delay_wingbeats", 1, "sensory delay (wingbeats): the control of wingbeat j + D from the "
                    "state at the start of wingbeat j", integer_range=[IntegerRange(
                        from_value=MIN_DELAY_WINGBEATS, to_value=MAX_DELAY_WINGBEATS, step=1)])
    scale = declare("input_weight_scale", DEFAULT_INPUT_WEIGHT_SCALE,
                    "factor on the input weight R of the discrete LQR (Bryson weights; docs/control.md)",
                    floating_point_range=[FloatingPointRange(from_value=1e-3, to_value=1e6, step=0.0)])
    limit_deg = declare("input_limit_deg", math.degrees(DEFAULT_INPUT_LIMIT_RAD),
                        "each input is clipped to |u| <= this (deg); saturation is counted in the message",
                        floating_point_range=[FloatingPointRange(
                            from_value=0.0, to_value=math.degrees(MAX_INPUT_LIMIT_RAD), step=0.0)])
    dither_deg = declare("dither_deg", 0.0,
                         "known excitation +-dither_deg added to each driven input every wingbeat (signs from "
                         "PCG64 seeded with (dither_seed, wingbeat)); for identifying the open-loop A; 0: none",
                         floating_point_range=[FloatingPointRange(
                             from_value=0.0, to_value=math.degrees(MAX_DITHER_RAD), step=0.0)])
    seed = declare("dither_seed", 0, "seed of the dither's signs",
                   integer_range=[IntegerRange(from_value=0, to_value=2**31 - 1, step=1)])
    with parameter_value("design", ControlLawError):
        if design not in DESIGNS:
            raise ControlLawError(f"{design!r} is not one of {', '.join(DESIGNS)}")
    with parameter_value("input_limit_deg", ControlLawError):
        check_input_limit(math.radians(limit_deg))
    with parameter_value("dither_deg", ControlLawError):
        check_dither(math.radians(dither_deg))
    with parameter_value("plant", ControlLawError):
        check_plant(plant)
    started = time.monotonic()
    # build_setup names a bad load_mode, inflow or aero itself
    setup = build_setup(insect, steps_per_wingbeat, load_mode, inflow, aero, loads=plant == "wingbeat")
    with parameter_value("insect"):
        analysis = analyse_insect(insect, with_paper_check=False)
    with parameter_value("plant", ControlLawError):
        design_plant = simulation_plant(plant, setup.system, setup.load_mode)
    with parameter_value("design", ControlLawError):
        law = make_law(analysis, design, delay, scale, math.radians(limit_deg), math.radians(dither_deg),
                       seed, design_plant)
    return law, plant, time.monotonic() - started
