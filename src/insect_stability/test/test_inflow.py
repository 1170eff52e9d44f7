"""The uniform (actuator-disk) inflow model: momentum theory at trim, its linearisation, the
momentum solve at every series point, and the 'none' model reproducing the plain model exactly."""
import math

import numpy as np
import pytest

from insect_aero.blade_element import wing_model
from insect_aero.cycle_means import LOAD_PARTS, mean_coefficients
from insect_aero.inflow import (NO_INFLOW, InflowModel, actuator_disk, hover_induced_velocity_m_s,
                                inflow_from_spec, mean_loads, momentum_thrust_n, solve_induced_velocity,
                                trim_induced_velocity_m_s)
from insect_aero.insects import BUILTIN_INSECTS, load_insect
from insect_aero.nondim import reference_scales
from insect_stability.derivatives import FIT_DEGREE, SERIES_POINTS, compute_derivatives
from insect_stability.trim import solve_trim

UNIFORM = InflowModel("uniform")


@pytest.fixture(scope="module")
def uniform_runs():
    """Trim and derivatives with the uniform inflow (k = 1) for the five insects."""
    out = {}
    for name in BUILTIN_INSECTS:
        insect = load_insect(name)
        trim = solve_trim(insect, inflow=UNIFORM).require()
        out[name] = (insect, trim, compute_derivatives(insect, trim))
    return out


@pytest.mark.parametrize("k", [1.0, 1.2])
@pytest.mark.parametrize("name", BUILTIN_INSECTS)
def test_induced_velocity_at_trim_is_the_momentum_value(name, k):
    """At the trim the re-solved induced velocity (from a start far off) is the Rankine-Froude value
    with Ellington's factor: v = k sqrt(W cos(beta) / (2 rho Phi R^2))."""
    insect = load_insect(name)
    inflow = InflowModel("uniform", k)
    trim = solve_trim(insect, inflow=inflow).require()
    expected = k * math.sqrt(insect.mass_kg * insect.gravity_m_s2 * math.cos(insect.stroke_plane_angle_rad)
                             / (2.0 * insect.air_density_kg_m3 * insect.stroke_amplitude_rad
                                * insect.wing_length_m ** 2))
    assert trim.induced_velocity_m_s == pytest.approx(expected, rel=1e-12)
    scales = reference_scales(insect)
    _means, solution = mean_loads(inflow, insect, wing_model(insect), trim.kinematics, scales,
                                  start_m_s=0.5 * expected)
    assert solution.induced_velocity_m_s == pytest.approx(expected, rel=1e-8)
    weight = insect.mass_kg * insect.gravity_m_s2
    assert abs(trim.inflow_residual_n) < 1e-9 * weight


def test_induced_power_factor_convention():
    """k shrinks the disk to A/k^2: in hover v = k w0 and T v = k T w0 (Ellington's induced power)."""
    insect = load_insect("hoverfly")
    trim = solve_trim(insect).require()
    thrust = 1e-4
    d1 = actuator_disk(insect, trim.kinematics, 1.0)
    d12 = actuator_disk(insect, trim.kinematics, 1.2)
    w0 = hover_induced_velocity_m_s(d1, thrust)
    assert hover_induced_velocity_m_s(d12, thrust) == pytest.approx(1.2 * w0, rel=1e-14)
    assert momentum_thrust_n(d12, 1.2 * w0, 0.0, 0.0) == pytest.approx(thrust, rel=1e-14)
    assert d1.area_m2 == pytest.approx(insect.stroke_amplitude_rad * insect.wing_length_m ** 2, rel=1e-15)


def test_solver_reproduces_momentum_theory_in_climb():
    """With a thrust independent of v the solve gives the classical climb solution
    v = -V_c/2 + sqrt((V_c/2)^2 + v_h^2)."""
    insect = load_insect("hoverfly")
    disk = actuator_disk(insect, solve_trim(insect).kinematics)
    thrust = 2e-4
    v_h = hover_induced_velocity_m_s(disk, thrust)
    for climb in (-0.3 * v_h, 0.0, 0.5 * v_h):
        sol = solve_induced_velocity(disk, lambda _v: thrust, climb, 0.0, v_h)
        assert sol.induced_velocity_m_s == pytest.approx(-climb / 2 + math.sqrt(climb ** 2 / 4 + v_h ** 2), rel=1e-10)


@pytest.mark.parametrize("name", ["hoverfly", "dronefly", "cranefly", "hawkmoth"])
def test_dv_dw_matches_the_linearised_momentum_relation(uniform_runs, name):
    """Horizontal stroke plane: T = 2 rho A_e v (V_c + v), V_c = -w, and the wing sees w - v, so
    dT = T_w (dw - dv) with the frozen-inflow slope T_w, and linearising about hover
        dv/dw = (tau + 1/2) / (1 + tau),   tau = T_w / (4 rho A_e v) = -Z_w,frozen (v/U) / (2 C_G).
    The solved series (v re-solved at every point) and the frozen series are computed separately;
    both tangents come from cubic fits over +-0.1, whose truncation error is about 2e-4 (measured)."""
    insect, trim, result = uniform_runs[name]
    assert insect.stroke_plane_angle_rad == 0.0
    scales = reference_scales(insect)
    zw_frozen = result.breakdown["frozen_inflow"].Zw
    tau = -zw_frozen * (trim.induced_velocity_m_s / scales.velocity_m_s) / (2.0 * scales.weight_coefficient)
    dv_dw = result.induced_velocity_slopes[1]
    assert dv_dw == pytest.approx((tau + 0.5) / (1.0 + tau), rel=1e-3)
    # and the heave damping is the frozen one times (1 - dv/dw) = 1 / (2 (1 + tau))
    assert result.derivatives.Zw == pytest.approx(zw_frozen * (1.0 - dv_dw), rel=1e-3)


def test_momentum_solve_converges_at_every_series_point(uniform_runs):
    for name, (insect, trim, result) in uniform_runs.items():
        weight = insect.mass_kg * insect.gravity_m_s2
        for s in result.series:
            assert s.induced_velocity_m_s.shape == (len(SERIES_POINTS),)
            assert np.all(s.induced_velocity_m_s > 0.0), (name, s.variable)
            assert np.max(np.abs(s.inflow_residual_n)) < 1e-10 * weight, (name, s.variable)
            assert np.max(s.inflow_iterations) <= 10, (name, s.variable, s.inflow_iterations)


def test_breakdown_parts_add_up_to_the_derivatives(uniform_runs):
    insect, trim = load_insect("hoverfly"), solve_trim(load_insect("hoverfly")).require()
    for result in (compute_derivatives(insect, trim), uniform_runs["hoverfly"][2]):
        total = result.derivatives.as_dict()
        parts = [result.breakdown[p].as_dict() for p in LOAD_PARTS]
        for key, value in total.items():
            assert sum(p[key] for p in parts) == pytest.approx(value, rel=1e-9, abs=1e-9), key


@pytest.mark.parametrize("name", ["hoverfly", "bumblebee"])
def test_none_reproduces_the_plain_model_exactly(name):
    """inflow 'none' = the plain quasi-steady series: cycle_means.mean_coefficients at each point,
    cubic fits, tangent at zero (the computation before inflow models existed), bit for bit."""
    insect = load_insect(name)
    trim = solve_trim(insect, inflow=NO_INFLOW).require()
    model = wing_model(insect)
    scales = reference_scales(insect)
    x = np.array([trim.alpha_down_rad, trim.alpha_up_rad, trim.mean_stroke_rad])
    assert trim.kinematics.alpha_down_rad == x[0] and trim.induced_velocity_m_s == 0.0
    mc = mean_coefficients(model, trim.kinematics, scales)
    assert trim.residuals == (mc.lift - scales.weight_coefficient, mc.horizontal, mc.m_nd)
    result = compute_derivatives(insect, trim, model)
    values = np.asarray(SERIES_POINTS)
    base = mean_coefficients(model, trim.kinematics, scales)
    expected = {}
    for var in ("u", "w", "q"):
        data = np.array([[c.x_nd, c.z_nd, c.m_nd] for c in
                         (mean_coefficients(model, trim.kinematics, scales, **{f"{var}_nd": float(v)}) for v in values)])
        data -= np.array([base.x_nd, base.z_nd, base.m_nd])
        for k, force in enumerate("XZM"):
            expected[f"{force}{var}"] = float(np.polynomial.polynomial.polyfit(values, data[:, k], FIT_DEGREE)[1])
    assert result.derivatives.as_dict() == expected
    assert result.induced_velocity_slopes is None and "frozen_inflow" not in result.breakdown


def test_inflow_spec_parsing():
    assert inflow_from_spec("none") == NO_INFLOW
    assert inflow_from_spec("uniform:1.2") == InflowModel("uniform", 1.2)
    assert InflowModel("uniform", 1.2).label == "uniform:1.2" and UNIFORM.label == "uniform"
    assert inflow_from_spec("local") == InflowModel("local")
    assert inflow_from_spec("local:1.2:32") == InflowModel("local", 1.2, 32)
    assert InflowModel("local", 1.0, 32).label == "local:1:32" and InflowModel("local", 1.2).label == "local:1.2"
    for bad, word in (("sideways", "sideways"), ("uniform:x", "'x'"), ("uniform:0", "induced_power_factor"),
                      ("none:1.2", "none"), ("uniform:1:16", "sector"), ("local:1:x", "'x'"),
                      ("local:1:1", "n_sectors"), ("local:1:1000", "n_sectors"), ("local::16", "empty")):
        with pytest.raises(ValueError, match=word):
            inflow_from_spec(bad)


def test_trim_induced_velocity_uses_the_normal_thrust():
    """Inclined stroke plane (bumblebee, beta = 6 deg): the disk thrust at trim is W cos(beta)."""
    insect = load_insect("bumblebee")
    disk = actuator_disk(insect, solve_trim(insect).kinematics)
    beta = insect.stroke_plane_angle_rad
    assert disk.normal_up == pytest.approx((math.sin(beta), -math.cos(beta)))
    w = insect.mass_kg * insect.gravity_m_s2
    assert trim_induced_velocity_m_s(insect, disk) == pytest.approx(hover_induced_velocity_m_s(disk, w * math.cos(beta)))


def test_cached_cycle_geometry_gives_the_same_floats():
    """The derivative series evaluate the loads stage on a cached geometry: same floats as the full call."""
    from insect_aero.cycle_means import cycle_geometry, mean_breakdown
    insect = load_insect("hawkmoth")
    trim = solve_trim(insect).require()
    model = wing_model(insect)
    scales = reference_scales(insect)
    geometry = cycle_geometry(model, trim.kinematics)
    for kwargs in ({}, {"u_nd": 0.05}, {"w_nd": -0.1}, {"q_nd": 0.025}):
        assert (mean_breakdown(model, trim.kinematics, scales, geometry=geometry, **kwargs)
                == mean_breakdown(model, trim.kinematics, scales, **kwargs))
