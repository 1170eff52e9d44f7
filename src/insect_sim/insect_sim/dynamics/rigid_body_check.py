"""Disturbance responses from the periodic orbit, identification of A from them, and the direct
test of the paper's rigid-body assumption (§2.2, §3.3): eigenvalues of A identified from the
wingbeat-resolved body + wing dynamics against those of A from the cycle-averaged derivatives.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from insect_aero.insects import InsectParams
from insect_stability.derivatives import compute_derivatives
from insect_stability.identification import (identify_equation_error,
                                             identify_stroboscopic, match_eigenvalues,
                                             sort_eigenvalues, system_matrix_from_derivatives)
from insect_stability.trim import solve_trim

from insect_sim.dynamics.disturbances import apply_disturbance
from insect_sim.dynamics.body_wing import BodyWingSystem, make_system
from insect_sim.dynamics.orbit import PeriodicOrbit, find_periodic_orbit, scheme_strategy
from insect_sim.dynamics.paper_loads import check_aero, with_load_model
from insect_sim.dynamics.stepper import DEFAULT_LOAD_STRATEGY, Progress, simulate

#: initial disturbances of the identification runs (non-dimensional; well inside the linear range)
ID_AMPLITUDE_ND = 1e-5


def derivative_matrix(insect: InsectParams, trim=None):
    """A of paper Eq. 28 from the blade-element derivatives (linear_model is used if present)."""
    from insect_aero.nondim import reference_scales
    trim = trim if trim is not None else solve_trim(insect).require()
    d = compute_derivatives(insect, trim).derivatives
    sc = reference_scales(insect)
    try:   # the eigen-analysis module of another engineer, when it exists
        from insect_stability import linear_model  # noqa: F401
        a = linear_model.system_matrix(d, sc)     # type: ignore[attr-defined]
    except Exception:  # noqa: BLE001 - absent or different API: Eq. 28 directly
        a = system_matrix_from_derivatives(d, sc.mass_nd, sc.inertia_nd, sc.gravity_nd)
    return np.asarray(a, float), d


def responses(system: BodyWingSystem, orbit: PeriodicOrbit, disturbances: list[dict],
              wingbeats: float, scheme: str = "coupled", load_mode: str = DEFAULT_LOAD_STRATEGY,
              progress: Progress | None = None):
    """Runs from the orbit's phase-0 state with each disturbance applied at step 0 (batched)."""
    y0s = np.array([apply_disturbance(system, orbit.state0, 0.0, **d) for d in disturbances])
    return simulate(system, y0s.T, wingbeats=wingbeats, strategy=scheme_strategy(scheme, load_mode),
                    reference_nd=orbit.reference_nd, progress=progress)


@dataclass(frozen=True)
class RigidBodyTest:
    insect: str
    wingbeat_frequency_hz: float
    wingbeats: float
    orbit: PeriodicOrbit
    a_derivatives_nd: np.ndarray
    eig_derivatives_nd: np.ndarray
    identified: dict            # method -> IdentificationResult
    eig_floquet_nd: np.ndarray  # from the shooting Jacobian (exact linearisation, no fit)
    scales: object
    statuses: list
    #: "blade_element", or "paper_derivatives" (then A and the reference eigenvalues are the paper's Table 3 ones)
    aero: str = "blade_element"
    inflow_label: str = "none"

    def comparison(self) -> dict:
        sc = self.scales
        ref = sort_eigenvalues(self.eig_derivatives_nd)
        out = {}
        methods = dict(self.identified)
        for name, ev in [(m, r.eigenvalues_nd) for m, r in methods.items()] + [("floquet-jacobian", self.eig_floquet_nd)]:
            matched, rel = match_eigenvalues(ref, ev)
            out[name] = {"eigenvalues_nd": matched, "eigenvalues_n": matched * (1.0 / (sc.time_s * sc.wingbeat_frequency_hz)),
                         "relative_difference": rel, "max_relative_difference": float(np.max(rel))}
        return out


def rigid_body_test(insect: InsectParams, steps_per_wingbeat: int = 64, scheme: str = "coupled",
                    load_mode: str = DEFAULT_LOAD_STRATEGY, wingbeats: float | None = None,
                    amplitude_nd: float = ID_AMPLITUDE_ND,
                    progress: Callable[[str], None] | None = None, aero: str = "blade_element",
                    paper_name: str | None = None, inflow=None) -> RigidBodyTest:
    """The direct test for one insect; ``progress(message)``, if given, is told each stage and
    every 20th wingbeat of the response runs. ``aero="paper_derivatives"``: the loads of
    ``paper_loads`` with the paper's Table 3 for ``paper_name`` (default: the insect's name),
    and A from Table 3 as the reference. ``inflow`` (an ``insect_aero.inflow.InflowModel``,
    uniform only): trim, derivatives and the simulated loads with that induced velocity."""
    say = progress if progress is not None else (lambda message: None)
    active = inflow is not None and inflow.active
    if active and aero == "paper_derivatives":
        raise ValueError("paper_derivatives takes the paper's derivatives as they are: no --inflow with it")
    check_aero(aero, paper_name or insect.name)
    trim = (solve_trim(insect, inflow=inflow) if active else solve_trim(insect)).require()
    system = make_system(insect, trim.kinematics, steps_per_wingbeat)
    sc = system.scales
    if aero == "paper_derivatives":
        say(f"{insect.name}: shooting for the blade-element orbit (the periodic part of the loads)")
    system = with_load_model(system, trim, aero, paper_name, scheme, load_mode)
    a_der = reference_matrix(insect, trim, aero, paper_name)
    ev_der = np.linalg.eigvals(a_der)
    say(f"{insect.name}: trim and derivatives done; shooting for the periodic orbit ({aero})")
    orbit = find_periodic_orbit(system, scheme=scheme, load_mode=load_mode)
    ev_f = np.linalg.eigvals(orbit.a_floquet_nd)
    if wingbeats is None:
        # long enough for the slow modes, short enough that the unstable one stays linear
        growth = max(float(np.max(np.real(ev_der))), float(np.max(np.real(ev_f))), 1e-6)
        growth_per_wb = growth * sc.wingbeat_period_nd
        wingbeats = float(np.clip(math.floor(math.log(100.0) / growth_per_wb), 10, 60))
    a = amplitude_nd
    # +- pairs: the odd part (r(+a) - r(-a)) / 2 of each response cancels the even-order
    # (quadratic) nonlinearity, e.g. Z ~ u^2, which otherwise leaks into the slow heave mode
    names = ("du_nd", "dw_nd", "dq_nd", "dtheta_rad")
    dists = [{k: a} for k in names] + [{k: -a} for k in names]
    say(f"{insect.name}: 8 disturbance runs (+-) of {wingbeats:g} wingbeats ({scheme})")

    def each_wingbeat(done: int, total: int) -> None:
        if done % 20 == 0:
            say(f"  {scheme}: wingbeat {done}/{total}")
    runs = responses(system, orbit, dists, wingbeats, scheme, load_mode,
                     None if progress is None else each_wingbeat)
    n = steps_per_wingbeat
    m = min(r.deviation_nd.shape[0] for r in runs)
    dev = [0.5 * (runs[i].deviation_nd[:m] - runs[i + 4].deviation_nd[:m]) for i in range(4)]
    strobe = identify_stroboscopic([d[::n] for d in dev], sc.wingbeat_period_nd)
    eqerr = identify_equation_error(dev, n, sc.wingbeat_period_nd)
    return RigidBodyTest(insect.name, insect.wingbeat_frequency_hz, wingbeats, orbit, a_der, ev_der,
                         {"stroboscopic": strobe, "equation-error": eqerr}, ev_f, sc,
                         [r.status for r in runs], aero, inflow.label if active else "none")


def reference_matrix(insect: InsectParams, trim, aero: str = "blade_element", paper_name: str | None = None) -> np.ndarray:
    """A (Eq. 28, U/c) that an identification of the simulated model is compared with: the
    paper's (Table 3) for ``paper_derivatives``, else the blade-element derivatives' at ``trim``
    (with its inflow). Used by ``identify``, ``simulate`` and the estimator node."""
    if aero == "paper_derivatives":
        from insect_aero.nondim import reference_scales
        return paper_system_matrix(paper_name or insect.name, reference_scales(insect))
    return derivative_matrix(insect, trim)[0]


def paper_system_matrix(paper_name: str, scales) -> np.ndarray:
    """A of Eq. 28 from the paper's Table 3 (the same construction as :func:`derivative_matrix`)."""
    from insect_stability import linear_model
    from insect_stability.paper import paper_derivatives
    return np.asarray(linear_model.system_matrix(paper_derivatives(paper_name), scales), float)
