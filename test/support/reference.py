"""The in-process run a bus run must reproduce: the library calls of the kinematics, aero and
dynamics nodes, with the same scripted disturbances (the dynamics node's ``disturbance_script``)."""

from __future__ import annotations

import numpy as np

from insect_aero.kinematics import wing_angles
from insect_sim.dynamics.disturbance_requests import DisturbanceLimits, apply_request, parse_request
from insect_sim.dynamics.orbit import find_periodic_orbit
from insect_sim.dynamics.stepper import advance, aero_sample, kinematics_time_s
from insect_sim.graph.sim_setup import build_setup


def in_process_states(insect: str, steps_per_wingbeat: int, steps: int, script) -> np.ndarray:
    """(steps + 1, 6) states u, w, q, theta, x, z of steps 0 .. steps."""
    setup = build_setup(insect, steps_per_wingbeat, "midpoint")
    system = setup.system
    orbit = find_periodic_orbit(system, scheme="coupled", load_mode="midpoint")
    limits = DisturbanceLimits()
    due = {e["at_step"]: parse_request(list(e["values"]), list(e["values"].values()), limits, system,
                                       e["at_step"] * system.dt_s) for e in script}
    y = np.array(orbit.samples[0], dtype=float)
    out = []
    dt = system.dt_s
    for k in range(steps + 1):
        if k in due:
            y = apply_request(system, y, k * dt, due[k], orbit.samples[k % steps_per_wingbeat])
        out.append(y.copy())
        if k == steps:
            break
        angles = wing_angles(system.kinematics, kinematics_time_s(system, k, "midpoint"))
        y = advance(system, y, aero_sample(system, angles, y, breakdown=False), k * dt, dt)
    return np.array(out)
