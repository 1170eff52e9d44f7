"""Hovering trim (paper §2.6, §3.1): alpha_d, alpha_u and the mean stroke angle phi_bar such that
the cycle-mean vertical force equals the weight and the mean horizontal force and pitching moment
vanish:  C_L = C_G,  C_H = 0,  C_M = 0  (Eq. 24).

Solved as a 3x3 non-linear system with scipy's hybrid Powell method from a physiological start,
then retried from a small grid of starts; a root outside the physical range (angles of attack in
(0, 90) deg, |phi_bar| < 60 deg) or with residuals above the tolerances is reported as a failure
(``TrimResult.success`` False with a message), never returned as a trim.

With an inflow model (``insect_aero.inflow``) the wings see the induced velocity. At a hovering
trim the mean force is (0, 0, -W) by the trim conditions themselves, so the disk thrust is
W cos beta and the trim's induced velocity is known before the solve
(``trim_induced_velocity_m_s``); the 3x3 system is solved at it, and the momentum balance at the
solution is recomputed from the blade-element thrust and reported (``inflow_residual_n``).
The ``local`` model's cell field depends on how the trim distributes the thrust over the disk:
the trim is solved at a frozen field, the field re-solved at that trim (from the previous field),
and the two repeated until the field changes by less than LOCAL_FIELD_TOLERANCE of its largest
value (a fixed point; 3-6 rounds for the five insects).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import root

from insect_aero.blade_element import WingModel, wing_model
from insect_aero.cycle_means import DEFAULT_PHASES, mean_coefficients
from insect_aero.inflow import NO_INFLOW, InflowModel, actuator_disk, mean_loads, trim_induced_velocity_m_s
from insect_aero.insects import InsectParams
from insect_aero.kinematics import WingKinematicsParams, kinematics_for
from insect_aero.nondim import ReferenceScales, reference_scales

#: The paper's §3.1 tolerances: |C_L - C_G| < 0.03, |C_H| < 0.01, |C_M| < 0.01. We solve far
#: tighter (the residuals are reported) and accept only below these.
PAPER_TOLERANCES = (0.03, 0.01, 0.01)
SOLVER_TOLERANCE = 1e-10


class TrimError(RuntimeError):
    """No hovering trim exists (or none was found) for the insect."""


@dataclass(frozen=True)
class TrimResult:
    insect: str
    alpha_down_rad: float
    alpha_up_rad: float
    mean_stroke_rad: float
    residuals: tuple[float, float, float]   # (C_L - C_G, C_H, C_M)
    weight_coefficient: float               # C_G
    success: bool
    message: str
    kinematics: WingKinematicsParams
    inflow: InflowModel = NO_INFLOW
    induced_velocity_m_s: float = 0.0       # uniform induced velocity at trim (0 for "none")
    inflow_residual_n: float = 0.0          # blade-element disk thrust - momentum thrust at trim
    #: ``local``: the cell field v_ij (S, J) at trim (induced_velocity_m_s is its disk mean)
    induced_field_m_s: np.ndarray | None = None

    @property
    def inflow_state(self):
        """The frozen induced velocity to hand to ``inflow.mean_loads``: the cell field for
        ``local``, the uniform value otherwise."""
        return self.induced_field_m_s if self.induced_field_m_s is not None else self.induced_velocity_m_s

    @property
    def alpha_down_deg(self) -> float:
        return math.degrees(self.alpha_down_rad)

    @property
    def alpha_up_deg(self) -> float:
        return math.degrees(self.alpha_up_rad)

    @property
    def mean_stroke_deg(self) -> float:
        return math.degrees(self.mean_stroke_rad)

    def require(self) -> "TrimResult":
        """Return self, or raise :class:`TrimError` with the solver's message."""
        if not self.success:
            raise TrimError(self.message)
        return self


def _residuals(model: WingModel, insect: InsectParams, scales: ReferenceScales,
               x: np.ndarray, n_phase: int, inflow: InflowModel, induced_m_s) -> np.ndarray:
    kin = kinematics_for(insect, x[0], x[1], x[2])
    if inflow.active:
        mc = mean_loads(inflow, insect, model, kin, scales, n_phase=n_phase, induced_m_s=induced_m_s)[0].total
    else:
        mc = mean_coefficients(model, kin, scales, n_phase=n_phase)
    return np.array([mc.lift - scales.weight_coefficient, mc.horizontal, mc.m_nd])


def _physical(x: np.ndarray) -> bool:
    return (0.0 < x[0] < math.pi / 2) and (0.0 < x[1] < math.pi / 2) and abs(x[2]) < math.radians(60.0)


STARTS = ((30.0, 30.0, 0.0), (20.0, 40.0, 5.0), (45.0, 45.0, -5.0), (15.0, 15.0, 10.0), (60.0, 60.0, 0.0))
LOCAL_TRIM_ROUNDS = 30
LOCAL_FIELD_TOLERANCE = 1e-9


def solve_trim(insect: InsectParams, model: WingModel | None = None,
               n_phase: int = DEFAULT_PHASES, inflow: InflowModel = NO_INFLOW) -> TrimResult:
    model = model if model is not None else wing_model(insect)
    scales = reference_scales(insect)
    induced = 0.0
    if inflow.active:
        # the disk area and normal do not depend on the trim unknowns
        disk = actuator_disk(insect, kinematics_for(insect, 0.5, 0.5, 0.0), inflow.induced_power_factor)
        induced = trim_induced_velocity_m_s(insect, disk)
    best = _best_root(model, insect, scales, n_phase, inflow, induced, STARTS)
    field = None
    if inflow.name == "local":
        field = induced                 # the uniform value in every cell to start
        for _round in range(LOCAL_TRIM_ROUNDS):
            kin = kinematics_for(insect, *(float(v) for v in best[0]))
            new = mean_loads(inflow, insect, model, kin, scales, n_phase=n_phase, start_m_s=field)[1].field_m_s
            change = float(np.max(np.abs(new - field)))
            field = new
            previous = tuple(np.degrees(best[0]))
            best = _best_root(model, insect, scales, n_phase, inflow, field, (previous,) + STARTS)
            if change <= LOCAL_FIELD_TOLERANCE * float(np.max(np.abs(field))):
                break
        else:
            best = (best[0], best[1], False, f"local inflow field not converged after {LOCAL_TRIM_ROUNDS} rounds "
                    f"(last change {change:.3g} m/s)", best[3])
        induced = field
    x, res, ok, message, _kin = best
    if ok:
        message = "trim found"
    else:
        message = (f"no hovering trim for {insect.name}: best residuals (C_L-C_G, C_H, C_M) = "
                   f"({res[0]:+.3g}, {res[1]:+.3g}, {res[2]:+.3g}) at alpha_d={math.degrees(x[0]):.1f} deg, "
                   f"alpha_u={math.degrees(x[1]):.1f} deg, phi_bar={math.degrees(x[2]):.1f} deg "
                   f"(solver: {' '.join(str(message).split())})")
    kin = kinematics_for(insect, float(x[0]), float(x[1]), float(x[2]))
    momentum_residual = 0.0
    mean_induced = float(induced) if field is None else 0.0
    if inflow.active:
        solution = mean_loads(inflow, insect, model, kin, scales, n_phase=n_phase, induced_m_s=induced)[1]
        momentum_residual = float(solution.residual_n)
        mean_induced = solution.induced_velocity_m_s
    return TrimResult(insect.name, float(x[0]), float(x[1]), float(x[2]),
                      tuple(float(r) for r in res), scales.weight_coefficient, ok, message, kin,
                      inflow, float(mean_induced), momentum_residual, field)


def _best_root(model: WingModel, insect: InsectParams, scales: ReferenceScales, n_phase: int,
               inflow: InflowModel, induced, starts) -> tuple:
    """(x, residuals, ok, message, kinematics) of the best root of the 3x3 system over ``starts``
    (degrees), at the frozen induced velocity ``induced``."""
    best = None
    for a_d, a_u, phi in starts:
        x0 = np.radians([a_d, a_u, phi])
        sol = root(lambda x: _residuals(model, insect, scales, x, n_phase, inflow, induced), x0, method="hybr",
                   options={"xtol": SOLVER_TOLERANCE})
        res = _residuals(model, insect, scales, sol.x, n_phase, inflow, induced)
        ok = _physical(sol.x) and all(abs(r) < tol for r, tol in zip(res, PAPER_TOLERANCES))
        if best is None or (ok and not best[2]) or (ok == best[2] and np.max(np.abs(res)) < np.max(np.abs(best[1]))):
            best = (sol.x, res, ok, sol.message)
        if ok and np.max(np.abs(res)) < 1e-8:
            break
    x = best[0]
    return best + (kinematics_for(insect, float(x[0]), float(x[1]), float(x[2])),)
