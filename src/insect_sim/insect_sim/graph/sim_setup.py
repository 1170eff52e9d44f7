"""Parameters every simulation node declares, and the library objects built from them once.

The construction (:func:`build_setup`) imports no ROS (the declarations import rcl_interfaces
when they run), so `insect-hover launch` checks its options with it before any process starts."""

from __future__ import annotations

from dataclasses import dataclass

from insect_aero.inflow import NO_INFLOW, InflowModel
from insect_aero.insects import InsectParams, load_insect
from insect_aero.nondim import ReferenceScales
from insect_sim.graph.process import ParameterError, parameter_value
from insect_stability.trim import TrimError, TrimResult, solve_trim

from insect_sim.dynamics.body_wing import BodyWingSystem, make_system
from insect_sim.dynamics.paper_loads import AERO_MODELS, check_aero, simulation_inflow, with_load_model
from insect_sim.dynamics.stepper import DEFAULT_LOAD_STRATEGY, HELD_STRATEGIES
from insect_sim.graph.contract import DEFAULT_INSECT, DEFAULT_STEPS_PER_WINGBEAT


@dataclass(frozen=True)
class SimulationSetup:
    insect: InsectParams
    trim: TrimResult
    #: the body + wing system with the loads the graph runs (``paper_loads.with_load_model``)
    system: BodyWingSystem
    load_mode: str
    inflow: InflowModel = NO_INFLOW
    aero: str = "blade_element"

    @property
    def scales(self) -> ReferenceScales:
        return self.system.scales


def build_setup(insect_name: str, steps_per_wingbeat: int, load_mode: str, inflow: str = "none",
                aero: str = "blade_element", loads: bool = True) -> SimulationSetup:
    """The setup of the simulation nodes; a bad value raises ParameterError naming it.

    ``inflow`` (``none``, ``uniform[:K]`` or ``local[:K[:N]]``) sets the trim and, with ``loads``, the induced
    velocity of the loads; ``aero`` (``blade_element`` or ``paper_derivatives``) the load model.
    ``loads=False``: the trim kinematics only (the kinematics node), no derivative series or
    shooting. The construction is ``simulate``'s (``insect_sim.dynamics.paper_loads``)."""
    if load_mode not in HELD_STRATEGIES:
        raise ParameterError(f"parameter load_mode: {load_mode!r} is not one of {', '.join(HELD_STRATEGIES)}")
    with parameter_value("aero"):
        check_aero(aero, insect_name)
    with parameter_value("inflow"):
        model = simulation_inflow(inflow, aero)
    with parameter_value("insect"):
        insect = load_insect(insect_name)
    with parameter_value("insect", TrimError):
        trim = solve_trim(insect, inflow=model).require()
    system = make_system(insect, trim.kinematics, steps_per_wingbeat)
    if loads:
        system = with_load_model(system, trim, aero, insect_name, "coupled", load_mode)
    return SimulationSetup(insect, trim, system, load_mode, model, aero)


def _descriptor(**fields):
    """A read-only parameter descriptor."""
    from rcl_interfaces.msg import ParameterDescriptor
    return ParameterDescriptor(read_only=True, **fields)


def _integer_range(low: int, high: int):
    from rcl_interfaces.msg import IntegerRange
    return IntegerRange(from_value=low, to_value=high, step=1)


def declare_simulation_parameters(node, loads: bool = True) -> SimulationSetup:
    """Declare ``insect``, ``steps_per_wingbeat``, ``load_mode``, ``inflow`` and (with ``loads``)
    ``aero`` (all read-only) and build the setup.

    Invalid values raise (the node does not start) with a message naming the parameter.
    """
    insect = declare_insect(node)
    steps = declare_steps_per_wingbeat(node)
    mode = node.declare_parameter("load_mode", DEFAULT_LOAD_STRATEGY, _descriptor(
        description=f"kinematics sample time of the held loads: one of {HELD_STRATEGIES}")).value
    inflow = declare_inflow(node)
    aero = declare_aero(node) if loads else "blade_element"
    return build_setup(insect, steps, mode, inflow, aero, loads=loads)


def declare_inflow(node) -> str:
    """Declare the read-only ``inflow`` parameter (trim, derivatives and loads of the graph)."""
    return node.declare_parameter("inflow", "none", _descriptor(
        description="induced velocity: none (air at rest), uniform[:K] (actuator disk, Ellington's "
                    "induced-power factor K, default 1) or local[:K[:N]] (momentum balance per annulus x "
                    "stroke-sector cell, N sectors); quasi-steady in the body state; docs/physics.md")).value


def declare_aero(node) -> str:
    """Declare the read-only ``aero`` parameter (the load model of the graph)."""
    return node.declare_parameter("aero", "blade_element", _descriptor(
        description=f"load model: one of {AERO_MODELS} (paper_derivatives: blade-element loads on the "
                    "periodic orbit plus the paper's Table 3 derivatives times the deviation; paper insects only)")).value


def declare_insect(node) -> str:
    """Declare the read-only ``insect`` parameter (every node of the graph has it)."""
    return node.declare_parameter("insect", DEFAULT_INSECT, _descriptor(
        description="built-in insect (hoverfly, dronefly, cranefly, hawkmoth, bumblebee) or path "
                    "of an insect YAML file")).value


def declare_steps_per_wingbeat(node) -> int:
    """Declare the read-only ``steps_per_wingbeat`` parameter (the lock-step time step)."""
    return node.declare_parameter("steps_per_wingbeat", DEFAULT_STEPS_PER_WINGBEAT, _descriptor(
        description="lock-step steps per wingbeat", integer_range=[_integer_range(8, 4096)])).value


def declare_frame_prefix(node) -> str:
    """Declare the read-only ``frame_prefix`` parameter (the prefix of every tf frame id the node
    publishes); its default follows the node's namespace (:func:`insect_sim.graph.contract.frame_prefix`:
    none in /insect, ``hf/`` in /hf), so ``-r __ns:=/hf`` alone keeps the graph's frames apart."""
    from insect_sim.graph.contract import frame_prefix
    from insect_sim.graph.frames import check_frame_prefix
    value = node.declare_parameter("frame_prefix", frame_prefix(node.get_namespace()), _descriptor(
        description="prefix of every tf frame id the node publishes (default: none in /insect, "
                    "'<ns>/' in another namespace)")).value
    with parameter_value("frame_prefix"):
        return check_frame_prefix(value)
