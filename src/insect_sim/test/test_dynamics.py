"""Body + wing dynamics: prescribed-motion terms, conservation laws, convergence order,
coupled-vs-monolithic agreement, periodic orbit, disturbances and status (docs/dynamics.md)."""
import math

import numpy as np
import pytest

from insect_aero.insects import load_insect
from insect_aero.kinematics import wing_angles
from insect_stability.trim import solve_trim
from insect_sim.dynamics.disturbances import DisturbanceError, apply_disturbance, parse_disturbance
from insect_sim.dynamics.body_wing import make_system, momenta
from insect_sim.dynamics.orbit import find_periodic_orbit
from insect_sim.dynamics.trajectory import to_nd
from insect_sim.dynamics.stepper import (advance, aero_sample, load_sample_time, pair_loads, rhs, rk4_step, simulate,
                                         simulate_adaptive)


@pytest.fixture(scope="module")
def hoverfly():
    ins = load_insect("hoverfly")
    return ins, solve_trim(ins).require()


@pytest.fixture(scope="module")
def hawkmoth():
    ins = load_insect("hawkmoth")
    return ins, solve_trim(ins).require()


def test_wing_point_rates_match_finite_differences(hawkmoth):
    ins, trim = hawkmoth
    s = make_system(ins, trim.kinematics, 64)
    t = np.array([0.13, 0.41, 0.77]) * s.period_s
    h = 1e-6 * s.period_s
    f = s.terms_direct
    for name, dname in (("Sx", "Sdx"), ("Sz", "Sdz"), ("Sdx", "Sddx"), ("Sdz", "Sddz")):
        fd = (getattr(f(t + h), name) - getattr(f(t - h), name)) / (2 * h)
        np.testing.assert_allclose(getattr(f(t), dname), fd, rtol=1e-6, atol=1e-9 * np.max(np.abs(fd)))
    # K is d/dt of sum_pair m (r_x^2 + r_z^2) = (S_x^2 + S_z^2) / (2 m)
    m2 = 2.0 * s.inertia.mass_kg
    g = lambda tt: (f(tt).Sx ** 2 + f(tt).Sz ** 2) / m2
    fd = (g(t + h) - g(t - h)) / (2 * h)
    np.testing.assert_allclose(f(t).K, fd, rtol=1e-6)


@pytest.mark.parametrize("name, steps", [("hoverfly", 1024), ("hawkmoth", 2048)])
def test_momentum_conserved_without_aero_and_gravity(name, steps):
    """Free system (aero and gravity off), 100 wingbeats of RK4: inertial linear momentum and
    the angular momentum about the system's centre of mass conserved, relative drift < 1e-9.
    Linear: relative to |P0|.  Angular: relative to max(|H0|, max_t |L0|), L0 the angular
    momentum of the wings' relative motion that body and wings exchange every wingbeat
    (for the hoverfly |H0| > max |L0|).  The drift falls as dt^4 (docs/dynamics.md)."""
    ins = load_insect(name)
    trim = solve_trim(ins).require()
    s = make_system(ins, trim.kinematics, steps).with_gravity(0.0)
    sc = s.scales
    y = np.array([0.1 * sc.velocity_m_s, 0.05 * sc.velocity_m_s, 0.01 / sc.time_s, 0.1, 0.0, 0.0])
    p0 = np.array(momenta(s, 0.0, y, "system_cm"))
    h_scale = max(abs(p0[2]), float(np.max(np.abs(s.table_terms.L0))))
    dt = s.dt_s
    worst = np.zeros(2)
    for k in range(100 * steps):
        y = rk4_step(s, k * dt, y, dt, (0.0, 0.0, 0.0))
        if (k + 1) % 64 == 0:
            p = np.array(momenta(s, (k + 1) * dt, y, "system_cm"))
            worst = np.maximum(worst, [np.hypot(*(p[:2] - p0[:2])) / np.hypot(*p0[:2]),
                                       abs(p[2] - p0[2]) / h_scale])
    assert worst[0] < 1e-9 and worst[1] < 1e-9, worst


def test_impulse_changes_momentum_by_the_impulse(hawkmoth):
    ins, trim = hawkmoth
    s = make_system(ins, trim.kinematics, 64)
    y0 = np.zeros(6)
    t = 5 * s.dt_s
    j = (1e-7, -2e-7, 3e-11)
    y1 = apply_disturbance(s, y0, t, impulse_x_n_s=j[0], impulse_z_n_s=j[1], impulse_m_n_m_s=j[2])
    p0, p1 = np.array(momenta(s, t, y0)), np.array(momenta(s, t, y1))
    np.testing.assert_allclose(p1 - p0, j, rtol=1e-10)


def test_bad_disturbances_rejected_and_state_unchanged(hoverfly):
    ins, trim = hoverfly
    s = make_system(ins, trim.kinematics, 16)
    y = np.zeros(6)
    for bad in ({"du_nd": math.nan}, {"dw_nd": 5.0}, {"dtheta_rad": 3.0}, {"impulse_x_n_s": math.inf}):
        with pytest.raises(DisturbanceError):
            apply_disturbance(s, y, 0.0, **bad)
    assert np.all(y == 0.0)
    assert parse_disturbance("du=0.01, jm=1e-9") == {"du_nd": 0.01, "impulse_m_n_m_s": 1e-9}
    with pytest.raises(DisturbanceError):
        parse_disturbance("dx=1")


def _final_nd(system, result):
    return to_nd(result.states[-1], system.scales)


def test_convergence_orders(hoverfly):
    """Self-convergence over 2 wingbeats from a disturbed state: monolithic RK4 order ~4, the
    coupled schemes order ~1 ("step") and ~2 in this range ("midpoint", first order asymptotically)."""
    ins, trim = hoverfly
    y0 = np.zeros(6)
    y0[0] = 0.01 * make_system(ins, trim.kinematics, 16).scales.velocity_m_s
    finals = {"rk4": [], "step": [], "midpoint": []}
    ns = (16, 32, 64, 128)
    for n in ns:
        s = make_system(ins, trim.kinematics, n)
        finals["rk4"].append(_final_nd(s, simulate(s, y0, wingbeats=2, strategy="monolithic")))
        for mode in ("step", "midpoint"):
            finals[mode].append(_final_nd(s, simulate(s, y0, wingbeats=2, strategy=mode)))
    orders = {}
    for key, f in finals.items():
        d = [np.max(np.abs(f[i + 1] - f[i])) for i in range(len(f) - 1)]
        orders[key] = math.log2(d[-2] / d[-1])
    assert 3.5 < orders["rk4"] < 5.0, orders
    assert 0.8 < orders["step"] < 1.3, orders
    # "midpoint": its held-load error is dominated by the prescribed-kinematics part, which the
    # midpoint sample makes second order; the measured pre-asymptotic order is 2-3 here. The
    # assertion is that it is clearly better than first order and below RK4's.
    assert 1.6 < orders["midpoint"] < 3.3, orders


def test_rk4_agrees_with_adaptive_reference(hoverfly):
    ins, trim = hoverfly
    s = make_system(ins, trim.kinematics, 64)
    y0 = np.zeros(6)
    y0[1] = 0.01 * s.scales.velocity_m_s
    a = simulate_adaptive(s, y0, wingbeats=0.5, rtol=1e-10)
    r = simulate(s, y0, wingbeats=0.5, strategy="monolithic")
    assert np.max(np.abs(to_nd(a.states, s.scales) - to_nd(r.states, s.scales))) < 1e-6


def test_periodic_orbit_and_coupled_vs_monolithic(hoverfly):
    ins, trim = hoverfly
    s = make_system(ins, trim.kinematics, 64)
    orb_c = find_periodic_orbit(s, "coupled")
    orb_m = find_periodic_orbit(s, "rk4")
    assert orb_c.converged and orb_c.residual_nd < 1e-10
    assert orb_m.converged and orb_m.residual_nd < 1e-10
    # the discrete coupled orbit against the monolithic one: measured 1.06e-3, mostly in w+
    # (docs/dynamics.md); the bound is twice that, well below the orbit amplitude (~6e-3)
    assert np.max(np.abs(orb_c.samples_nd - orb_m.samples_nd)) < 2e-3
    # one more wingbeat from the orbit comes back to it
    again = simulate(s, orb_c.state0, wingbeats=1)
    assert np.max(np.abs(to_nd(again.states[-1], s.scales) - orb_c.samples_nd[0])) < 1e-10
    # Floquet exponents of the two schemes agree
    ec = np.sort_complex(np.linalg.eigvals(orb_c.a_floquet_nd))
    em = np.sort_complex(np.linalg.eigvals(orb_m.a_floquet_nd))
    assert np.max(np.abs(ec - em) / np.abs(em)) < 0.02


def test_node_functions_reproduce_the_run_loop(hoverfly):
    """The dynamics node's step (advance on the received loads) is the run loop's step bit for
    bit; the node-style loop wing_angles -> aero_sample -> advance agrees with the table loop to
    round-off (the table's angles are the same phases computed among 2N samples: measured
    1.2e-14 m/s), and the batched loop with it."""
    from insect_sim.dynamics.stepper import AeroSample
    ins, trim = hoverfly
    s = make_system(ins, trim.kinematics, 32)
    y0 = np.array([0.01 * s.scales.velocity_m_s, 0, 0, 0.01, 0, 0])
    single = simulate(s, y0, wingbeats=1)
    batch = simulate(s, np.array([y0, y0]).T, wingbeats=1)
    np.testing.assert_allclose(single.states, batch[0].states, rtol=0, atol=1e-13 * s.scales.velocity_m_s)
    np.testing.assert_array_equal(batch[0].states, batch[1].states)
    y, dt = y0, s.dt_s
    for k in range(32):
        t = k * dt
        held = AeroSample(t, *(float(v) for v in single.loads[k]))
        assert np.array_equal(advance(s, single.states[k], held, t, dt), single.states[k + 1])
        loads = aero_sample(s, wing_angles(s.kinematics, load_sample_time(t, dt)), y, t)
        y = advance(s, y, loads, t, dt)
    np.testing.assert_allclose(y, single.states[-1], rtol=0, atol=1e-13 * s.scales.velocity_m_s)


@pytest.mark.parametrize("strategy", ["step", "midpoint", "monolithic"])
def test_batch_of_one_is_the_single_state_bit_for_bit(hoverfly, strategy):
    """y of shape (6,) and the batch of one (6, 1) give the same floats in the right-hand side,
    the stepper and the run loop; a batch of B > 1 agrees with them to round-off."""
    ins, trim = hoverfly
    s = make_system(ins, trim.kinematics, 16)
    sc = s.scales
    y = np.array([0.02 * sc.velocity_m_s, -0.01 * sc.velocity_m_s, 0.03 / sc.time_s, 0.05, 1e-4, -2e-4])
    t, dt = 3 * s.dt_s, s.dt_s
    held = None if strategy == "monolithic" else pair_loads(s, load_sample_time(t, dt, strategy), y)
    assert np.array_equal(rhs(s, t, y, held), rhs(s, t, y[:, None], held)[:, 0])
    assert np.array_equal(rk4_step(s, t, y, dt, held), rk4_step(s, t, y[:, None], dt, held)[:, 0])
    one = simulate(s, y, wingbeats=2, strategy=strategy)
    (column,) = simulate(s, y[:, None], wingbeats=2, strategy=strategy)
    assert np.array_equal(one.states, column.states) and np.array_equal(one.loads, column.loads)
    many = simulate(s, np.column_stack([y, 0.5 * y, y]), wingbeats=2, strategy=strategy)
    u = sc.velocity_m_s
    np.testing.assert_allclose(many[0].states, one.states, rtol=0, atol=1e-13 * u)
    np.testing.assert_allclose(many[2].states, one.states, rtol=0, atol=1e-13 * u)
    # the monolithic stepper is RK4 on the right-hand side with the loads inside it
    if strategy == "monolithic":
        k1 = rhs(s, t, y)
        k2 = rhs(s, t + dt / 2, y + dt / 2 * k1)
        k3 = rhs(s, t + dt / 2, y + dt / 2 * k2)
        k4 = rhs(s, t + dt, y + dt * k3)
        np.testing.assert_array_equal(rk4_step(s, t, y, dt), y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4))


def test_cached_phase_geometry_and_node_path_are_bit_identical(hoverfly):
    """The phase table's cached geometry stage equals the one computed from the same angles, and
    the in-process loads (aero_sample; pair_loads on the table) equal what the aero node
    computes (right_wing_loads on the angles it receives, then both_wings) to the last bit."""
    from insect_aero.blade_element import BodyMotion, right_wing_loads, wing_geometry
    ins, trim = hoverfly
    s = make_system(ins, trim.kinematics, 16)
    y = np.array([0.02 * s.scales.velocity_m_s, -0.01 * s.scales.velocity_m_s, 0.03 / s.scales.time_s, 0.0, 0, 0])
    h = 0.5 * s.dt_s
    for j in range(2 * s.steps_per_wingbeat):
        angles = s.table_angles.at(j)
        geom = wing_geometry(s.model, angles)
        assert np.array_equal(geom.velocity, s.aero_geometry(j).velocity)
        assert np.array_equal(geom.basis, s.aero_geometry(j).basis)
        node = right_wing_loads(s.model, angles, BodyMotion(y[0:1], y[1:2], y[2:3]))
        pair = node.both_wings().total
        expect = (pair.force_n[0, 0], pair.force_n[0, 2], pair.moment_nm[0, 1])
        sample = aero_sample(s, angles, y, j * h)
        assert sample.as_tuple() == expect
        assert np.array_equal(sample.breakdown_right.total.force_n, node.total.force_n)
        assert np.array_equal(sample.breakdown_right.added_mass.moment_nm, node.added_mass.moment_nm)
        assert aero_sample(s, angles, y, breakdown=False).as_tuple() == expect
        assert pair_loads(s, j * h, y) == expect
        assert pair_loads(s, j * h, y[:, None]) == expect
    # off the table grid the geometry is computed from the angles at that time
    t = 0.123 * s.period_s
    assert pair_loads(s, t, y) == aero_sample(s, wing_angles(s.kinematics, t), y).as_tuple()


def test_huge_disturbance_diverges_without_nan(hawkmoth):
    ins, trim = hawkmoth
    s = make_system(ins, trim.kinematics, 32)
    y0 = apply_disturbance(s, np.zeros(6), 0.0, du_nd=0.9, dq_nd=0.9)
    r = simulate(s, y0, wingbeats=30)
    assert r.status == "diverged", r.message
    assert r.steps_completed < 30 * 32
    for arr in (r.states, r.loads, r.deviation_nd):
        assert np.all(np.isfinite(arr))
    small = simulate(s, apply_disturbance(s, np.zeros(6), 0.0, du_nd=0.15), wingbeats=1)
    assert small.status in ("nonlinear", "diverged") and small.first_nonlinear_step is not None


def test_cli_simulate_and_identify(tmp_path, capsys):
    import json
    from insect_sim.cli.main import main
    out = tmp_path / "run.csv"
    assert main(["simulate", "--insect", "hoverfly", "--disturb", "du=0.01", "--wingbeats", "3",
                 "--steps-per-wingbeat", "16", "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["status"] == "ok" and out.read_text().count("\n") == 3 * 16 + 2
    assert main(["simulate", "--insect", "hoverfly", "--disturb", "du=nan"]) == 2
    assert main(["identify", "--insect", "hoverfly", "--steps-per-wingbeat", "16", "--wingbeats", "12",
                 "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)["insects"][0]
    assert set(rep["methods"]) == {"stroboscopic", "equation-error", "floquet-jacobian"}
    assert len(rep["derivatives"]["eigenvalues_n"]) == 4
