"""The local (annulus x stroke-sector) inflow: the cell grid, the momentum balance of every cell at
trim and at every series point for the five insects, the pitch-rate response cell by cell, and
the disk-level consistency with the uniform model."""
import math

import numpy as np
import pytest

from insect_aero import local_inflow
from insect_aero.blade_element import BodyMotion, wing_model
from insect_aero.cycle_means import cycle_geometry, sample_times
from insect_aero.inflow import InflowModel, mean_loads
from insect_aero.insects import BUILTIN_INSECTS, load_insect
from insect_aero.nondim import reference_scales
from insect_stability.derivatives import compute_derivatives
from insect_stability.trim import solve_trim

LOCAL = InflowModel("local")


@pytest.fixture(scope="module")
def local_runs():
    out = {}
    for name in BUILTIN_INSECTS:
        insect = load_insect(name)
        trim = solve_trim(insect, inflow=LOCAL).require()
        out[name] = (insect, trim, compute_derivatives(insect, trim))
    return out


@pytest.mark.parametrize("n_sectors", [2, 5, 16])
def test_cells_tile_the_disk_and_the_weights_are_a_partition_of_unity(n_sectors):
    insect = load_insect("hoverfly")
    model = wing_model(insect)
    kin = solve_trim(insect).require().kinematics
    grid = local_inflow.cell_grid(model, kin, sample_times(kin, 400), n_sectors, 1.0)
    # two wings: sum of r dr dPhi = Phi R^2 (the uniform disk)
    assert 2.0 * grid.area_m2.sum() == pytest.approx(kin.stroke_amplitude_rad * insect.wing_length_m ** 2, rel=1e-12)
    assert np.allclose(grid.weights.sum(axis=1), 1.0, rtol=0, atol=1e-14)
    assert np.allclose(grid.weight_rates_per_s.sum(axis=1), 0.0, atol=1e-9)
    # the rate is the time derivative of the weight (central differences along the samples)
    t = sample_times(kin, 400)
    fd = (np.roll(grid.weights, -1, axis=0) - np.roll(grid.weights, 1, axis=0)) / (2 * (t[1] - t[0]))


    smooth = np.abs(grid.weight_rates_per_s) > 0

    assert np.median(np.abs(fd - grid.weight_rates_per_s)[smooth]) < 0.05 * np.abs(grid.weight_rates_per_s[smooth]).max()



@pytest.mark.parametrize("name", BUILTIN_INSECTS)
def test_cell_momentum_balance_at_trim_and_disk_thrust_is_the_weight(name, local_runs):
    insect, trim, result = local_runs[name]
    model = wing_model(insect)
    scales = reference_scales(insect)
    _means, sol = mean_loads(LOCAL, insect, model, trim.kinematics, scales, induced_m_s=trim.induced_field_m_s)
    weight = insect.mass_kg * insect.gravity_m_s2
    # the circulatory cell thrusts add up to the disk thrust, which the trim makes W cos(beta)
    assert sol.thrust_n == pytest.approx(weight * math.cos(insect.stroke_plane_angle_rad), rel=1e-3)
    assert abs(sol.residual_n) <= local_inflow.CELL_ACCEPT_TOLERANCE * 0.5 * weight
    # the disk-mean induced velocity is of the uniform (Rankine-Froude) size, and below it: a
    # non-uniform field carries the same thrust with a smaller mean (sum v^2 dA fixed)
    uniform = solve_trim(insect, inflow=InflowModel("uniform")).require().induced_velocity_m_s
    assert 0.85 * uniform < trim.induced_velocity_m_s < uniform
    # every series point converged
    for s in result.series:
        assert np.all(np.abs(s.inflow_residual_n) <= local_inflow.CELL_ACCEPT_TOLERANCE * 0.5 * weight)
        # the cubic fits stay smooth: RMS residual below 1% of the series' range
        span = max(float(np.ptp(getattr(s, f))) for f in ("x_nd", "z_nd", "m_nd"))
        assert s.fit_rms < 0.01 * span


def test_field_solve_from_a_far_start_finds_the_trim_field():
    insect = load_insect("hoverfly")
    trim = solve_trim(insect, inflow=LOCAL).require()
    _m, sol = mean_loads(LOCAL, insect, wing_model(insect), trim.kinematics, reference_scales(insect),
                         start_m_s=0.5 * trim.induced_velocity_m_s)
    assert np.allclose(sol.field_m_s, trim.induced_field_m_s, rtol=0, atol=1e-4 * trim.induced_velocity_m_s)


def test_pitch_rate_raises_the_inflow_behind_and_lowers_it_ahead():
    """(L3): with q > 0 (nose up) the cells ahead of the centre of mass climb (less inflow), the
    ones behind sink (more): the local field responds to q, the uniform one only through the
    centroid."""
    insect = load_insect("hoverfly")
    trim = solve_trim(insect, inflow=LOCAL).require()
    model = wing_model(insect)
    scales = reference_scales(insect)
    kin = trim.kinematics
    grid = local_inflow.cell_grid(model, kin, sample_times(kin, 120), LOCAL.n_sectors, 1.0)
    _m, sol = mean_loads(LOCAL, insect, model, kin, scales, q_nd=0.05, start_m_s=trim.induced_field_m_s)
    change = sol.field_m_s - trim.induced_field_m_s
    x = grid.centre_xz_m[..., 0]
    outer = grid.area_m2 > np.median(grid.area_m2)
    ahead, behind = outer & (x > 0.3 * x.max()), outer & (x < 0.3 * x.min())
    assert change[ahead].mean() < 0 < change[behind].mean()


def test_sector_count_dependence_is_bounded(local_runs):
    """The cell choice (n_phi = 8, 16, 32): the derivatives move by less than 15% of the largest
    one between 16 and 32 sectors (the numbers for all three are in docs/paper_comparison.md)."""
    insect, trim16, r16 = local_runs["hoverfly"]
    fine = InflowModel("local", 1.0, 32)
    trim32 = solve_trim(insect, inflow=fine).require()
    r32 = compute_derivatives(insect, trim32)
    a, b = r16.derivatives.as_dict(), r32.derivatives.as_dict()
    scale = max(abs(v) for v in a.values())
    assert max(abs(a[k] - b[k]) for k in a) < 0.15 * scale
    assert abs(trim32.alpha_down_deg - trim16.alpha_down_deg) < 1.0


def test_local_cells_see_the_q_x_climb():
    grid_body = BodyMotion(q_rad_s=10.0)
    insect = load_insect("hoverfly")
    model = wing_model(insect)
    kin = solve_trim(insect).require().kinematics
    grid = local_inflow.cell_grid(model, kin, sample_times(kin, 60), 8, 1.0)
    climb, edgewise = local_inflow.cell_velocities(grid, grid_body)
    x, z = grid.centre_xz_m[..., 0], grid.centre_xz_m[..., 1]
    nx, nz = grid.normal_up
    assert np.allclose(climb, 10.0 * z * nx - 10.0 * x * nz, rtol=1e-14, atol=1e-15)
    assert cycle_geometry(model, kin, 60).n_phase == 60
