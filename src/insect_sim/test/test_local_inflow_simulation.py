"""The ``local`` inflow in the wingbeat-resolved simulation (dynamics/paper_loads.with_local_inflow,
insect_aero.local_inflow.LinearisedField): the strip air is the analysis's interpolated cell
field, the simulated cycle means at trim are the analysis's trim loads, their tangents are the
analysis's derivatives, and the identified eigenvalues are the analysis's local A."""
import numpy as np
import pytest

from insect_aero.cycle_means import DEFAULT_PHASES, sample_times
from insect_aero.inflow import InflowModel, mean_loads
from insect_aero.insects import load_insect
from insect_aero.local_inflow import cell_grid, strip_air
from insect_stability.derivatives import compute_derivatives
from insect_stability.trim import solve_trim

from insect_sim.dynamics.body_wing import make_system
from insect_sim.dynamics.paper_loads import with_load_model, with_local_inflow
from insect_sim.dynamics.rigid_body_check import rigid_body_test
from insect_sim.dynamics.stepper import kinematics_time_s, pair_loads

HOVERFLY = load_insect("hoverfly")
LOCAL = InflowModel("local")


@pytest.fixture(scope="module")
def local_run():
    trim = solve_trim(HOVERFLY, inflow=LOCAL).require()
    result = compute_derivatives(HOVERFLY, trim)
    # the analysis's phases are the midpoint times of a run of DEFAULT_PHASES steps
    system = with_local_inflow(make_system(HOVERFLY, trim.kinematics, DEFAULT_PHASES), trim, result)
    return trim, result, system


def _cycle_mean(system, y):
    n = system.steps_per_wingbeat
    loads = np.array([pair_loads(system, kinematics_time_s(system, k, "midpoint"), y) for k in range(n)])
    return loads.mean(axis=0)


def test_strip_air_is_the_analysis_field_interpolated(local_run):
    trim, _result, system = local_run
    times = sample_times(trim.kinematics, DEFAULT_PHASES)
    grid = cell_grid(system.model, trim.kinematics, times, LOCAL.n_sectors, 1.0)
    expected = strip_air(grid, trim.induced_field_m_s)
    field = system.local_inflow
    for k in (0, 17, 59, 60, 101):
        j = system.table_index(kinematics_time_s(system, k, "midpoint"))
        air = field.strip_air(float(system.table_angles.stroke[j]), float(system.table_angles.stroke_rate[j]),
                              0.0, 0.0, 0.0)
        for got, want in ((air.u_m_s, expected.u_m_s), (air.w_m_s, expected.w_m_s),
                          (air.u_rate_m_s2, expected.u_rate_m_s2), (air.w_rate_m_s2, expected.w_rate_m_s2)):
            assert np.allclose(got[0], want[k], rtol=1e-12, atol=1e-12 * np.abs(want).max())
    # a batch of states gives the rows of the states one at a time
    j = system.table_index(kinematics_time_s(system, 7, "midpoint"))
    stroke, rate = float(system.table_angles.stroke[j]), float(system.table_angles.stroke_rate[j])
    batch = field.strip_air(stroke, rate, np.array([0.0, 0.05]), np.array([0.0, -0.03]), np.array([0.0, 2.0]))
    one = field.strip_air(stroke, rate, 0.05, -0.03, 2.0)
    assert np.array_equal(batch.w_m_s[1], one.w_m_s[0]) and np.array_equal(batch.u_rate_m_s2[1], one.u_rate_m_s2[0])


def test_cycle_mean_at_trim_is_the_analysis_trim_loads(local_run):
    """Same sample times (120 midpoint steps = the analysis's 120 phases): the same loads to
    rounding; at 64 steps within the phase-count convergence of the cycle means."""
    trim, _result, system = local_run
    sc = system.scales
    means = mean_loads(LOCAL, HOVERFLY, system.model, trim.kinematics, sc, induced_m_s=trim.induced_field_m_s)[0]
    expected = np.array([means.total.x_nd * sc.force_n, means.total.z_nd * sc.force_n,
                         means.total.m_nd * sc.moment_nm])
    weight = HOVERFLY.mass_kg * HOVERFLY.gravity_m_s2
    got = _cycle_mean(system, np.zeros(6))
    assert np.allclose(got, expected, rtol=0, atol=1e-12 * weight), (got, expected)
    assert abs(got[1] + weight) < 0.01 * weight          # the trim: the mean lift carries the weight
    coarse = with_local_inflow(make_system(HOVERFLY, trim.kinematics, 64), trim, _result)
    # 0.1 % of the weight: the 120-phase cycle means' convergence (docs/physics.md)
    assert np.allclose(_cycle_mean(coarse, np.zeros(6))[:2], expected[:2], rtol=0, atol=1e-3 * weight)


def test_cycle_mean_tangents_are_the_analysis_derivatives(local_run):
    """The linearised field reproduces the re-solved one to first order: central differences of
    the simulated cycle means against the analysis's derivatives (cubic-fit tangents)."""
    trim, result, system = local_run
    sc = system.scales
    d = result.derivatives
    expected = np.array([[d.Xu, d.Xw, d.Xq], [d.Zu, d.Zw, d.Zq], [d.Mu, d.Mw, d.Mq]])
    scale_state = (sc.velocity_m_s, sc.velocity_m_s, 1.0 / sc.time_s)
    got = np.zeros((3, 3))
    h = 0.01
    for m in range(3):
        y = np.zeros(6)
        y[m] = h * scale_state[m]
        diff = (_cycle_mean(system, y) - _cycle_mean(system, -y)) / (2 * h)
        got[:, m] = diff / np.array([sc.force_n, sc.force_n, sc.moment_nm])
    # measured: 3.4e-4 of the largest derivative (hoverfly)
    assert np.allclose(got, expected, rtol=0, atol=2e-3 * np.abs(expected).max()), (got, expected)
    # the field's q-response is in it: with the field frozen at trim, M_q is far from the analysis's
    frozen = with_local_inflow(system, trim, type(result)(**{**result.__dict__,
                                                             "induced_field_slopes": 0 * result.induced_field_slopes}))
    y = np.zeros(6)
    y[2] = h / sc.time_s
    mq_frozen = (_cycle_mean(frozen, y) - _cycle_mean(frozen, -y))[2] / (2 * h) / sc.moment_nm
    assert abs(mq_frozen - d.Mq) > 0.2 * abs(d.Mq)


def test_with_load_model_builds_the_local_field():
    trim = solve_trim(HOVERFLY, inflow=LOCAL).require()
    system = with_load_model(make_system(HOVERFLY, trim.kinematics, 16), trim)
    assert system.local_inflow is not None and system.inflow_shift is None
    assert system.local_inflow.components.shape == (4, len(system.model.strips.radius_m), LOCAL.n_sectors)


@pytest.mark.parametrize("name", ["hoverfly", "dronefly"])
def test_identified_eigenvalues_with_the_local_inflow_match_the_analysis(name):
    """identify --inflow local: the wingbeat-resolved model with the linearised cell field
    against A from the local derivatives (measured in docs/physics.md)."""
    test = rigid_body_test(load_insect(name), 32, "rk4", inflow=LOCAL)
    assert test.inflow_label == "local"
    for method, c in test.comparison().items():
        assert c["max_relative_difference"] < 0.04, method
