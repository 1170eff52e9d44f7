"""The paper_derivatives aero model: the reference orbit interpolant, the loads (blade-element on
the orbit, the paper's Table 3 derivatives off it), and the identified eigenvalues against the
paper's A for the hoverfly."""
import math

import numpy as np
import pytest

from insect_aero.insects import load_insect
from insect_stability.trim import solve_trim

from insect_sim.dynamics.body_wing import make_system
from insect_sim.dynamics.orbit import find_periodic_orbit
from insect_sim.dynamics.paper_loads import paper_derivative_matrix_si, with_paper_derivatives
from insect_sim.dynamics.rigid_body_check import paper_system_matrix, rigid_body_test
from insect_sim.dynamics.stepper import pair_loads

HOVERFLY = load_insect("hoverfly")


@pytest.fixture(scope="module")
def systems():
    trim = solve_trim(HOVERFLY).require()
    plain = make_system(HOVERFLY, trim.kinematics, 32)
    orbit = find_periodic_orbit(plain, scheme="rk4")
    return plain, orbit, with_paper_derivatives(plain, orbit, "hoverfly")


def test_reference_is_the_orbit_at_the_step_times(systems):
    plain, orbit, paper = systems
    for k in range(plain.steps_per_wingbeat):
        ref = paper.deviation_loads.reference(k * plain.dt_s)
        assert np.allclose(ref, orbit.samples[k, :3], rtol=0, atol=1e-12 * np.abs(orbit.samples[:, :3]).max())


def test_loads_are_blade_element_on_the_orbit_and_linear_with_the_paper_slopes_off_it(systems):
    plain, orbit, paper = systems
    t = 5 * plain.dt_s                        # a step time: the reference is the orbit sample
    y = np.array(orbit.samples[5])
    on = np.array(pair_loads(paper, t, y))
    assert np.allclose(on, pair_loads(plain, t, y), rtol=1e-9, atol=0)
    d = paper_derivative_matrix_si("hoverfly", plain.scales)
    for j, step in enumerate((0.01, 0.01, 1.0)):          # m/s, m/s, rad/s
        y2 = y.copy()
        y2[j] += step
        slope = (np.array(pair_loads(paper, t, y2)) - on) / step
        assert np.allclose(slope, d[:, j], rtol=1e-9, atol=1e-12 * np.abs(d).max())
    # batched states give the same loads as one at a time
    batch = np.array(pair_loads(paper, t, np.stack([y, y2], axis=1)))
    assert np.allclose(batch[:, 1], pair_loads(paper, t, y2), rtol=1e-14, atol=0)


def test_paper_matrix_in_si_is_table3_scaled():
    from insect_aero.nondim import reference_scales
    from insect_stability.paper import paper_derivatives
    sc = reference_scales(HOVERFLY)
    d = paper_derivative_matrix_si("hoverfly", sc)
    p = paper_derivatives("hoverfly")
    assert d[0, 0] == pytest.approx(p.Xu * sc.force_n / sc.velocity_m_s, rel=1e-14)
    assert d[2, 2] == pytest.approx(p.Mq * sc.moment_nm * sc.time_s, rel=1e-14)
    with pytest.raises(ValueError, match="bumblebee"):
        paper_derivative_matrix_si("bumblebee", sc)


def test_identified_eigenvalues_are_near_the_papers_for_the_hoverfly():
    """The measured rigid-body gap with the paper's own derivatives (hoverfly: below 1 %, the
    eigenvalues a sixth of the wingbeat frequency); a looser bound than measured, well below
    the 2-70 % between our blade-element model and the paper."""
    test = rigid_body_test(HOVERFLY, 32, "rk4", aero="paper_derivatives")
    ref = np.linalg.eigvals(paper_system_matrix("hoverfly", test.scales))
    assert np.allclose(np.sort_complex(test.eig_derivatives_nd), np.sort_complex(ref))
    for method, c in test.comparison().items():
        assert c["max_relative_difference"] < 0.03, method
    assert test.aero == "paper_derivatives" and math.isfinite(test.orbit.residual_nd)


def test_uniform_inflow_shift_is_the_trim_downwash_plus_the_momentum_tangents():
    from insect_aero.inflow import InflowModel
    from insect_stability.derivatives import compute_derivatives
    from insect_sim.dynamics.paper_loads import with_uniform_inflow
    trim = solve_trim(HOVERFLY, inflow=InflowModel("uniform")).require()
    plain = make_system(HOVERFLY, trim.kinematics, 32)
    result = compute_derivatives(HOVERFLY, trim)
    shifted = with_uniform_inflow(plain, trim, result)
    v = trim.induced_velocity_m_s
    t = 3 * plain.dt_s
    # at rest the strips see the body moving at v n_up (beta = 0: straight up, w = -v)
    at_rest = pair_loads(shifted, t, np.zeros(6))
    assert np.allclose(at_rest, pair_loads(plain, t, np.array([0.0, -v, 0, 0, 0, 0])), rtol=1e-14, atol=0)
    # a sink rate w raises the downwash by dv/dw w (the analysis's slope, about 0.6: Eq. I2)
    sw = result.induced_velocity_slopes[1]
    assert 0.5 < sw < 0.7
    w = 0.05
    moving = pair_loads(shifted, t, np.array([0.0, w, 0, 0, 0, 0]))
    assert np.allclose(moving, pair_loads(plain, t, np.array([0.0, w - v - sw * w, 0, 0, 0, 0])), rtol=1e-12, atol=0)


def test_identified_eigenvalues_with_the_uniform_inflow_match_the_analysis():
    """identify --inflow uniform: the wingbeat-resolved model with the quasi-steady uniform
    inflow against A from the inflow derivatives (measured: 1.2 % for the hoverfly)."""
    from insect_aero.inflow import InflowModel
    test = rigid_body_test(HOVERFLY, 32, "rk4", inflow=InflowModel("uniform"))
    assert test.inflow_label == "uniform"
    for method, c in test.comparison().items():
        assert c["max_relative_difference"] < 0.04, method
