"""Derivative series (paper §2.6): fitted-curve tangents against direct central differences."""

import pytest

from insect_aero.blade_element import wing_model
from insect_aero.cycle_means import mean_coefficients
from insect_aero.insects import load_insect
from insect_aero.nondim import reference_scales
from insect_stability.derivatives import compute_derivatives
from insect_stability.trim import solve_trim


@pytest.mark.parametrize("name", ["hoverfly", "hawkmoth"])
def test_series_tangents_match_central_differences(name):
    insect = load_insect(name)
    trim = solve_trim(insect)
    model = wing_model(insect)
    scales = reference_scales(insect)
    result = compute_derivatives(insect, trim, model)
    d = result.derivatives.as_dict()
    h = 1e-4
    for var in ("u", "w", "q"):
        plus = mean_coefficients(model, trim.kinematics, scales, **{f"{var}_nd": h})
        minus = mean_coefficients(model, trim.kinematics, scales, **{f"{var}_nd": -h})
        fd = ((plus.x_nd - minus.x_nd) / (2 * h), (plus.z_nd - minus.z_nd) / (2 * h),
              (plus.m_nd - minus.m_nd) / (2 * h))
        for axis, value in zip("XZM", fd):
            # a cubic through +-0.1 leaves an O(0.1^4) tangent error; 0.01 absolute is ample and
            # still far below the size of the derivatives that matter (|Xu|, |Zw|, |Mu| ~ 1)
            assert d[f"{axis}{var}"] == pytest.approx(value, abs=0.01)
    assert max(s.fit_rms for s in result.series) < 0.02


def test_derivative_signs_of_a_hovering_flapper():
    # physical signs (paper Table 3 and Sun & Xiong 2005): forward speed is resisted (Xu < 0) and
    # pitches the insect nose-up (Mu > 0); descent increases lift (Zw < 0); pitch is damped (Mq < 0)
    d = compute_derivatives(load_insect("hoverfly"), solve_trim(load_insect("hoverfly"))).derivatives
    assert d.Xu < 0 and d.Mu > 0 and d.Zw < 0 and d.Mq < 0
