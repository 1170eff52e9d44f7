"""Controllability and design tools (insect_stability.control) on textbook cases with known
answers, and on the insects: B's eigen-structure, the designed closed loops, the delay margin as
a root of the delayed characteristic equation, and the sampled delayed loop against a step-by-step
simulation of the discrete map."""

import math

import numpy as np
import pytest

from insect_aero.kinematics import CONTROL_NAMES
from insect_stability import control as ctl
from insect_stability.analysis import analyse_insect
from insect_stability.control_design import PAPER_PAIRS, control_study


@pytest.fixture(scope="module")
def hoverfly():
    return analyse_insect("hoverfly", with_paper_check=False)


@pytest.fixture(scope="module")
def dronefly():
    return analyse_insect("dronefly", with_paper_check=False)


# ---------------------------------------------------------------- textbook margins

def test_margins_of_a_type_one_loop():
    # L(s) = 1 / (s (s + 1)): |L(jw)| = 1 at w^2 = (sqrt 5 - 1)/2, PM = 90 - atan(w) deg,
    # delay margin PM / w; the gain margin is infinite (phase never reaches -180)
    a = np.array([[0.0, 1.0], [0.0, -1.0]])
    b = np.array([[0.0], [1.0]])
    k = np.array([[1.0, 0.0]])
    w = math.sqrt((math.sqrt(5) - 1) / 2)
    pm = 90.0 - math.degrees(math.atan(w))
    (lm,) = ctl.loop_margins(a, b, k, ["u"])
    assert lm.crossover_uc == pytest.approx(w, rel=1e-10)
    assert lm.phase_margin_deg == pytest.approx(pm, rel=1e-10)
    assert lm.delay_margin_uc == pytest.approx(math.radians(pm) / w, rel=1e-10)
    assert lm.gain_margin_upper == math.inf and lm.gain_margin_lower == 0.0
    tau, w_tau = ctl.delay_margin(a, b, k)
    assert tau == pytest.approx(math.radians(pm) / w, rel=1e-8) and w_tau == pytest.approx(w, rel=1e-8)


def test_gain_margin_of_a_third_order_lag():
    # L(s) = 2 / (s + 1)^3: phase -180 deg at w = sqrt 3, |L| = 2/8 there: GM = 4
    a = np.array([[-1.0, 1.0, 0.0], [0.0, -1.0, 1.0], [0.0, 0.0, -1.0]])
    b = np.array([[0.0], [0.0], [1.0]])
    k = np.array([[2.0, 0.0, 0.0]])
    (lm,) = ctl.loop_margins(a, b, k, ["u"])
    assert lm.gain_margin_upper == pytest.approx(4.0, rel=1e-9)
    w = math.sqrt(2 ** (2 / 3) - 1)
    assert lm.crossover_uc == pytest.approx(w, rel=1e-9)
    assert lm.phase_margin_deg == pytest.approx(180 - 3 * math.degrees(math.atan(w)), rel=1e-9)
    # and the closed loop at the margins: 4x the gain puts a root on the imaginary axis
    roots = np.linalg.eigvals(a - 4.0 * b @ k)
    assert np.max(roots.real) == pytest.approx(0.0, abs=1e-9)


def test_lower_gain_margin_of_an_open_loop_unstable_plant():
    # plant 1/(s - 1) with gain k: stable iff k > 1; with k = 3 the lower margin is 1/3
    a, b, k = np.array([[1.0]]), np.array([[1.0]]), np.array([[3.0]])
    (lm,) = ctl.loop_margins(a, b, k, ["u"])
    assert lm.gain_margin_lower == pytest.approx(1 / 3, rel=1e-12) and lm.gain_margin_upper == math.inf


# ---------------------------------------------------------------- B eigen-structure

@pytest.mark.parametrize("name", ["hoverfly", "dronefly", "hawkmoth"])
def test_single_input_rank_counts_the_modes_it_reaches(name):
    r = analyse_insect(name, with_paper_check=False)
    a, b = r.eigen.system_matrix_nd, r.input_matrix_nd
    modes = ctl.pbh(a, b)
    for j in range(b.shape[1]):
        reached = sum((2 if m.eigenvalue.imag != 0 else 1) for m in modes if m.reached[j])
        assert ctl.controllability_rank(a, b[:, [j]]) == reached, (name, CONTROL_NAMES[j])
    assert ctl.controllability_rank(a, b) == 4


def test_dronefly_heave_inputs_reach_only_the_heave_mode(dronefly):
    # fore-aft symmetric trim: w decouples from (u, q, theta); dPhi and dalpha1 move only Z,
    # dphibar and dalpha2 only X and M
    study = control_study(dronefly, "paper", 1)
    names = list(study.input_names)
    for m in study.modes:
        heave = m.kind == "slow_subsidence"
        for n in ("dPhi", "dalpha1"):
            assert m.reached[names.index(n)] == heave
        for n in ("dphibar", "dalpha2"):
            assert m.reached[names.index(n)] == (not heave)
    ranks = {s.inputs: s.rank for s in study.sets}
    assert ranks[("dPhi",)] == 1 and ranks[("dphibar",)] == 3 and ranks[("dPhi", "dphibar")] == 4


# ---------------------------------------------------------------- designs

def test_lqr_solves_the_riccati_equation_and_stabilises(hoverfly):
    a, b = hoverfly.eigen.system_matrix_nd, hoverfly.input_matrix_nd
    q, r = ctl.bryson_weights([0.05, 0.05, 0.05, 0.1], [math.radians(10)] * 4)
    k, s, e = ctl.lqr(a, b, q, r)
    residual = a.T @ s + s @ a - s @ b @ np.linalg.solve(r, b.T @ s) + q
    assert np.max(np.abs(residual)) < 1e-8 * np.max(np.abs(q))
    assert np.max(e.real) < 0 and np.allclose(np.sort_complex(e), np.sort_complex(np.linalg.eigvals(a - b @ k)))
    assert np.max(np.linalg.eigvals(a).real) > 0          # the open loop is unstable (mode 1)


def test_paper_structure_gains_are_structured_stable_and_locally_optimal(hoverfly):
    study = control_study(hoverfly, "paper", 1)
    a, b_all = study.a_nd, study.b_nd
    for d, (pitch, heave) in zip(study.continuous, PAPER_PAIRS):
        assert d.inputs == (pitch, heave)
        assert d.closed_loop.stable
        assert d.gain[0, 1] == 0.0 and np.all(d.gain[1, [0, 2, 3]] == 0.0)
        assert d.cost >= d.cost_full_lqr * (1 - 1e-9)
        b = b_all[:, [CONTROL_NAMES.index(pitch), CONTROL_NAMES.index(heave)]]
        q, r = ctl.bryson_weights([0.05, 0.05, 0.05, 0.1], [math.radians(10)] * 2)
        x0 = np.diag(np.square([0.05, 0.05, 0.05, 0.1]))
        for (i, j) in ((0, 0), (0, 2), (0, 3), (1, 1)):
            for f in (0.97, 1.03):
                k = d.gain.copy()
                k[i, j] *= f
                assert ctl.lqr_cost(a, b, k, q, r, x0) >= d.cost * (1 - 1e-9)


def test_delay_margin_puts_a_root_of_the_delayed_loop_on_the_imaginary_axis(hoverfly):
    study = control_study(hoverfly, "lqr", 1)
    (d,) = study.continuous
    a, b, k = study.a_nd, study.b_nd, d.gain
    tau, w = ctl.delay_margin(a, b, k)
    assert 0 < tau < math.inf
    m = 1j * w * np.eye(4) - a + b @ k * np.exp(-1j * w * tau)
    assert abs(np.linalg.det(m)) < 1e-9 * abs(np.linalg.det(1j * w * np.eye(4) - a + b @ k))
    # the per-loop delay margins are at least the common one (one loop delayed is no worse)
    assert min(lm.delay_margin_uc for lm in d.loops) >= tau * (1 - 1e-9)


# ---------------------------------------------------------------- the sampled, delayed loop

@pytest.mark.parametrize("delay", [0, 1, 2])
def test_sampled_delayed_design_against_a_simulation_of_the_discrete_map(hoverfly, delay):
    study = control_study(hoverfly, "lqr", delay)
    s = study.sampled
    assert s.stable and delay in s.tolerated_delays
    b = study.b_nd[:, [CONTROL_NAMES.index(n) for n in s.inputs]]
    phi, gamma = ctl.wingbeat_map(study.a_nd, b, study.wingbeat_period_uc)
    for actual in sorted({delay, delay + 1}):
        # step by step: the plant, the measurement actual wingbeats old, the controller's memory
        x = np.array([0.02, -0.01, 0.005, 0.05])
        states, inputs = [x], []
        n_steps = 400
        for k in range(n_steps):
            measured = states[max(k - actual, 0)] if k >= actual else np.zeros(4)
            past = [inputs[k - 1 - i] if k - 1 - i >= 0 else np.zeros(len(s.inputs))
                    for i in range(max(delay, 1))]
            u = s.controller.control(measured, past)
            inputs.append(u)
            states.append(phi @ states[-1] + gamma @ u)
        # the same run from the closed-loop transition matrix
        t = ctl.sampled_closed_loop(phi, gamma, s.controller, actual)
        xi = np.zeros(len(t))
        xi[:4] = states[0]
        # before the first measurement arrives the controller sees zeros: start the matrix run
        # at step `actual` from the simulated history
        k0 = actual
        xi = np.concatenate([np.concatenate([states[k0 - i] for i in range(actual + 1)]),
                             np.concatenate([inputs[k0 - 1 - i] if k0 - 1 - i >= 0 else np.zeros(len(s.inputs))
                                             for i in range(max(delay, 1))])])
        for k in range(k0, k0 + 50):
            xi = t @ xi
        assert xi[:4] == pytest.approx(states[k0 + 50], rel=1e-9, abs=1e-14)
        growth = np.linalg.norm(states[-1]) / np.linalg.norm(states[-101])
        rho = ctl.spectral_radius(t)
        assert growth ** (1 / 100) == pytest.approx(rho, rel=0.02)
        assert (rho < 1) == (actual in s.tolerated_delays)


def test_lower_gain_margin_of_the_pitch_loop_is_where_the_closed_loop_turns_unstable(hoverfly):
    study = control_study(hoverfly, "paper", 1)
    d = study.continuous[0]
    b = study.b_nd[:, [CONTROL_NAMES.index(n) for n in d.inputs]]
    (pitch,) = [lm for lm in d.loops if lm.loop == d.inputs[0]]
    assert 0 < pitch.gain_margin_lower < 1
    for factor, stable in ((1.01, True), (0.99, False)):
        k = d.gain.copy()
        k[0] *= pitch.gain_margin_lower * factor
        assert (np.max(np.linalg.eigvals(study.a_nd - b @ k).real) < 0) == stable


@pytest.mark.parametrize("delay", [1, 2])
def test_sampled_design_on_a_three_term_plant_against_a_simulation(hoverfly, delay):
    """The plant x_{k+1} = Phi x_k + Gamma_prev u_{k-1} + Gamma u_k + Gamma_next u_{k+1} (the
    wingbeat plant's form; here the cycle-average map with a fifth of Gamma moved to each
    neighbour): the design's closed loop (control.delayed_model, dlqr, sampled_closed_loop)
    against a step-by-step run, and the augmented model's F - G K against sampled_closed_loop."""
    from insect_stability.control_design import sampled_design
    ca = ctl.cycle_average_plant(hoverfly.eigen.system_matrix_nd, hoverfly.input_matrix_nd,
                                 hoverfly.scales.wingbeat_period_nd)
    plant = ctl.WingbeatPlant(ca.phi, 0.6 * ca.gamma, 0.2 * ca.gamma, 0.2 * ca.gamma, ca.period_nd, "wingbeat")
    s = sampled_design(plant, ("dphibar", "dPhi"), delay, 1.0)
    assert s.stable and s.plant == "wingbeat" and s.controller.memory == delay + 1
    g, gp, gn = plant.columns([CONTROL_NAMES.index(n) for n in s.inputs])
    f_aug, g_aug = ctl.delayed_model(plant.phi, g, delay, gp, gn)
    k_aug = np.hstack([s.controller.k_state, *s.controller.k_inputs])
    z_aug = np.sort_complex(np.linalg.eigvals(f_aug - g_aug @ k_aug))
    t = ctl.sampled_closed_loop(plant.phi, g, s.controller, delay, gp, gn)
    z = np.linalg.eigvals(t)
    # the roots that matter (|z| > 0.01; near zero both have clusters of roots from the
    # memories, defective and so ill-conditioned)
    for root in z_aug[np.abs(z_aug) > 0.01]:
        assert np.min(np.abs(z - root)) < 1e-9
    for actual in (delay, delay + 1):
        t = ctl.sampled_closed_loop(plant.phi, g, s.controller, actual, gp, gn)
        m = s.controller.memory
        x = [np.array([0.02, -0.01, 0.005, 0.05])]
        u = {k: np.zeros(2) for k in range(-m - 1, actual + 1)}   # inputs before the first measurement

        def law(k):              # u_k from x_{k-actual} and u_{k-m} .. u_{k-1}
            return s.controller.control(x[k - actual], [u[k - 1 - i] for i in range(m)])
        for k in range(120):
            if k + 1 - actual >= 0 and k + 1 not in u:
                u[k + 1] = law(k + 1)
            x.append(plant.phi @ x[k] + gp @ u[k - 1] + g @ u[k] + gn @ u[k + 1])
            if k + 1 >= actual and k + 1 not in u:
                u[k + 1] = law(k + 1)
        k0 = actual + 2
        xi = np.concatenate([*(x[k0 - i] for i in range(actual + 1)), *(u[k0 - 1 - i] for i in range(m))])
        for _ in range(50):
            xi = t @ xi
        assert xi[:4] == pytest.approx(x[k0 + 50], rel=1e-9, abs=1e-14)
