"""The closed-form terms of the rotational and added-mass parts (insect_stability.derivative_terms)
against the fitted series of the blade-element model: the explanation in docs/physics.md checked."""
import pytest

from insect_aero.inflow import InflowModel
from insect_aero.insects import BUILTIN_INSECTS, load_insect
from insect_stability.derivative_terms import derivative_terms
from insect_stability.derivatives import DERIVATIVE_NAMES, compute_derivatives
from insect_stability.trim import solve_trim


@pytest.mark.parametrize("name", BUILTIN_INSECTS)
def test_terms_equal_the_fitted_parts_without_inflow(name):
    """Without inflow the rotational part is (R1) + (R2) and the added-mass part -omega_b x P_mean,
    -V x P_mean exactly (the loads are at most quadratic in one disturbance; symmetric points make
    the cubic's tangent the linear coefficient)."""
    insect = load_insect(name)
    trim = solve_trim(insect).require()
    result = compute_derivatives(insect, trim)
    terms = derivative_terms(insect, trim)
    rot = result.breakdown["rotational"].as_dict()
    for key in DERIVATIVE_NAMES:
        predicted = terms.rotational_chordwise_velocity[key] + terms.rotational_body_rate.get(key, 0.0)
        assert predicted == pytest.approx(rot[key], rel=1e-6, abs=1e-7), key
    am = result.breakdown["added_mass"].as_dict()
    expected = {"Xq": terms.added_mass_rotating_frame["Xq"], "Zq": terms.added_mass_rotating_frame["Zq"],
                "Mu": terms.added_mass_munk["Mu"], "Mw": terms.added_mass_munk["Mw"],
                "Xu": 0.0, "Zu": 0.0, "Xw": 0.0, "Zw": 0.0, "Mq": 0.0}
    # the identities hold for the exact cycle integral; the 120-phase rectangle rule applied to the
    # analytic dP/dt leaves up to 6e-7 (measured; the derivatives are of order 1)
    for key, value in expected.items():
        assert am[key] == pytest.approx(value, rel=1e-5, abs=2e-6), key
    # the same mean impulse makes both: X_q(added mass) = -M_u(added mass)
    assert terms.added_mass_rotating_frame["Xq"] == pytest.approx(-terms.added_mass_munk["Mu"], rel=1e-12)


def test_rotating_frame_term_holds_with_inflow():
    """F_mean = -omega_b x P_mean at any body velocity: X_q(added mass) = -P_z with the inflow too
    (the re-solved v makes the q-series non-polynomial: the cubic fit's tangent is off by 2e-5, measured)."""
    insect = load_insect("hoverfly")
    trim = solve_trim(insect, inflow=InflowModel("uniform")).require()
    result = compute_derivatives(insect, trim)
    terms = derivative_terms(insect, trim)
    assert result.breakdown["added_mass"].Xq == pytest.approx(terms.added_mass_rotating_frame["Xq"], rel=1e-4)
