"""Parameters every simulation node declares, and the library objects built from them once."""

from __future__ import annotations

from dataclasses import dataclass

from builtin_interfaces.msg import Time
from rcl_interfaces.msg import IntegerRange, ParameterDescriptor

from insect_aero.insects import InsectParams, load_insect
from insect_aero.nondim import ReferenceScales
from insect_aero.nodes.graph import ParameterError, parameter_value
from insect_stability.trim import TrimError, TrimResult, solve_trim

from ..coupling import DEFAULT_LOAD_MODE, LOAD_MODES
from ..dynamics import BodyWingSystem, make_system


@dataclass(frozen=True)
class SimulationSetup:
    insect: InsectParams
    trim: TrimResult
    system: BodyWingSystem
    load_mode: str

    @property
    def scales(self) -> ReferenceScales:
        return self.system.scales


def build_setup(insect_name: str, steps_per_wingbeat: int, load_mode: str) -> SimulationSetup:
    """The setup of the simulation nodes; a bad value raises ParameterError naming it."""
    if load_mode not in LOAD_MODES:
        raise ParameterError(f"parameter load_mode: {load_mode!r} is not one of {', '.join(LOAD_MODES)}")
    with parameter_value("insect"):
        insect = load_insect(insect_name)
    with parameter_value("insect", TrimError):
        trim = solve_trim(insect).require()
    return SimulationSetup(insect, trim, make_system(insect, trim.kinematics, steps_per_wingbeat), load_mode)


def declare_simulation_parameters(node) -> SimulationSetup:
    """Declare ``insect``, ``steps_per_wingbeat`` and ``load_mode`` (read-only) and build the setup.

    Invalid values raise (the node does not start) with a message naming the parameter.
    """
    insect = node.declare_parameter("insect", "hoverfly", ParameterDescriptor(
        description="built-in insect (hoverfly, dronefly, cranefly, hawkmoth, bumblebee) or path "
                    "of an insect YAML file", read_only=True)).value
    steps = node.declare_parameter("steps_per_wingbeat", 64, ParameterDescriptor(
        description="lock-step steps per wingbeat", read_only=True,
        integer_range=[IntegerRange(from_value=8, to_value=4096, step=1)])).value
    mode = node.declare_parameter("load_mode", DEFAULT_LOAD_MODE, ParameterDescriptor(
        description=f"kinematics sample time of the held loads: one of {LOAD_MODES}", read_only=True)).value
    return build_setup(insect, steps, mode)


def stamp_from_seconds(t_s: float) -> Time:
    ns = int(round(t_s * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
