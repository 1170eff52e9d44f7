"""The flight controller's law as it runs once per wingbeat (docs/control.md §6): the sampled,
delayed design of :mod:`insect_stability.control_design` (discrete LQR on the once-per-wingbeat
map, the measurement ``delay`` wingbeats old, the inputs sent since in the model), with input
limits. Pure: :func:`control_update` maps (law, memory, measured state) to (memory, output); the
flight-controller node and the in-process closed-loop run both call it.

Timing: the measurement x_j is the deviation from the periodic orbit at the start of wingbeat j
(phase 0, the stroboscopic sample of the design model); from it the law computes the control of
wingbeat j + D, u_{j+D} = -K_x x_j - sum_i K_i u_{j+D-M+i} (i = 0..M-1; M = D, or D + 1 on the
wingbeat plant, whose transition also feels the input before; control.SampledController).
The controls of wingbeats 0..D-1 are zero (nothing has been measured yet). D >= 1: the control of
wingbeat k is blended in over the pronation centred on its start (phase -f/2 .. f/2,
insect_aero.kinematics.controlled_wing_angles), i.e. before x_k exists.

Dither (for identification, off by default): with ``dither_rad`` > 0 a known excitation
+-dither_rad (a sign per input and wingbeat from numpy's PCG64 seeded with (seed, wingbeat), so
the same in every process) is added to the law's output. Without it the inputs are a function of
the states, and the plant (open-loop A) cannot be told apart from the law in a closed-loop run
(Ljung 1999, System Identification, 2nd ed., §13.4: an experiment under output feedback is
informative only with an external excitation); the closed loop itself needs no dither.

Saturation: each input is clipped to |u| <= ``limit_rad``; the memory holds the clipped (sent)
inputs, which is what the plant received.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from insect_aero.kinematics import CONTROL_NAMES, ControlInputs

from .analysis import HoverAnalysis
from .control import SampledController, WingbeatPlant, cycle_average_plant
from .control_design import DESIGNS, INPUT_MAX_RAD, PAPER_PAIRS, sampled_design

#: the design delays the node accepts (wingbeats): >= 1 (see the module docstring)
MIN_DELAY_WINGBEATS = 1
MAX_DELAY_WINGBEATS = 8
#: the largest input limit accepted: keeps Phi + dPhi > 0 and alpha within (0, 90 deg) for the
#: built-in insects (trim stroke amplitudes 55-60 deg, angles of attack 20-45 deg)
MAX_INPUT_LIMIT_RAD = math.radians(20.0)
DEFAULT_INPUT_LIMIT_RAD = INPUT_MAX_RAD
#: the largest dither accepted (a known excitation for identification, well inside the limits)
MAX_DITHER_RAD = math.radians(2.0)
#: the input weight scale of the node (docs/control.md §5: s = 100 tolerates delay errors)
DEFAULT_INPUT_WEIGHT_SCALE = 100.0


#: the design plants (control.WingbeatPlant.source): the linearised once-per-wingbeat map of the
#: wingbeat-resolved simulation, or the cycle-average one of the derivatives' A and B
PLANTS = ("wingbeat", "cycle_average")
#: docs/control.md §7: on the wingbeat plant the identified closed loop is the design's within
#: 1 % (hoverfly, dronefly, bumblebee); on the cycle-average one 2-9 %
DEFAULT_PLANT = "wingbeat"


class ControlLawError(ValueError):
    """A control law cannot be made from these settings (the message names the setting)."""


@dataclass(frozen=True)
class ControlLaw:
    design: str                        # "paper" or "lqr"
    insect: str
    inputs: tuple[str, ...]            # the inputs the law drives (names of CONTROL_NAMES)
    controller: SampledController      # gains on (x_{k-D}, u_{k-D} .. u_{k-1}) of those inputs
    delay_wingbeats: int
    input_weight_scale: float
    limit_rad: float
    period_nd: float                   # wingbeat period, c/U
    eigenvalues_z: np.ndarray          # designed closed loop per wingbeat (rigid-body model)
    eigenvalues_uc: np.ndarray         # ln z / T of the nonzero ones, U/c
    dither_rad: float = 0.0            # known excitation added to the driven inputs (0: none)
    dither_seed: int = 0
    plant: str = "cycle_average"       # the design plant's source (control.WingbeatPlant.source)

    @property
    def columns(self) -> list[int]:
        return [CONTROL_NAMES.index(n) for n in self.inputs]


@dataclass(frozen=True)
class LawMemory:
    """What the law remembers: the inputs it sent (design subset) for the next M wingbeats'
    computations (M = D, or D + 1 on the wingbeat plant), newest first (u_{k-1}, u_{k-2}, ...),
    and the saturation count."""

    sent: tuple[np.ndarray, ...]
    saturated_wingbeats: int = 0


@dataclass(frozen=True)
class ControlOutput:
    wingbeat_index: int                # the wingbeat it applies to
    measured_wingbeat_index: int       # -1: no measurement (a zero control of the first D wingbeats)
    control: ControlInputs             # the four inputs, clipped
    unsaturated_rad: np.ndarray        # (4,) before the limits
    saturated: tuple[bool, bool, bool, bool]
    saturated_wingbeats: int


def check_input_limit(limit_rad: float) -> None:
    if not (math.isfinite(limit_rad) and 0.0 < limit_rad <= MAX_INPUT_LIMIT_RAD):
        shown = f"{math.degrees(limit_rad):g} deg" if math.isfinite(limit_rad) else repr(limit_rad)
        raise ControlLawError(f"the input limit must be > 0 and <= {math.degrees(MAX_INPUT_LIMIT_RAD):g} deg, "
                              f"got {shown}")


def check_plant(plant: str) -> None:
    if plant not in PLANTS:
        raise ControlLawError(f"the plant must be one of {', '.join(PLANTS)}, got {plant!r}")


def check_dither(dither_rad: float) -> None:
    if not (math.isfinite(dither_rad) and 0.0 <= dither_rad <= MAX_DITHER_RAD):
        shown = f"{math.degrees(dither_rad):g} deg" if math.isfinite(dither_rad) else repr(dither_rad)
        raise ControlLawError(f"the dither must be >= 0 and <= {math.degrees(MAX_DITHER_RAD):g} deg, got {shown}")


def dither(law: ControlLaw, wingbeat: int) -> np.ndarray:
    """The dither of the law's inputs (design subset) for ``wingbeat``: +-dither_rad each."""
    if law.dither_rad == 0.0:
        return np.zeros(len(law.inputs))
    rng = np.random.Generator(np.random.PCG64([int(law.dither_seed), int(wingbeat)]))
    return law.dither_rad * np.where(rng.random(len(law.inputs)) < 0.5, -1.0, 1.0)


def make_law(analysis: HoverAnalysis, design: str = "paper", delay_wingbeats: int = 1,
             input_weight_scale: float = DEFAULT_INPUT_WEIGHT_SCALE,
             limit_rad: float = DEFAULT_INPUT_LIMIT_RAD, dither_rad: float = 0.0, dither_seed: int = 0,
             plant: WingbeatPlant | None = None) -> ControlLaw:
    """The sampled law of ``design`` for the insect of ``analysis``: ``paper`` drives Sun &
    Wang's pair (dphibar, dPhi), ``lqr`` all four inputs. The design plant is ``plant`` (the
    wingbeat-resolved map, insect_sim.dynamics.wingbeat_plant) or, None, the cycle-average map
    of the analysis' A and B."""
    if design not in DESIGNS:
        raise ControlLawError(f"design must be one of {', '.join(DESIGNS)}, got {design!r}")
    if (isinstance(delay_wingbeats, bool) or not isinstance(delay_wingbeats, int)
            or not MIN_DELAY_WINGBEATS <= delay_wingbeats <= MAX_DELAY_WINGBEATS):
        raise ControlLawError(f"delay_wingbeats must be an integer in {MIN_DELAY_WINGBEATS}.."
                              f"{MAX_DELAY_WINGBEATS}, got {delay_wingbeats!r}")
    if not (math.isfinite(input_weight_scale) and input_weight_scale > 0.0):
        raise ControlLawError(f"input_weight_scale must be finite and > 0, got {input_weight_scale!r}")
    check_input_limit(limit_rad)
    check_dither(dither_rad)
    if not analysis.ok or analysis.control is None:
        raise ControlLawError(f"no control design for {analysis.insect.name}: {analysis.error}")
    inputs = PAPER_PAIRS[0] if design == "paper" else CONTROL_NAMES
    period = analysis.scales.wingbeat_period_nd
    if plant is None:
        plant = cycle_average_plant(analysis.eigen.system_matrix_nd, analysis.input_matrix_nd, period)
    sd = sampled_design(plant, inputs, delay_wingbeats, input_weight_scale)
    if not sd.stable:
        raise ControlLawError(f"the {design} design for {analysis.insect.name} is not stable at delay "
                              f"{delay_wingbeats} (spectral radius {sd.spectral_radius:.4g})")
    return ControlLaw(design, analysis.insect.name, tuple(inputs), sd.controller, delay_wingbeats,
                      float(input_weight_scale), float(limit_rad), period, sd.eigenvalues_z,
                      sd.eigenvalues_equivalent_uc, float(dither_rad), int(dither_seed), plant.source)


def initial_memory(law: ControlLaw) -> LawMemory:
    m = len(law.inputs)
    return LawMemory(tuple(np.zeros(m) for _ in range(max(law.controller.memory, law.delay_wingbeats))))


def startup_outputs(law: ControlLaw) -> tuple[ControlOutput, ...]:
    """The zero controls of wingbeats 0 .. D-1 (sent before the first measurement is used)."""
    return tuple(ControlOutput(k, -1, ControlInputs(), np.zeros(len(CONTROL_NAMES)), (False,) * 4, 0)
                 for k in range(law.delay_wingbeats))


def control_update(law: ControlLaw, memory: LawMemory, wingbeat: int,
                   measured_nd) -> tuple[LawMemory, ControlOutput]:
    """The control of wingbeat ``wingbeat + D`` from the deviation ``measured_nd`` (du+, dw+,
    dq+, dtheta) at the start of wingbeat ``wingbeat``."""
    x = np.asarray(measured_nd, dtype=float).reshape(4)
    # past_inputs of SampledController.control: (u_{k-1}, u_{k-2}, ...), k the wingbeat computed
    raw = law.controller.control(x, memory.sent) + dither(law, wingbeat + law.delay_wingbeats)
    full = np.zeros(len(CONTROL_NAMES))
    full[law.columns] = raw
    clipped = np.clip(full, -law.limit_rad, law.limit_rad)
    saturated = tuple(bool(abs(v) > law.limit_rad) for v in full)
    count = memory.saturated_wingbeats + int(any(saturated))
    sent = (clipped[law.columns],) + memory.sent[:-1]
    out = ControlOutput(wingbeat + law.delay_wingbeats, wingbeat, ControlInputs.from_array(clipped), full,
                        saturated, count)
    return LawMemory(sent, count), out
