"""Identification of A: known-A recovery by both methods (pure arrays), and on the simulator."""
import numpy as np
import pytest
from scipy.linalg import expm

from insect_stability.identification import (IdentificationError, identify_equation_error,
                                             identify_stroboscopic)

# Eq. 28 structure, hoverfly-like numbers (U/c units)
A_KNOWN = np.array([[-0.0200, 0.0002, -0.033, -0.0195],
                    [-0.0006, -0.0194, 0.0, 0.0],
                    [0.0640, 0.0014, -0.0063, 0.0],
                    [0.0, 0.0, 1.0, 0.0]])
T_ND = 7.68


def _responses(a, n_per_wb, wingbeats):
    """Exact responses x(t) = expm(A t) x0 of a known A from four independent x0."""
    step = expm(a * (T_ND / n_per_wb))
    runs = []
    for x0 in np.eye(4) * 1e-3:
        x = [x0]
        for _ in range(wingbeats * n_per_wb):
            x.append(step @ x[-1])
        runs.append(np.array(x))
    return runs


def test_known_a_recovered_by_both_methods():
    n = 16
    runs = _responses(A_KNOWN, n, 40)
    s = identify_stroboscopic([r[::n] for r in runs], T_ND)
    e = identify_equation_error(runs, n, T_ND)
    np.testing.assert_allclose(s.a_matrix_nd, A_KNOWN, atol=1e-9)
    # the trapezoid running mean is second order in the sample spacing: 4e-5 at 16 samples
    np.testing.assert_allclose(e.a_matrix_nd, A_KNOWN, atol=1e-4)
    np.testing.assert_allclose(np.sort_complex(s.floquet_multipliers),
                               np.sort_complex(np.exp(np.linalg.eigvals(A_KNOWN) * T_ND)), atol=1e-10)
    assert s.relative_residual < 1e-8 and np.all(s.fit_r2 > 0.999999)


def test_known_a_recovered_with_noise():
    n = 16
    rng = np.random.default_rng(7)
    runs = [r + 1e-8 * rng.standard_normal(r.shape) for r in _responses(A_KNOWN, n, 40)]
    s = identify_stroboscopic([r[::n] for r in runs], T_ND)
    e = identify_equation_error(runs, n, T_ND)
    ev = np.sort_complex(np.linalg.eigvals(A_KNOWN))
    assert np.max(np.abs(np.sort_complex(s.eigenvalues_nd) - ev)) < 1e-3 * np.max(np.abs(ev)) * 10
    assert np.max(np.abs(np.sort_complex(e.eigenvalues_nd) - ev)) < 1e-2 * np.max(np.abs(ev))


def test_identification_rejects_bad_data():
    with pytest.raises(IdentificationError):
        identify_stroboscopic([np.full((5, 4), np.nan)], T_ND)
    with pytest.raises(IdentificationError):
        identify_stroboscopic([np.zeros((10, 4))], T_ND)
    with pytest.raises(IdentificationError):
        identify_equation_error([np.ones((3, 4))], 8, T_ND)


def test_simulator_identification_matches_floquet_hoverfly():
    """Both methods on +- disturbance responses of the coupled simulation reproduce the Floquet
    exponents of the shooting Jacobian (an independent linearisation) to 1 %."""
    from insect_aero.insects import load_insect
    from insect_sim.dynamics.rigid_body_check import rigid_body_test
    r = rigid_body_test(load_insect("hoverfly"), steps_per_wingbeat=32, wingbeats=40)
    cmp = r.comparison()
    ref = cmp["floquet-jacobian"]["eigenvalues_nd"]
    for method in ("stroboscopic", "equation-error"):
        ev = cmp[method]["eigenvalues_nd"]
        assert np.max(np.abs(ev - ref) / np.abs(ref)) < 0.01, (method, ev, ref)
    assert all(s == "ok" for s in r.statuses)
