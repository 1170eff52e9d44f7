"""``local`` inflow: blade-element momentum theory per cell of the swept disk.

Cells (docs/physics.md, "Local inflow"): the blade-element annuli of one wing (strip i at r_i,
width dr) x ``n_sectors`` equal stroke-angle sectors j of [phi_bar - Phi/2, phi_bar + Phi/2]
(node stroke angle phi_j at the sector centre); area dA_ij = r_i dr dPhi, dPhi = Phi / n_sectors,
so the cells of the two wings add up to the uniform disk Phi R^2. Each cell has its own induced
velocity v_ij along -n_up (n_up the stroke-plane normal, as in ``uniform``) and its own
momentum balance

    dT_ij = 2 rho (dA_ij / k^2) v_ij sqrt(V_t,ij^2 + (V_c,ij + v_ij)^2)                     (L1)
    dT_ij = (1/N) sum_n w_j(phi_n) F_i(t_n) . n_up                                          (L2)
    V_c,ij = (V + omega_b x p_ij) . n_up,  p_ij = hinge + r_i e_span(phi_j)                 (L3)

F_i the circulatory (translational + rotational) force of strip i at sample n (the added-mass
force is the rate of the bound impulse, not a momentum flux into the wake, and its cycle mean
is zero), w_j the piecewise-linear ("hat") weights of the sample's stroke angle on the sector
nodes (constant beyond the first and last node, so that sum_j w_j = 1 and the integral of w_j
over the stroke is dPhi for every j). The air a strip sees is interpolated with the same
weights, a_i(t) = -n_up sum_j w_j(phi(t)) v_ij, with the material rate along the strip path
-n_up sum_j dw_j/dt v_ij: the field is continuous in phi, so the loads and the cycle means stay
smooth in the body state (a sector-wise constant field would jump as the strip crosses a
sector edge). (L3) carries the pitch-rate term: with q > 0 (nose up) the cells ahead of the
centre of mass climb and those behind sink, so the inflow responds to q cell by cell.

Cells against their own wake: where the far air comes through a cell against its induced flow
(the vortex-ring region, in which momentum theory is not valid), v sqrt(V_t^2 + (V_c + v)^2) is
not monotone in v, (L1) can have three roots and Newton's method jumps between them (measured:
the root annuli of every insect in the w- and q-series). The cells therefore use

    dT_ij = 2 rho (dA_ij / k^2) v_ij sqrt(V_t^2 + V_c^2 + (V_c + v_ij)^2)                (L1a)

(ASSUMPTION, a regularisation without a constant): its momentum side increases with v for every
V_c (d/dv = [V_t^2 + 2 V_c^2 + 3 V_c v + 2 v^2] / sqrt(...) > 0), so each cell has one root, and
it differs from (L1) only at second order in the far-air velocity (relative V_c^2 / (2 v^2)):
at the hovering trim every cell has V_c = V_t = 0, so (L1a) and (L1) have the same value and the
same first derivatives in u, w, q and v, and the stability derivatives (tangents at trim) are
those of (L1). ``reversed_flow_thrust_fraction`` reports the share of the thrust in cells with
the far air opposing and exceeding their induced flow.

In the wingbeat-resolved simulation the field is linearised in the body state about trim
(:class:`LinearisedField`, docs/physics.md (L4)-(L5)) and interpolated with the same weights.

(L1a)-(L2) couple v_ij only to v_i,j-1 and v_i,j+1 (a sample's air comes from two neighbouring
nodes; a strip's loads depend on its own air only), so the Jacobian is block-diagonal per strip
and tridiagonal within: Newton's method with that Jacobian from three coloured finite
differences (sectors j mod 3 = 0, 1, 2 perturbed together) and the analytic momentum part.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from insect_aero.blade_element import (BodyMotion, StripAir, WingGeometry, WingModel, body_motion_components,
                                      right_wing_strip_forces)
from insect_aero.kinematics import WingKinematicsParams, wing_angles

DEFAULT_SECTORS = 16
#: Newton stops when every cell residual is below this fraction of the wing's thrust. Not
#: smaller: a strip's lift jumps where its normal velocity changes sign at a sample (C_L(0) =
#: 0.03 of the fit, blade_element.py), so a cell's thrust has steps of up to ~6e-7 of the wing's
#: thrust in v (measured: Newton then cycles between two values 1e-4 m/s apart).
CELL_RESIDUAL_TOLERANCE = 1e-6
CELL_MAX_ITERATIONS = 60
#: after CELL_MAX_ITERATIONS, the best iterate is accepted if its largest cell residual is below
#: this fraction of the wing's thrust: the innermost stroke-end cells (chord larger than the arc
#: they sweep, thrust ~1e-4 of the wing's) can have a thrust that grows with v as fast as the
#: momentum flux, and no exact root (measured: hawkmoth at q+ = 0.1, residual 7e-5)
CELL_ACCEPT_TOLERANCE = 1e-4
#: finite-difference step of the Jacobian, fraction of the start field's largest value
JACOBIAN_STEP = 1e-7
#: largest change of a cell's v in one Newton step, fraction of the start field's largest value
MAX_STEP_FRACTION = 0.25


@dataclass(frozen=True)
class CellGrid:
    """The cells of one wing's half of the disk and the hat weights of the wingbeat samples."""

    n_sectors: int
    weights: np.ndarray            # (N, J) w_j(phi(t_n))
    weight_rates_per_s: np.ndarray  # (N, J) dw_j/dt
    area_m2: np.ndarray            # (S, J) dA_ij (one wing)
    effective_area_m2: np.ndarray  # (S, J) dA_ij / k^2
    centre_xz_m: np.ndarray        # (S, J, 2) body-axis x, z of the cell centres about the CM
    normal_up: tuple[float, float]
    air_density_kg_m3: float


def hat_weights(kin: WingKinematicsParams, stroke_rad: np.ndarray, stroke_rate_rad_s: np.ndarray,
                n_sectors: int) -> tuple[np.ndarray, np.ndarray]:
    """(N, J) hat weights w_j of the stroke angles on the sector nodes of ``kin`` (constant
    beyond the first and last node) and their rates dw_j/dt; elementwise in the samples, so a
    sample's weights are the same floats among N samples or alone."""
    amplitude = kin.stroke_amplitude_rad
    start = kin.mean_stroke_rad - 0.5 * amplitude
    # node coordinate s = xi J - 1/2 of each sample (xi in [0, 1] along the stroke)
    s = (np.asarray(stroke_rad, dtype=float) - start) / amplitude * n_sectors - 0.5
    s_rate = np.asarray(stroke_rate_rad_s, dtype=float) / amplitude * n_sectors
    low = np.clip(np.floor(s), 0, n_sectors - 2).astype(int)
    lam = np.clip(s - low, 0.0, 1.0)
    inside = (s > 0.0) & (s < n_sectors - 1)
    lam_rate = np.where(inside, s_rate, 0.0)
    n = s.shape[0]
    rows = np.arange(n)
    weights = np.zeros((n, n_sectors))
    rates = np.zeros((n, n_sectors))
    weights[rows, low] = 1.0 - lam
    weights[rows, low + 1] += lam
    rates[rows, low] = -lam_rate
    rates[rows, low + 1] += lam_rate
    return weights, rates


def cell_grid(model: WingModel, kin: WingKinematicsParams, times_s: np.ndarray, n_sectors: int,
              induced_power_factor: float) -> CellGrid:
    if n_sectors < 2:
        raise ValueError(f"the local inflow needs at least 2 stroke sectors, got {n_sectors}")
    angles = wing_angles(kin, times_s)
    amplitude = kin.stroke_amplitude_rad
    start = kin.mean_stroke_rad - 0.5 * amplitude
    weights, rates = hat_weights(kin, angles.stroke, angles.stroke_rate, n_sectors)
    strips = model.strips
    d_phi = amplitude / n_sectors
    area = np.outer(strips.radius_m * strips.width_m, np.full(n_sectors, d_phi))
    phi_nodes = start + (np.arange(n_sectors) + 0.5) * d_phi
    beta = kin.stroke_plane_angle_rad
    # e_span(phi) = (-sin phi, cos phi, 0) in stroke-plane axes; its body x, z (wing_frames.py)
    span_x, span_z = -np.sin(phi_nodes) * math.cos(beta), -np.sin(phi_nodes) * math.sin(beta)
    r = strips.radius_m[:, None]
    centre = np.stack([model.hinge_m[0] + r * span_x, model.hinge_m[2] + r * span_z], axis=-1)
    return CellGrid(n_sectors, weights, rates, area, area / induced_power_factor ** 2, centre,
                    (math.sin(beta), -math.cos(beta)), model.air_density_kg_m3)


def strip_air(grid: CellGrid, field_m_s: np.ndarray) -> StripAir:
    """The air at every strip and sample for the cell field v (S, J): -n_up sum_j w_j v_ij."""
    nx, nz = grid.normal_up
    v = grid.weights @ field_m_s.T               # (N, S)
    v_rate = grid.weight_rates_per_s @ field_m_s.T
    return StripAir(-nx * v, -nz * v, -nx * v_rate, -nz * v_rate)


def cell_thrust_n(grid: CellGrid, model: WingModel, geometry: WingGeometry, motion: np.ndarray,
                  field_m_s: np.ndarray) -> np.ndarray:
    """(L2): dT_ij (N) of one wing at the field v."""
    forces = right_wing_strip_forces(model, geometry, motion, strip_air(grid, field_m_s))
    nx, nz = grid.normal_up
    normal = forces[:, :, 0] * nx + forces[:, :, 2] * nz       # (N, S)
    return normal.T @ grid.weights / normal.shape[0]


def cell_velocities(grid: CellGrid, body: BodyMotion) -> tuple[np.ndarray, np.ndarray]:
    """(L3): climb V_c,ij and in-plane speed V_t,ij of every cell centre relative to the far air."""
    x, z = grid.centre_xz_m[..., 0], grid.centre_xz_m[..., 1]
    q = float(body.q_rad_s)
    vx = float(body.u_m_s) + q * z
    vz = float(body.w_m_s) - q * x
    nx, nz = grid.normal_up
    climb = vx * nx + vz * nz
    return climb, np.hypot(vx - climb * nx, vz - climb * nz)


def momentum_thrust_n(grid: CellGrid, field_m_s: np.ndarray, climb: np.ndarray, edgewise: np.ndarray):
    """(L1a) right-hand side (the mass-flux speed with the far air's climb speed added in
    quadrature, see the module doc) and its derivative with respect to v_ij."""
    c = 2.0 * grid.air_density_kg_m3 * grid.effective_area_m2
    speed = np.sqrt(edgewise ** 2 + climb ** 2 + (climb + field_m_s) ** 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        speed_slope = np.where(speed > 0.0, (climb + field_m_s) / speed, 0.0)
    return c * field_m_s * speed, c * (speed + field_m_s * speed_slope)


def disk_mean(grid: CellGrid, field_m_s: np.ndarray) -> float:
    """Area-weighted disk mean of the cell field (the value comparable with ``uniform``'s v)."""
    return float(np.sum(grid.area_m2 * field_m_s) / np.sum(grid.area_m2))


def solve_cells(grid: CellGrid, model: WingModel, geometry: WingGeometry, body: BodyMotion,
                start_m_s: np.ndarray) -> tuple[np.ndarray, float, float, int]:
    """Solve (L1a), (L2), (L3) for the field v (S, J) by Newton's method from ``start_m_s``.

    Returns (field, pair thrust N, largest cell residual N, strip-force evaluations). Raises
    ValueError (with the residual) if it does not converge."""
    motion = body_motion_components(body)
    climb, edgewise = cell_velocities(grid, body)
    v = np.array(start_m_s, dtype=float)
    max_step = MAX_STEP_FRACTION * max(float(np.max(np.abs(v))), 1e-3)
    n_s, n_j = v.shape
    step = JACOBIAN_STEP * max(float(np.max(np.abs(v))), 1e-3)
    colours = [(np.arange(n_j) % 3) == c for c in range(3)]
    owner = np.empty((3, n_j), dtype=int)          # the sector of colour c in {m-1, m, m+1}
    for c in range(3):
        for m in range(n_j):
            owner[c, m] = next((j for j in (m - 1, m, m + 1) if 0 <= j < n_j and j % 3 == c), -1)
    evaluations = 0
    best = (math.inf, v, 0.0)
    for iteration in range(CELL_MAX_ITERATIONS):
        thrust = cell_thrust_n(grid, model, geometry, motion, v)
        evaluations += 1
        mom, mom_slope = momentum_thrust_n(grid, v, climb, edgewise)
        g = thrust - mom
        scale = max(abs(float(np.sum(thrust))), 1e-300)
        worst = float(np.max(np.abs(g)))
        if worst <= CELL_RESIDUAL_TOLERANCE * scale:
            return v, 2.0 * float(np.sum(thrust)), worst, evaluations
        if worst < best[0]:
            best = (worst, v, 2.0 * float(np.sum(thrust)))
        jac = np.zeros((n_s, n_j, n_j))
        for c in range(3):
            dv = np.where(colours[c], step, 0.0)[None, :]
            d_thrust = (cell_thrust_n(grid, model, geometry, motion, v + dv) - thrust) / step
            evaluations += 1
            for m in range(n_j):
                j = owner[c, m]
                if j >= 0:
                    jac[:, m, j] = d_thrust[:, m]
        jac[:, np.arange(n_j), np.arange(n_j)] -= mom_slope
        # Newton step, each cell's change limited (a safeguard for far starts)
        v = v + np.clip(-np.linalg.solve(jac, g[..., None])[..., 0], -max_step, max_step)
    if best[0] <= CELL_ACCEPT_TOLERANCE * 0.5 * abs(best[2]):
        return best[1], best[2], best[0], evaluations
    raise ValueError(f"local momentum balance did not converge after {CELL_MAX_ITERATIONS} Newton "
                     f"iterations (largest cell residual {best[0]:.3g} N)")


def reversed_flow_thrust_fraction(grid: CellGrid, body: BodyMotion, field_m_s: np.ndarray) -> float:
    """Share of the cells' |momentum thrust| in cells whose far-air velocity opposes their
    induced flow and exceeds it (outside the validity of momentum theory)."""
    climb, edgewise = cell_velocities(grid, body)
    mom = np.abs(momentum_thrust_n(grid, field_m_s, climb, edgewise)[0])
    reversed_ = np.sign(field_m_s) * -climb > np.abs(field_m_s)
    total = float(np.sum(mom))
    return float(np.sum(mom[reversed_])) / total if total > 0 else 0.0


#: stroke-angle samples whose strip-air coefficients a linearised field keeps (a wingbeat of the
#: simulation has 2 x steps_per_wingbeat of them; the kinematics repeat every wingbeat)
FIELD_CACHE_SIZE = 8192


@dataclass(frozen=True, eq=False)
class LinearisedField:
    """The cell field of the wingbeat-resolved simulation, quasi-steady and linear in the body
    state x = (u, w, q) (SI):  v_ij(x) = v_ij,trim + sum_m dv_ij/dx_m x_m, the tangents of the
    momentum solve at trim (``DerivativeResult.induced_field_slopes``), on the sector nodes of
    the trim kinematics. The air a strip sees at stroke angle phi is interpolated with the hat
    weights of the analysis, a_i = -n_up sum_j w_j(phi) v_ij(x), with the material rate along the
    strip path -n_up sum_j dw_j/dt v_ij(x) in the added mass (as in ``strip_air``; the rate of
    the field itself through dx/dt is of the order of the body-acceleration added mass, which the
    simulation leaves out, docs/dynamics.md)."""

    kinematics: WingKinematicsParams
    n_sectors: int
    #: (4, S, J): v_trim (m/s), dv/du (-), dv/dw (-), dv/dq (m/s per rad/s)
    components: np.ndarray
    normal_up: tuple[float, float]
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def coefficients(self, stroke_rad: float, stroke_rate_rad_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(4, S) strip coefficients of sum_j w_j v_ij on (1, u, w, q) and those of its rate,
        at the stroke angle and rate of one sample (cached by their exact values)."""
        key = (stroke_rad, stroke_rate_rad_s)
        out = self._cache.get(key)
        if out is None:
            w, rate = hat_weights(self.kinematics, np.array([stroke_rad]), np.array([stroke_rate_rad_s]),
                                  self.n_sectors)
            out = (self.components @ w[0], self.components @ rate[0])
            if len(self._cache) < FIELD_CACHE_SIZE:
                self._cache[key] = out
        return out

    def strip_air(self, stroke_rad: float, stroke_rate_rad_s: float, u, w, q) -> StripAir:
        """The per-strip air of one sample for the body state (u, w, q): floats (a (1, S) air)
        or arrays (B,) (a (B, S) air)."""
        c, c_rate = self.coefficients(stroke_rad, stroke_rate_rad_s)
        if np.ndim(u) == 0:
            v = (c[0] + u * c[1] + w * c[2] + q * c[3])[None, :]
            v_rate = (c_rate[0] + u * c_rate[1] + w * c_rate[2] + q * c_rate[3])[None, :]
        else:
            u, w, q = (np.asarray(x, dtype=float)[:, None] for x in (u, w, q))
            v = c[0] + u * c[1] + w * c[2] + q * c[3]
            v_rate = c_rate[0] + u * c_rate[1] + w * c_rate[2] + q * c_rate[3]
        nx, nz = self.normal_up
        return StripAir(-nx * v, -nz * v, -nx * v_rate, -nz * v_rate)


def linearised_field(kin: WingKinematicsParams, n_sectors: int, trim_field_m_s: np.ndarray,
                     slopes_si: np.ndarray) -> LinearisedField:
    """The :class:`LinearisedField` of the trim field (S, J) and its SI slopes (3, S, J)."""
    beta = kin.stroke_plane_angle_rad
    components = np.ascontiguousarray(np.concatenate([np.asarray(trim_field_m_s, dtype=float)[None],
                                                      np.asarray(slopes_si, dtype=float)]))
    return LinearisedField(kin, int(n_sectors), components, (math.sin(beta), -math.cos(beta)))
