"""The design plant of the flight controller from the wingbeat-resolved simulation itself: the
once-per-wingbeat (stroboscopic, phase 0) map of the simulated insect linearised about its
periodic orbit, with the control inputs as the kinematics blend them in (docs/control.md §5).

The transition over wingbeat k, from the deviation x_k at its first step to x_{k+1}, runs the
functions the nodes run (:func:`insect_sim.dynamics.closed_loop.controlled_wingbeat_angles`,
:func:`insect_sim.dynamics.closed_loop.model_aero_sample` (the aero node's loads under the
graph's load model), :func:`insect_sim.dynamics.stepper.advance`,
the steps of :func:`insect_sim.dynamics.closed_loop.run_closed_loop`). Its angles feel the
controls of three wingbeats: u_{k-1} over the first half of the pronation blend, u_k, and
u_{k+1} over the last half (insect_aero.kinematics.controlled_wing_angles), so

    x_{k+1} = Phi x_k + Gamma_prev u_{k-1} + Gamma u_k + Gamma_next u_{k+1}.

The four matrices are central differences of that transition about the orbit (x = 0, u = 0):
Phi in the non-dimensional states, the Gammas per rad of each of the four inputs. The step
sizes are ``STATE_STEP_ND`` and ``INPUT_STEP_RAD``; they sit where the measured central
differences settle (:func:`step_convergence`; docs/control.md §5: the O(h^2) truncation and
the round-off of the difference cross near 1e-5 .. 1e-4). Pure: no ROS; the flight-controller
node builds it at start-up with the same call, so it is the same to the bit as in-process.
"""

from __future__ import annotations

import numpy as np

from insect_aero.kinematics import ZERO_CONTROL, ControlInputs
from insect_stability.control import WingbeatPlant
from insect_stability.control_law import ControlLawError, check_plant

from .body_wing import BodyWingSystem
from .closed_loop import controlled_wingbeat_angles, model_aero_sample
from .orbit import PeriodicOrbit, find_periodic_orbit
from .stepper import advance

#: central-difference steps (non-dimensional state; rad of input), see :func:`step_convergence`
STATE_STEP_ND = 1e-5
INPUT_STEP_RAD = 1e-5


def wingbeat_transition(system: BodyWingSystem, orbit: PeriodicOrbit, strategy: str, x_nd,
                        controls: tuple[ControlInputs, ControlInputs, ControlInputs]) -> np.ndarray:
    """x_{k+1} (deviation from the orbit at phase 0, non-dimensional) from x_k = ``x_nd`` with
    ``controls`` = (u_{k-1}, u_k, u_{k+1}): one wingbeat of the closed-loop run's steps (as
    wingbeat 1 of :func:`run_closed_loop`, the law's output replaced by the given controls)."""
    n = system.steps_per_wingbeat
    sc = system.scales
    y = np.array(orbit.samples[0], dtype=float)
    y[:4] = y[:4] + sc.state_to_si(np.asarray(x_nd, float))
    beat = controlled_wingbeat_angles(system, 1, strategy, dict(zip((0, 1, 2), controls)))
    dt = system.dt_s
    for i in range(n):
        k = n + i
        y = advance(system, y, model_aero_sample(system, beat.at(i), y, k, strategy), k * dt, dt)
    return sc.state_to_nd(y) - orbit.samples_nd[0]


def _control(j: int, value: float) -> ControlInputs:
    u = np.zeros(4)
    u[j] = value
    return ControlInputs.from_array(u)


def wingbeat_plant(system: BodyWingSystem, orbit: PeriodicOrbit, strategy: str,
                   state_step_nd: float = STATE_STEP_ND, input_step_rad: float = INPUT_STEP_RAD) -> WingbeatPlant:
    """Phi, Gamma_prev, Gamma, Gamma_next by central differences of :func:`wingbeat_transition`
    about the orbit (4 states x 2 + 4 inputs x 3 slots x 2 = 32 wingbeats simulated)."""
    zero = (ZERO_CONTROL,) * 3
    eye = np.eye(4)
    phi = np.column_stack([(wingbeat_transition(system, orbit, strategy, state_step_nd * eye[i], zero)
                            - wingbeat_transition(system, orbit, strategy, -state_step_nd * eye[i], zero))
                           / (2.0 * state_step_nd) for i in range(4)])
    gammas = []
    for slot in range(3):
        cols = []
        for j in range(4):
            plus, minus = list(zero), list(zero)
            plus[slot], minus[slot] = _control(j, input_step_rad), _control(j, -input_step_rad)
            cols.append((wingbeat_transition(system, orbit, strategy, np.zeros(4), tuple(plus))
                         - wingbeat_transition(system, orbit, strategy, np.zeros(4), tuple(minus)))
                        / (2.0 * input_step_rad))
        gammas.append(np.column_stack(cols))
    return WingbeatPlant(phi, gammas[1], gammas[0], gammas[2], system.period_s / system.scales.time_s,
                         "wingbeat")


def step_convergence(system: BodyWingSystem, orbit: PeriodicOrbit, strategy: str,
                     steps=(1e-3, 1e-4, 1e-5, 1e-6, 1e-7)) -> list[tuple[float, float, float]]:
    """The linearity check behind the step sizes: for each step h (used for the states and the
    inputs alike) the plant, and the largest change relative to the matrix norm between h and
    the next smaller one, for Phi and for the Gammas: [(h, rel change Phi, rel change Gammas)]."""
    plants = [wingbeat_plant(system, orbit, strategy, h, h) for h in steps]
    out = []
    for h, p, q in zip(steps, plants, plants[1:]):
        g1 = np.hstack([p.gamma_prev, p.gamma, p.gamma_next])
        g2 = np.hstack([q.gamma_prev, q.gamma, q.gamma_next])
        out.append((h, float(np.max(np.abs(p.phi - q.phi)) / np.max(np.abs(q.phi))),
                    float(np.max(np.abs(g1 - g2)) / np.max(np.abs(g2)))))
    return out


def simulation_plant(plant: str, system: BodyWingSystem, load_mode: str) -> WingbeatPlant | None:
    """The design plant ``plant`` (control_law.PLANTS) of the graph's simulation: "wingbeat":
    :func:`wingbeat_plant` about the periodic orbit the dynamics node finds (``system`` with its
    loads, the coupled scheme with ``load_mode``); "cycle_average": None (make_law then uses
    the derivatives' A and B)."""
    check_plant(plant)
    if plant == "cycle_average":
        return None
    orbit = find_periodic_orbit(system, scheme="coupled", load_mode=load_mode)
    if not orbit.converged:
        raise ControlLawError(f"no periodic orbit for the wingbeat plant: {orbit.message}")
    return wingbeat_plant(system, orbit, load_mode)
