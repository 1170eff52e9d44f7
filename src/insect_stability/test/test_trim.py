"""Hovering trim (paper §3.1): all five insects, residuals, and a clear failure without trim."""

import dataclasses
import json
from pathlib import Path

import pytest

from insect_aero.blade_element import wing_model
from insect_aero.cycle_means import mean_coefficients
from insect_aero.insects import BUILTIN_INSECTS, load_insect
from insect_aero.nondim import reference_scales
from insect_stability.trim import PAPER_TOLERANCES, TrimError, solve_trim

PAPER = json.loads((Path(__file__).parents[1] / "insect_stability" / "data" / "paper_tables.json").read_text())


@pytest.mark.parametrize("name", BUILTIN_INSECTS)
def test_trim_balances_weight_force_and_moment(name):
    insect = load_insect(name)
    trim = solve_trim(insect).require()
    # independent re-evaluation of the balance, with twice the phase resolution
    scales = reference_scales(insect)
    mc = mean_coefficients(wing_model(insect), trim.kinematics, scales, n_phase=240)
    assert abs(mc.lift - scales.weight_coefficient) < PAPER_TOLERANCES[0] / 10
    assert abs(mc.horizontal) < PAPER_TOLERANCES[1] / 10
    assert abs(mc.m_nd) < PAPER_TOLERANCES[2] / 10
    assert max(abs(r) for r in trim.residuals) < 1e-8
    assert 0 < trim.alpha_down_deg < 90 and 0 < trim.alpha_up_deg < 90


@pytest.mark.parametrize("name", ["hoverfly", "dronefly", "cranefly", "hawkmoth"])
def test_weight_coefficient_matches_table2(name):
    cg_paper = PAPER["table2_equilibrium"]["rows"][name][0]
    # Table 2 prints C_G to 2 decimals (+-0.005) from Table 1 inputs given to 2-3 significant
    # figures (Phi, r2/R, c: about +-0.3 % each, so C_G +- ~0.5 % = 0.008): 0.015 covers both
    assert reference_scales(load_insect(name)).weight_coefficient == pytest.approx(cg_paper, abs=0.015)


def test_mean_stroke_angle_sign_follows_the_hinge_offset():
    # the hinge lies ahead of the centre of mass when chi < chi_0 (hoverfly, cranefly, hawkmoth),
    # and directly above it for the dronefly (chi = chi_0): Table 2 phi_bar > 0, and 0 for DF
    for name in ("hoverfly", "cranefly", "hawkmoth"):
        assert solve_trim(load_insect(name)).mean_stroke_deg > 0
    assert abs(solve_trim(load_insect("dronefly")).mean_stroke_deg) < 1e-6


def test_no_trim_is_a_clear_failure():
    # a hoverfly beating at 40 Hz cannot carry its weight at any angle of attack
    weak = dataclasses.replace(load_insect("hoverfly"), wingbeat_frequency_hz=40.0)
    result = solve_trim(weak)
    assert not result.success
    assert "no hovering trim for hoverfly" in result.message
    with pytest.raises(TrimError, match="no hovering trim"):
        result.require()
