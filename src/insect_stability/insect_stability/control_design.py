"""Hover control of one insect (Sun & Wang 2007, J Exp Biol 210:2714-2722): controllability of
(A, B), the two continuous designs, their margins, and the loop as the node runs it (once per
wingbeat, the measurement ``delay`` wingbeats old). Built from an
:class:`insect_stability.analysis.HoverAnalysis` (A of Eq. 28 and B from the control derivatives).

Weights (Bryson's rule, stated once here and in docs/control.md): the largest acceptable
deviations 0.05 in u+, w+, q+ and 0.1 rad in theta, and 10 degrees per input. Designs:

* ``paper``: Sun & Wang's structure, theta, q, u -> the pitch input (dphibar, or dalpha2) and
  w -> the heave input (dPhi, or dalpha1), gains by the structured LQR rule (the LQR cost with the
  weights above minimised over the gains of the structure; control.structured_lqr). The pair
  (dphibar, dPhi) is the primary design, (dalpha2, dalpha1) the alternative.
* ``lqr``: full-state continuous LQR on all four inputs, same weights.
* the sampled loop: discrete LQR on the once-per-wingbeat map augmented with the delayed inputs
  (control.delayed_model), with the inputs of the chosen design, weights Q T and R T s (T the
  wingbeat period, so the sum over wingbeats approximates the integral cost; s the
  ``input_weight_scale``, 1 by default).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from insect_aero.kinematics import CONTROL_NAMES

from . import control as ctl
from .analysis import HoverAnalysis
from .linear_model import EigenAnalysis, analyse_matrix, eigen_to_json, input_matrix_si

STATE_MAX = (0.05, 0.05, 0.05, 0.1)          # u+, w+, q+, theta (rad)
INPUT_MAX_RAD = math.radians(10.0)
DESIGNS = ("paper", "lqr")
#: Sun & Wang's two feedback structures: (pitch input, heave input).
PAPER_PAIRS = (("dphibar", "dPhi"), ("dalpha2", "dalpha1"))
#: Actual delays (wingbeats) over which the sampled loops are checked.
MAX_CHECKED_DELAY = 8


class ControlDesignError(ValueError):
    """A design cannot be made (no trim, or no stabilising start for the structured gains)."""


@dataclass(frozen=True)
class ContinuousDesign:
    name: str                          # "paper (dphibar, dPhi)", "lqr"
    inputs: tuple[str, ...]
    gain: np.ndarray                   # (m, 4), u = -K x, rad per unit of (u+, w+, q+, theta)
    cost: float                        # trace(P X0), X0 = diag(STATE_MAX)^2
    cost_full_lqr: float               # the same for the full-state LQR on the same inputs
    closed_loop: EigenAnalysis
    loops: tuple[ctl.LoopMargins, ...]
    delay_margin_uc: float             # one delay common to all loops
    delay_margin_wingbeats: float
    sampled_tolerated_delays: tuple[int, ...]   # gains applied once per wingbeat, x_{k-D}


@dataclass(frozen=True)
class SampledDesign:
    inputs: tuple[str, ...]
    delay_wingbeats: int
    input_weight_scale: float
    controller: ctl.SampledController
    eigenvalues_z: np.ndarray          # closed loop at the design delay, per wingbeat
    eigenvalues_equivalent_uc: np.ndarray   # ln z / T (the nonzero z), units U/c
    spectral_radius: float
    radius_per_delay: tuple[float, ...]     # actual delay 0..MAX_CHECKED_DELAY
    tolerated_delays: tuple[int, ...]
    plant: str = "cycle_average"            # the design plant's source (control.WingbeatPlant)

    @property
    def stable(self) -> bool:
        return self.spectral_radius < 1.0


@dataclass(frozen=True)
class ModeReachRow:
    mode_number: int
    kind: str
    eigenvalue_uc: complex
    cosines: tuple[float, ...]
    reached: tuple[bool, ...]


@dataclass(frozen=True)
class ControlStudy:
    insect: str
    input_names: tuple[str, ...]
    wingbeat_period_uc: float
    a_nd: np.ndarray
    b_nd: np.ndarray
    b_si: np.ndarray
    modes: tuple[ModeReachRow, ...]
    sets: tuple[ctl.InputSetReach, ...]
    design: str
    continuous: tuple[ContinuousDesign, ...]
    sampled: SampledDesign

    def comparisons(self) -> tuple[tuple[str, str, bool], ...]:
        """Sun & Wang's conclusions (Summary) against ours: (their statement, ours, agrees)."""
        names = self.input_names
        all_set = self.sets[-1]
        out = [("the flight is controllable (all inputs)",
                f"rank ctrb = {all_set.rank}", all_set.controllable)]
        by_kind = {m.kind: m for m in self.modes}
        osc = by_kind.get("unstable_oscillatory")
        slow = by_kind.get("slow_subsidence")
        if osc is not None:
            c = dict(zip(names, osc.cosines))
            strong = c["dphibar"] > max(c["dPhi"], c["dalpha1"]) and c["dalpha2"] > max(c["dPhi"], c["dalpha1"])
            out.append(("the unstable oscillatory mode is stabilised through dphibar or dalpha2",
                        "PBH cosines " + ", ".join(f"{n} {c[n]:.3g}" for n in names), strong))
        if slow is not None:
            c = dict(zip(names, slow.cosines))
            strong = c["dPhi"] > max(c["dphibar"], c["dalpha2"]) and c["dalpha1"] > max(c["dphibar"], c["dalpha2"])
            out.append(("the slow subsidence is augmented through dPhi or dalpha1",
                        "PBH cosines " + ", ".join(f"{n} {c[n]:.3g}" for n in names), strong))
        for d in self.continuous:
            if d.name.startswith("paper"):
                out.append((f"feedback {d.name} stabilises the hover",
                            "closed-loop max Re = " f"{max(z.real for z in d.closed_loop.eigenvalues_uc):.3g} U/c",
                            d.closed_loop.stable))
        return tuple(out)


def _weights(m: int):
    return ctl.bryson_weights(STATE_MAX, [INPUT_MAX_RAD] * m)


def _columns(names) -> list[int]:
    return [CONTROL_NAMES.index(n) for n in names]


def _continuous(label: str, a, b_all, inputs, gain, cost, cost_full, scales, period) -> ContinuousDesign:
    b = b_all[:, _columns(inputs)]
    closed = analyse_matrix(a - b @ gain, scales, source=f"closed loop, {label}")
    tau, _ = ctl.delay_margin(a, b, gain)
    phi, gamma = ctl.wingbeat_map(a, b, period)
    tolerated = ctl.tolerated_delays(phi, gamma, ctl.SampledController(gain, (), 0), MAX_CHECKED_DELAY)
    return ContinuousDesign(label, tuple(inputs), gain, cost, cost_full, closed,
                            ctl.loop_margins(a, b, gain, inputs), tau, tau / period, tolerated)


def paper_design(a, b_all, scales, period, pitch_input="dphibar", heave_input="dPhi") -> ContinuousDesign:
    """Sun & Wang's structure with the structured-LQR gains (see the module docstring)."""
    inputs = (pitch_input, heave_input)
    b = b_all[:, _columns(inputs)]
    pattern = np.zeros((2, 4), bool)
    pattern[0, [0, 2, 3]] = True               # u, q, theta -> pitch input
    pattern[1, 1] = True                       # w -> heave input
    q, r = _weights(2)
    x0 = np.diag(np.square(STATE_MAX))
    try:
        gain, cost, cost_full = ctl.structured_lqr(a, b, q, r, pattern, x0_cov=x0)
    except ValueError as error:
        raise ControlDesignError(f"paper design ({pitch_input}, {heave_input}): {error}") from None
    return _continuous(f"paper ({pitch_input}, {heave_input})", a, b_all, inputs, gain, cost, cost_full,
                       scales, period)


def lqr_design(a, b_all, scales, period) -> ContinuousDesign:
    q, r = _weights(b_all.shape[1])
    gain, s, _ = ctl.lqr(a, b_all, q, r)
    cost = float(np.trace(s @ np.diag(np.square(STATE_MAX))))
    return _continuous("lqr", a, b_all, CONTROL_NAMES, gain, cost, cost, scales, period)


def sampled_design(plant: ctl.WingbeatPlant, inputs, delay: int, input_weight_scale: float = 1.0) -> SampledDesign:
    """Discrete LQR on the once-per-wingbeat ``plant`` with the measurement ``delay`` wingbeats
    old (control.delayed_model; with the wingbeat plant's Gamma_prev, Gamma_next the model
    also remembers u_{k-D-1})."""
    cols = _columns(inputs)
    period = plant.period_nd
    gamma, g_prev, g_next = plant.columns(cols)
    if plant.source == "cycle_average":
        g_prev = g_next = None
    f, g = ctl.delayed_model(plant.phi, gamma, delay, g_prev, g_next)
    q, r = _weights(len(inputs))
    q_aug = np.zeros((len(f), len(f)))
    q_aug[:4, :4] = q * period
    k_aug, _, _ = ctl.dlqr(f, g, q_aug, r * period * input_weight_scale)
    controller = ctl.SampledController.from_augmented(k_aug, 4, delay)
    radii = tuple(ctl.spectral_radius(ctl.sampled_closed_loop(plant.phi, gamma, controller, d, g_prev, g_next))
                  for d in range(MAX_CHECKED_DELAY + 1))
    z = np.linalg.eigvals(ctl.sampled_closed_loop(plant.phi, gamma, controller, delay, g_prev, g_next))
    z = z[np.argsort(-np.abs(z))]
    nonzero = z[np.abs(z) > 1e-8]
    return SampledDesign(tuple(inputs), delay, input_weight_scale, controller, z,
                         np.log(nonzero.astype(complex)) / period, radii[delay], radii,
                         tuple(d for d, rho in enumerate(radii) if rho < 1.0), plant.source)


def control_study(analysis: HoverAnalysis, design: str = "paper", delay_wingbeats: int = 1,
                  input_weight_scale: float = 1.0, plant: ctl.WingbeatPlant | None = None) -> ControlStudy:
    """The study of ``analysis``; the sampled loop on ``plant`` (None: the cycle-average map of
    the analysis' A and B, control.cycle_average_plant)."""
    if design not in DESIGNS:
        raise ValueError(f"design must be one of {', '.join(DESIGNS)}, got {design!r}")
    if not isinstance(delay_wingbeats, int) or delay_wingbeats < 0:
        raise ValueError(f"delay_wingbeats must be an integer >= 0, got {delay_wingbeats!r}")
    if not (math.isfinite(input_weight_scale) and input_weight_scale > 0.0):
        raise ValueError(f"input_weight_scale must be finite and > 0, got {input_weight_scale!r}")
    if not analysis.ok or analysis.control is None:
        raise ControlDesignError(f"no control design for {analysis.insect.name}: {analysis.error}")
    scales = analysis.scales
    a = analysis.eigen.system_matrix_nd
    b = analysis.input_matrix_nd
    period = scales.wingbeat_period_nd
    reach = ctl.pbh(a, b)
    rows = []
    for m in analysis.eigen.modes:
        best = min(reach, key=lambda r: abs(r.eigenvalue - m.eigenvalue_uc))
        rows.append(ModeReachRow(m.number, m.kind, m.eigenvalue_uc, best.cosines, best.reached))
    order = [min(range(len(reach)), key=lambda i: abs(reach[i].eigenvalue - m.eigenvalue_uc))
             for m in analysis.eigen.modes]
    sets = tuple(ctl.InputSetReach(s.inputs, s.rank, s.controllable, tuple(s.modes_reached[i] for i in order))
                 for s in ctl.controllability_table(a, b, CONTROL_NAMES))
    if design == "paper":
        continuous = tuple(paper_design(a, b, scales, period, p, h) for p, h in PAPER_PAIRS)
    else:
        continuous = (lqr_design(a, b, scales, period),)
    plant = ctl.cycle_average_plant(a, b, period) if plant is None else plant
    sampled = sampled_design(plant, continuous[0].inputs, delay_wingbeats, input_weight_scale)
    return ControlStudy(analysis.insect.name, CONTROL_NAMES, period, a, b, input_matrix_si(b, scales),
                        tuple(rows), sets, design, continuous, sampled)


# ---------------------------------------------------------------- JSON

def _num(x):
    x = float(x)
    return x if math.isfinite(x) else None


def _pair(z) -> list:
    return [float(np.real(z)), float(np.imag(z))]


def _matrix(m) -> list:
    return [[float(x) for x in row] for row in np.asarray(m)]


def _loop_json(lm: ctl.LoopMargins, period: float) -> dict:
    return {"loop": lm.loop, "gain_margin_lower": _num(lm.gain_margin_lower),
            "gain_margin_upper": _num(lm.gain_margin_upper), "phase_margin_deg": _num(lm.phase_margin_deg),
            "crossover_Uc": _num(lm.crossover_uc), "delay_margin_Uc": _num(lm.delay_margin_uc),
            "delay_margin_wingbeats": _num(lm.delay_margin_uc / period)}


def study_to_json(study: ControlStudy) -> dict:
    period = study.wingbeat_period_uc
    s = study.sampled
    return {
        "insect": study.insect,
        "inputs": list(study.input_names),
        "wingbeat_period_Uc": period,
        "A_nd": _matrix(study.a_nd),
        "B_nd": _matrix(study.b_nd),
        "B_si": _matrix(study.b_si),
        "modes_reached": [{"mode": m.mode_number, "kind": m.kind, "eigenvalue_Uc": _pair(m.eigenvalue_uc),
                           "pbh_cosine": dict(zip(study.input_names, m.cosines)),
                           "reached": dict(zip(study.input_names, m.reached))} for m in study.modes],
        "input_sets": [{"inputs": list(r.inputs), "ctrb_rank": r.rank, "controllable": r.controllable,
                        "modes_reached": [bool(x) for x in r.modes_reached]} for r in study.sets],
        "sun_wang_comparison": [{"sun_wang": a, "ours": b, "agrees": bool(c)} for a, b, c in study.comparisons()],
        "design": study.design,
        "continuous_designs": [{
            "name": d.name, "inputs": list(d.inputs), "gain": _matrix(d.gain),
            "gain_layout": "u = -K x, rows inputs (rad), columns (u+, w+, q+, theta)",
            "cost": d.cost, "cost_full_state_lqr": d.cost_full_lqr,
            "closed_loop": eigen_to_json(d.closed_loop),
            "loops": [_loop_json(lm, period) for lm in d.loops],
            "delay_margin_Uc": _num(d.delay_margin_uc),
            "delay_margin_wingbeats": _num(d.delay_margin_wingbeats),
            "sampled_once_per_wingbeat_tolerated_delays": list(d.sampled_tolerated_delays),
        } for d in study.continuous],
        "sampled_design": {
            "inputs": list(s.inputs), "delay_wingbeats": s.delay_wingbeats, "plant": s.plant,
            "input_weight_scale": s.input_weight_scale,
            "gain_state": _matrix(s.controller.k_state),
            "gain_past_inputs": [_matrix(k) for k in s.controller.k_inputs],
            "gain_layout": "u_k = -K_x x_{k-D} - sum_i K_i u_{k-M+i}, i = 0..M-1 (M = D, or D + 1 "
                           "on the wingbeat plant)",
            "eigenvalues_per_wingbeat": [_pair(z) for z in s.eigenvalues_z],
            "eigenvalues_equivalent_Uc": [_pair(z) for z in s.eigenvalues_equivalent_uc],
            "spectral_radius": s.spectral_radius, "stable": s.stable,
            "spectral_radius_per_actual_delay": list(s.radius_per_delay),
            "tolerated_delays_wingbeats": list(s.tolerated_delays),
        },
    }
