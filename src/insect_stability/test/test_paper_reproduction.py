"""Tables 4 and 5 (and 2's C_G) recomputed from the paper's Table 3 + Table 1, within the
tolerance that the printed rounding allows (insect_stability.paper), and the known misprint."""
import numpy as np
import pytest

from insect_aero.insects import PAPER_INSECTS, load_insect
from insect_stability.derivatives import DERIVATIVE_NAMES, StabilityDerivatives
from insect_stability.paper import (KNOWN_MISPRINTS, _deviation, _evaluate,
                                    eigen_from_paper_derivatives, load_paper_tables,
                                    paper_derivatives, propagated_half_widths)


@pytest.fixture(scope="module")
def repro():
    return {name: eigen_from_paper_derivatives(name) for name in PAPER_INSECTS}


def test_citation_kept_in_data():
    assert "Sun, Wang & Xiong (2007)" in load_paper_tables()["source"]
    assert any("cranefly" in m for m in load_paper_tables()["known_misprints"])


@pytest.mark.parametrize("name", ["hoverfly", "dronefly"])
def test_high_frequency_insects_reproduce_every_printed_value(repro, name):
    r = repro[name]
    assert len(r.checks) == 31       # C_G, 8 Table 4, 4 Table 7, 18 Table 5 values
    assert r.inconsistencies == (), [c.as_dict() for c in r.inconsistencies]


@pytest.mark.parametrize("name", PAPER_INSECTS)
def test_table4_imaginary_parts_and_subsidences_in_uc_units_reproduced(repro, name):
    by_key = {(c.table, c.quantity): c for c in repro[name].checks}
    for col in ("mode1_imag_Uc", "mode2_Uc", "mode3_Uc", "mode2_n", "mode3_n"):
        assert by_key[("table4", col)].within, by_key[("table4", col)].as_dict()


def test_known_misprint_is_flagged_and_it_is_the_only_gross_inconsistency(repro):
    gross = [(name, c.table, c.quantity) for name, r in repro.items() for c in r.gross_inconsistencies]
    assert gross == [("cranefly", "table4", "mode1_real_n")]
    cf = repro["cranefly"]
    assert cf.flagged_known_misprints and cf.missed_known_misprints == ()
    real = next(c for c in cf.checks if c.quantity == "mode1_real_n")
    assert real.known_misprint and not real.within and real.printed == 0.033
    assert real.severity > 50       # ~94 tolerances: a digit slip, not rounding
    # the consistent value the json note gives: 0.35 +- 0.72i
    m1 = cf.analysis.modes[0]
    assert m1.eigenvalue_n.real == pytest.approx(0.35, abs=0.005)
    assert m1.eigenvalue_n.imag == pytest.approx(0.72, abs=0.005)
    for name, r in repro.items():
        for c in r.inconsistencies:
            assert c.known_misprint == ((c.table, name, c.quantity) in KNOWN_MISPRINTS)


def test_marginal_inconsistencies_stay_marginal(repro):
    # Measured: cranefly and hawkmoth have values 1-4.4 tolerances out (documented in
    # docs/paper_comparison.md); none may grow towards a gross one.
    for name, r in repro.items():
        for c in r.inconsistencies:
            if not c.gross:
                assert c.severity < 5.0, (name, c.as_dict())
                assert name in ("cranefly", "hawkmoth")


def test_a_wrong_printed_value_would_be_caught(repro):
    # The tolerance is tight enough to catch a last-digit error: hoverfly mode 2 printed -0.022;
    # -0.025 would be out of tolerance.
    c = next(c for c in repro["hoverfly"].checks if c.quantity == "mode2_Uc")
    assert abs(c.computed - (-0.022)) <= c.tolerance
    assert abs(c.computed - (-0.025)) > c.tolerance


def test_first_order_propagation_bounds_a_monte_carlo_sample():
    # Validates the first-order worst-case bound: random Table 3 values inside the +-0.005 box
    # never move a Table 4 quantity more than the propagated half-width (plus 10 % for the
    # second-order terms the linear bound leaves out).
    rng = np.random.default_rng(7)
    for name in ("hoverfly", "cranefly"):
        d = paper_derivatives(name)
        insect = load_insect(name)
        t3, _ = propagated_half_widths(d, insect)
        center = _evaluate(d, insect)
        base = np.array([getattr(d, n) for n in DERIVATIVE_NAMES])
        worst = dict.fromkeys(center, 0.0)
        for _ in range(300):
            q = _evaluate(StabilityDerivatives(*(base + rng.uniform(-0.005, 0.005, base.size))), insect)
            for key in center:
                worst[key] = max(worst[key], _deviation(key, q[key], center[key]))
        for key in center:
            if key[0] == "table4":
                assert worst[key] <= 1.1 * t3[key] + 1e-15, (name, key, worst[key], t3[key])
