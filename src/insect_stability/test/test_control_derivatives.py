"""Control derivatives (Sun & Wang 2007 inputs): fitted tangents against central differences of
the cycle means, the input matrix B and its SI form, and the structure the dronefly's fore-aft
symmetric trim forces on them."""

import numpy as np
import pytest
from scipy.linalg import expm

from insect_aero.blade_element import wing_model
from insect_aero.cycle_means import mean_coefficients
from insect_aero.insects import load_insect
from insect_aero.kinematics import CONTROL_NAMES, ControlInputs, apply_control
from insect_aero.nondim import reference_scales
from insect_stability.derivatives import compute_control_derivatives, compute_derivatives
from insect_stability.linear_model import input_matrix, input_matrix_si, system_matrix, system_matrix_si
from insect_stability.trim import solve_trim


@pytest.mark.parametrize("name", ["hoverfly", "hawkmoth"])
def test_control_tangents_match_central_differences(name):
    insect = load_insect(name)
    trim = solve_trim(insect)
    model = wing_model(insect)
    scales = reference_scales(insect)
    result = compute_control_derivatives(insect, trim, model)
    h = 1e-4
    for series in result.series:
        mc = [mean_coefficients(model, apply_control(trim.kinematics, ControlInputs.single(series.input_name, v)),
                                scales) for v in (h, -h)]
        fd = ((mc[0].x_nd - mc[1].x_nd) / (2 * h), (mc[0].z_nd - mc[1].z_nd) / (2 * h),
              (mc[0].m_nd - mc[1].m_nd) / (2 * h))
        # a cubic through +-10 deg leaves an O(0.17^4) tangent error: 1 % of the largest output
        scale = max(abs(x) for x in fd)
        assert series.tangents == pytest.approx(fd, abs=0.01 * scale), series.input_name
        assert series.linear_range_rad >= 0.0


def test_input_matrix_and_its_si_form_describe_the_same_system():
    insect = load_insect("hoverfly")
    trim = solve_trim(insect)
    scales = reference_scales(insect)
    a = system_matrix(compute_derivatives(insect, trim).derivatives, scales)
    b = input_matrix(compute_control_derivatives(insect, trim).matrix(), scales)
    assert b.shape == (4, len(CONTROL_NAMES)) and np.all(b[3] == 0.0)
    a_si, b_si = system_matrix_si(a, scales), input_matrix_si(b, scales)
    # step response in both unit systems: x_SI(t) = D x+(t / (c/U))
    d = np.array([scales.velocity_m_s, scales.velocity_m_s, 1 / scales.time_s, 1.0])
    t_si = 3.0 / scales.wingbeat_frequency_hz
    for m in (a, a_si):
        assert np.all(np.isfinite(m))
    big = np.zeros((8, 8))
    big[:4, :4], big[:4, 4:] = a, b
    big_si = np.zeros((8, 8))
    big_si[:4, :4], big_si[:4, 4:] = a_si, b_si
    u = np.array([0.01, -0.02, 0.03, 0.01])
    x_nd = (expm(big * t_si / scales.time_s) @ np.concatenate([np.zeros(4), u]))[:4]
    x_si = (expm(big_si * t_si) @ np.concatenate([np.zeros(4), u]))[:4]
    assert x_si == pytest.approx(d * x_nd, rel=1e-9, abs=1e-15)


def test_dronefly_symmetry_separates_heave_inputs_from_pitch_inputs():
    # the dronefly hovers with phi_bar = 0 and its hinge above the centre of mass (chi = chi_0):
    # stroke amplitude and equal angle-of-attack changes keep the fore-aft symmetry (no X, no M),
    # a mean stroke angle change moves the lift fore-aft without changing it to first order (no Z)
    insect = load_insect("dronefly")
    result = compute_control_derivatives(insect, solve_trim(insect)).as_dict()
    for name in ("dPhi", "dalpha1"):
        assert abs(result[name]["X"]) < 1e-6 and abs(result[name]["M"]) < 1e-6
        assert result[name]["Z"] < -0.5         # more amplitude / angle of attack: more lift (Z up is -)
    assert abs(result["dphibar"]["Z"]) < 1e-6 and result["dphibar"]["M"] < -0.5
    assert abs(result["dalpha2"]["Z"]) < 1e-6 and result["dalpha2"]["X"] < -0.5
