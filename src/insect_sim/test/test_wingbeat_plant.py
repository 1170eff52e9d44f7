"""The design plant from the wingbeat-resolved simulation (insect_sim.dynamics.wingbeat_plant):

- Phi is the orbit's monodromy matrix: its Floquet exponents equal those of the shooting
  (insect_sim.dynamics.orbit, a different code path: the batched open-loop stepper);
- the Gammas predict a blended input pulse's response over five wingbeats, run by a separate
  loop on :func:`insect_aero.kinematics.controlled_wing_angles` at the absolute times;
- the central differences have settled at the chosen steps (the linearity check);
- the plant is the same to the bit when built twice (the node builds it as in-process).
"""

from __future__ import annotations

import numpy as np
import pytest

from insect_aero.kinematics import ControlInputs, controlled_wing_angles
from insect_sim.dynamics.closed_loop import model_aero_sample
from insect_sim.dynamics.orbit import find_periodic_orbit
from insect_sim.dynamics.stepper import advance, kinematics_time_s
from insect_sim.dynamics.wingbeat_plant import (INPUT_STEP_RAD, STATE_STEP_ND, simulation_plant, step_convergence,
                                                wingbeat_plant)
from insect_sim.graph.sim_setup import build_setup

SPW = 32


@pytest.fixture(scope="module")
def hoverfly():
    system = build_setup("hoverfly", SPW, "midpoint").system
    orbit = find_periodic_orbit(system, scheme="coupled", load_mode="midpoint")
    return system, orbit, wingbeat_plant(system, orbit, "midpoint")


def test_phi_is_the_monodromy_matrix_of_the_orbit(hoverfly):
    system, orbit, plant = hoverfly
    period = plant.period_nd
    ours = np.log(np.linalg.eigvals(plant.phi).astype(complex)) / period
    floquet = np.log(orbit.floquet_multipliers.astype(complex)) / period
    # both are central differences of the same map (steps 1e-5 and 1e-6; truncation and
    # round-off ~1e-11 relative on Phi, measured 2e-11): the exponents agree to 3e-11 .. 1.2e-10
    # (measured); 1e-8 leaves room for another machine's rounding
    for z in floquet:
        assert np.min(np.abs(ours - z)) < 1e-8 * abs(z)
    assert np.max(np.abs(plant.phi - orbit.monodromy_nd)) < 1e-8 * np.max(np.abs(orbit.monodromy_nd))


def _pulse_response(system, orbit, pulse: np.ndarray, at: int, wingbeats: int) -> np.ndarray:
    """Stroboscopic deviations x_0..x_W with the control ``pulse`` on wingbeat ``at`` only (zero
    elsewhere), the angles of every step from controlled_wing_angles at the run's own times."""
    n = system.steps_per_wingbeat
    controls = [ControlInputs()] * (wingbeats + 2)
    controls[at] = ControlInputs.from_array(pulse)
    period = system.kinematics.period_s
    y = np.array(orbit.samples[0], dtype=float)
    x = [system.scales.state_to_nd(y) - orbit.samples_nd[0]]
    for k in range(wingbeats * n):
        t = kinematics_time_s(system, k % n, "midpoint") + (k // n) * period
        angles = controlled_wing_angles(system.kinematics, controls, np.array([t]))
        y = advance(system, y, model_aero_sample(system, angles, y, k, "midpoint"), k * system.dt_s, system.dt_s)
        if (k + 1) % n == 0:
            x.append(system.scales.state_to_nd(y) - orbit.samples_nd[0])
    return np.array(x)


@pytest.mark.parametrize("column", [0, 1, 3])
def test_gammas_predict_a_blended_pulse(hoverfly, column):
    """A pulse on wingbeat 2 is felt over wingbeats 1 (Gamma_next), 2 (Gamma), 3 (Gamma_prev),
    then decays with Phi: the linear model's response against central differences of the
    simulated pulse (+-1e-4 rad)."""
    system, orbit, plant = hoverfly
    h = 1e-4
    e = np.zeros(4)
    e[column] = h
    sim = (_pulse_response(system, orbit, e, 2, 6) - _pulse_response(system, orbit, -e, 2, 6)) / (2 * h)
    lin = [np.zeros(4)]
    u = lambda k: 1.0 if k == 2 else 0.0     # noqa: E731
    for k in range(6):
        lin.append(plant.phi @ lin[-1] + plant.gamma_prev[:, column] * u(k - 1) + plant.gamma[:, column] * u(k)
                   + plant.gamma_next[:, column] * u(k + 1))
    lin = np.array(lin)
    assert np.all(lin[:2] == 0.0) and np.all(sim[:2] == 0.0)   # nothing before the blend reaches wingbeat 1
    # measured: 2e-9 .. 1e-8 of the response (the O(h^2) of the pulse's central difference, and the
    # absolute times against the plant's reduced ones differing by rounding)
    assert np.max(np.abs(sim - lin)) < 1e-6 * np.max(np.abs(lin))
    # the blend is not a step: the neighbours' share is not small (measured 14-31 % for these
    # inputs; 1 % for dalpha1, not checked here)
    assert np.linalg.norm(plant.gamma_prev[:, column] + plant.gamma_next[:, column]) > 0.05 * np.linalg.norm(
        plant.gamma[:, column])


def test_central_differences_have_settled_at_the_chosen_steps(hoverfly):
    system, orbit, _ = hoverfly
    rows = {h: (d_phi, d_gamma) for h, d_phi, d_gamma in step_convergence(system, orbit, "midpoint",
                                                                        (1e-3, 1e-4, 1e-5, 1e-6))}
    # truncation O(h^2): a tenth of the step, a hundredth of the change (measured 1.9e-7, 1.9e-9)
    assert rows[1e-4][0] < 0.02 * rows[1e-3][0] and rows[1e-4][1] < 0.02 * rows[1e-3][1]
    # at the chosen steps the plant moves by < 1e-9 of its size when the step is cut tenfold
    # (measured 2e-11 for Phi, 1.4e-10 for the Gammas; round-off grows below)
    assert STATE_STEP_ND == INPUT_STEP_RAD == 1e-5
    assert rows[1e-5][0] < 1e-9 and rows[1e-5][1] < 1e-9


def test_the_plant_is_the_same_to_the_bit_when_built_again(hoverfly):
    system, _, plant = hoverfly
    again = simulation_plant("wingbeat", build_setup("hoverfly", SPW, "midpoint").system, "midpoint")
    for field in ("phi", "gamma", "gamma_prev", "gamma_next"):
        assert np.array_equal(getattr(plant, field), getattr(again, field)), field
    assert simulation_plant("cycle_average", system, "midpoint") is None
