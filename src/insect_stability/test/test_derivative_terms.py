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


def _frozen_part_tangents(insect, trim, part):
    """The derivatives of one load part with the inflow frozen at trim (cubic-fit tangents of
    the series, as compute_derivatives fits them)."""
    import numpy as np
    from insect_aero.blade_element import wing_model
    from insect_aero.cycle_means import cycle_geometry
    from insect_aero.inflow import mean_loads
    from insect_aero.nondim import reference_scales
    from insect_stability.derivatives import SERIES_POINTS, _tangents
    model, scales, kin = wing_model(insect), reference_scales(insect), trim.kinematics
    geometry = cycle_geometry(model, kin)

    def row(**state):
        mc = mean_loads(trim.inflow, insect, model, kin, scales, induced_m_s=trim.inflow_state, geometry=geometry,
                        **state)[0].part(part)
        return (mc.x_nd, mc.z_nd, mc.m_nd)
    base = np.array(row())
    out = {}
    for var in "uwq":
        data = np.array([row(**{f"{var}_nd": float(v)}) for v in SERIES_POINTS]) - base
        x, z, m = _tangents(np.asarray(SERIES_POINTS), data)[0]
        out.update({f"X{var}": x, f"Z{var}": z, f"M{var}": m})
    return out


@pytest.mark.parametrize("name, spec", [("hoverfly", "local"), ("bumblebee", "local:1:8"), ("hoverfly", "uniform")])
def test_terms_equal_the_frozen_inflow_parts_with_inflow(name, spec):
    """With the inflow frozen at trim the loads are again at most quadratic in one disturbance:
    the rotational part is (R1) + (R2) with v_c relative to the air, the added-mass part the
    impulse terms of (A1) plus the moving air's Munk term (A2), exactly (to the rectangle rule's
    6e-7, as without inflow); the local cell field's M_q(added mass) is the air's term alone."""
    from insect_aero.inflow import inflow_from_spec
    insect = load_insect(name)
    trim = solve_trim(insect, inflow=inflow_from_spec(spec)).require()
    terms = derivative_terms(insect, trim)
    rot = _frozen_part_tangents(insect, trim, "rotational")
    for key in DERIVATIVE_NAMES:
        predicted = terms.rotational_chordwise_velocity[key] + terms.rotational_body_rate.get(key, 0.0)
        assert predicted == pytest.approx(rot[key], rel=1e-6, abs=1e-7), key
    am = _frozen_part_tangents(insect, trim, "added_mass")
    air = terms.added_mass_munk_air
    expected = {"Xq": terms.added_mass_rotating_frame["Xq"], "Zq": terms.added_mass_rotating_frame["Zq"],
                "Mu": terms.added_mass_munk["Mu"] + air["Mu"], "Mw": terms.added_mass_munk["Mw"] + air["Mw"],
                "Mq": air["Mq"], "Xu": 0.0, "Zu": 0.0, "Xw": 0.0, "Zw": 0.0}
    for key, value in expected.items():
        assert am[key] == pytest.approx(value, rel=1e-5, abs=2e-6), key
    assert abs(air["Mu"]) > 1e-3            # the air's Munk term is there with the inflow
