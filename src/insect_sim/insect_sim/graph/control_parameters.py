"""The flight controller's law from its parameter values: one construction,
:func:`build_control_law` (pure: no ROS import), used by the two nodes that need the law (the
flight controller, which runs it, and the estimator, which is told it to identify the closed
loop) through one declaration, :func:`declare_control_law`, and by `insect-hover launch`, whose
check (:func:`check_control_law`) is the same construction on the cheap plant, so all three
accept and refuse the same values with the same reasons."""

from __future__ import annotations

import dataclasses
import math
import time
from contextlib import contextmanager
from dataclasses import dataclass

from insect_stability.analysis import analyse_insect
from insect_stability.control_design import DESIGNS
from insect_stability.control_law import (DEFAULT_INPUT_LIMIT_RAD, DEFAULT_INPUT_WEIGHT_SCALE, DEFAULT_PLANT,
                                          MAX_DELAY_WINGBEATS, MAX_DITHER_RAD, MAX_INPUT_LIMIT_RAD,
                                          MIN_DELAY_WINGBEATS, PLANTS, ControlLaw, ControlLawError, check_dither,
                                          check_input_limit, check_plant, make_law)
from insect_sim.dynamics.stepper import DEFAULT_LOAD_STRATEGY
from insect_sim.dynamics.wingbeat_plant import simulation_plant
from insect_sim.graph.process import ParameterError
from insect_sim.graph.sim_setup import build_setup

#: the node's range of input_weight_scale (a design needs R > 0; outside it dlqr is ill-conditioned)
INPUT_WEIGHT_SCALE_RANGE = (1e-3, 1e6)
#: the range of dither_seed (an int32 parameter, the PCG64 seed's first word)
MAX_DITHER_SEED = 2**31 - 1


@dataclass(frozen=True)
class ControlLawValues:
    """The law's node parameters (their names and units) and the simulation its wingbeat plant is
    built from (the graph's insect, steps per wingbeat, load mode, inflow and load model)."""

    insect: str
    steps_per_wingbeat: int
    inflow: str = "none"
    aero: str = "blade_element"
    load_mode: str = DEFAULT_LOAD_STRATEGY
    plant: str = DEFAULT_PLANT
    design: str = "paper"
    delay_wingbeats: int = 1
    input_weight_scale: float = DEFAULT_INPUT_WEIGHT_SCALE
    input_limit_deg: float = math.degrees(DEFAULT_INPUT_LIMIT_RAD)
    dither_deg: float = 0.0
    dither_seed: int = 0


@dataclass(frozen=True)
class BuiltControlLaw:
    law: ControlLaw
    plant: str              # the design plant's source (control_law.PLANTS)
    built_s: float          # seconds to build the simulation, the analysis, the plant and the design


class ControlParameterError(ParameterError):
    """A control-law value refused: ``parameter``'s name and the ``reason`` kept apart, so
    `insect-hover launch` names its own option instead."""

    def __init__(self, parameter: str, reason: str):
        super().__init__(f"parameter {parameter}: {reason}")
        self.parameter, self.reason = parameter, reason


@contextmanager
def _named(parameter: str, *errors: type[Exception]):
    try:
        yield
    except (errors or (ControlLawError,)) as error:
        raise ControlParameterError(parameter, str(error)) from None


def _is_integer(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def check_control_values(values: ControlLawValues) -> None:
    """Every check of the values on their own (no simulation, no design): a
    :class:`ControlParameterError` naming the first value refused."""
    with _named("design"):
        if values.design not in DESIGNS:
            raise ControlLawError(f"{values.design!r} is not one of {', '.join(DESIGNS)}")
    with _named("delay_wingbeats"):
        if not _is_integer(values.delay_wingbeats) or not (
                MIN_DELAY_WINGBEATS <= values.delay_wingbeats <= MAX_DELAY_WINGBEATS):
            raise ControlLawError(f"must be an integer in {MIN_DELAY_WINGBEATS}..{MAX_DELAY_WINGBEATS}, "
                                  f"got {values.delay_wingbeats!r}")
    with _named("input_weight_scale"):
        low, high = INPUT_WEIGHT_SCALE_RANGE
        if not (math.isfinite(values.input_weight_scale) and low <= values.input_weight_scale <= high):
            raise ControlLawError(f"must be in [{low:g}, {high:g}], got {values.input_weight_scale!r}")
    with _named("input_limit_deg"):
        check_input_limit(math.radians(values.input_limit_deg))
    with _named("dither_deg"):
        check_dither(math.radians(values.dither_deg))
    with _named("dither_seed"):
        if not _is_integer(values.dither_seed) or not 0 <= values.dither_seed <= MAX_DITHER_SEED:
            raise ControlLawError(f"must be an integer in 0..{MAX_DITHER_SEED}, got {values.dither_seed!r}")
    with _named("plant"):
        check_plant(values.plant)


def build_control_law(values: ControlLawValues) -> BuiltControlLaw:
    """The law of ``values``: the checks of :func:`check_control_values`, the graph's simulation
    (graph/sim_setup.build_setup, which names a bad insect, load_mode, inflow or aero), the
    insect's analysis, the design plant (``wingbeat``: about the periodic orbit the dynamics node
    finds, ~2.5 s; ``cycle_average``: from the derivatives) and the sampled design. Refused:
    :class:`insect_sim.graph.process.ParameterError` naming the parameter."""
    check_control_values(values)
    started = time.monotonic()
    setup = build_setup(values.insect, values.steps_per_wingbeat, values.load_mode, values.inflow, values.aero,
                        loads=values.plant == "wingbeat")
    with _named("insect", ValueError):
        analysis = analyse_insect(values.insect, with_paper_check=False)
    with _named("plant"):
        design_plant = simulation_plant(values.plant, setup.system, setup.load_mode)
    with _named("design"):
        law = make_law(analysis, values.design, values.delay_wingbeats, values.input_weight_scale,
                       math.radians(values.input_limit_deg), math.radians(values.dither_deg), values.dither_seed,
                       design_plant)
    return BuiltControlLaw(law, values.plant, time.monotonic() - started)


def check_control_law(values: ControlLawValues) -> ControlLaw:
    """:func:`build_control_law` with the design on the cycle-average plant: every value check,
    the simulation's and the analysis' errors, and the design's, without the wingbeat plant's
    2.5 s. The one error of the wingbeat plant itself, no periodic orbit, is left to the nodes:
    the dynamics node starts from that orbit too. The design's own refusal (not stable at the
    delay) cannot differ between the plants: it is a discrete LQR of the delayed model
    (control_design.sampled_design), stable whenever the plant is stabilisable, and
    test_control_parameters checks both plants over the delays and the weight range."""
    with _named("plant"):
        check_plant(values.plant)
    return build_control_law(dataclasses.replace(values, plant="cycle_average")).law


def declare_control_law(node, insect: str, steps_per_wingbeat: int, inflow: str, aero: str,
                        what: str = "") -> BuiltControlLaw:
    """Declare the law's parameters on ``node`` (read-only, with descriptors; ``what`` is
    appended to each description) and build the law with :func:`build_control_law`."""
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

    def declare(name, description, **ranges):
        default = getattr(ControlLawValues, name)
        return node.declare_parameter(name, default, ParameterDescriptor(
            description=description + what, read_only=True, **ranges)).value

    def floats(low, high):
        return [FloatingPointRange(from_value=low, to_value=high, step=0.0)]

    def integers(low, high):
        return [IntegerRange(from_value=low, to_value=high, step=1)]

    values = ControlLawValues(
        insect, steps_per_wingbeat, inflow, aero,
        load_mode=declare("load_mode", "kinematics sample time of the held loads (the wingbeat plant's simulation)"),
        plant=declare("plant", f"the design plant: one of {', '.join(PLANTS)} (wingbeat: the linearised "
                      "once-per-wingbeat map of the graph's simulation, built at start-up; cycle_average: e^(AT) "
                      "and B held over a wingbeat, from the derivatives; docs/control.md §5)"),
        design=declare("design", f"the sampled design: one of {', '.join(DESIGNS)} (paper: dphibar and dPhi; "
                       "lqr: all four inputs)"),
        delay_wingbeats=declare("delay_wingbeats", "sensory delay (wingbeats): the control of wingbeat j + D from "
                                "the state at the start of wingbeat j",
                                integer_range=integers(MIN_DELAY_WINGBEATS, MAX_DELAY_WINGBEATS)),
        input_weight_scale=declare("input_weight_scale", "factor on the input weight R of the discrete LQR (Bryson "
                                   "weights; docs/control.md)",
                                   floating_point_range=floats(*INPUT_WEIGHT_SCALE_RANGE)),
        input_limit_deg=declare("input_limit_deg", "each input is clipped to |u| <= this (deg); saturation is "
                                "counted in the message",
                                floating_point_range=floats(0.0, math.degrees(MAX_INPUT_LIMIT_RAD))),
        dither_deg=declare("dither_deg", "known excitation +-dither_deg added to each driven input every wingbeat "
                           "(signs from PCG64 seeded with (dither_seed, wingbeat)); for identifying the open-loop "
                           "A; 0: none", floating_point_range=floats(0.0, math.degrees(MAX_DITHER_RAD))),
        dither_seed=declare("dither_seed", "seed of the dither's signs", integer_range=integers(0, MAX_DITHER_SEED)))
    return build_control_law(values)
