"""The terms inside the rotational and added-mass parts of the derivatives (docs/physics.md,
"What makes X_q, M_u and M_q"), computed in closed form at the trim state and compared with the
fitted series of the load parts.

Rotational part (blade_element.py): per strip F = C_rot rho dr c^2 v_c Omega_s e_n at the mid-chord
p_m, Omega_s = (omega_rel + q e_y) . e_s = psi_dot + q (e_y . e_s), v_c = (V + q e_y x p_a +
omega_rel x r e_s) . e_c. Its derivatives at the trim state are exactly two cycle means:

    body pitch rate in Omega_s:   d/dq  <- C_rot rho dr c^2 v_c0 (e_y . e_s) e_n            (R1)
    chordwise velocity:           d/dx  <- C_rot rho dr c^2 psi_dot (dv_c/dx) e_n,          (R2)
                                  dv_c/du = e_c,x, dv_c/dw = e_c,z, dv_c/dq = (e_y x p_a) . e_c

(moments: p_m x the force), x one of u, w, q; v_c0 includes the trim induced velocity.

Added-mass part, complete impulse form (P = m_a v_nm e_n per strip, F = -dP/dt in the inertial
frame, M = p_m x F - v_m x P): for a body in steady motion (V, omega_b constant in body axes) P is
periodic in body axes, dP/dt|inertial = dP/dt|body + omega_b x P, and integrating by parts over a
wingbeat gives the exact cycle means
    F_mean = -omega_b x P_mean,      M_mean = -V x P_mean - omega_b x L_mean,   L = sum p_m x P,
where V is the body velocity relative to the far air. With an inflow the strips see the air
moving at a_i(t) (uniform: a = -v n_up; local: the interpolated cell field, a_i(t) = -n_up
sum_j w_j(phi(t)) v_ij), the Munk term is -(v_m - a_i) x P_i, and the same integration gives

    M_mean = -V x P_mean - omega_b x L_mean + sum_i <a_i x P_i>                          (A2)

(F_mean is unchanged: P stays periodic in body axes, since the field is fixed in body axes and
the strips sweep through it periodically). Hence, with P_mean the mean fluid impulse of the
trimmed wing pair (relative to the air) and the inflow frozen,
    X_q (rotating-frame term)  = -P_z,     Z_q = +P_x,
    M_u (Munk moment)          = +P_z + sum_i <a_i x dP_i/du>_y   (the air's Munk term),
    M_w                        = -P_x + sum_i <a_i x dP_i/dw>_y,   M_q = sum_i <a_i x dP_i/dq>_y,
    dP_i/dx = m_a (dv_nm/dx) e_n,  dv_nm/du = e_n,x,  dv_nm/dw = e_n,z,  dv_nm/dq = (e_y x p_m) . e_n
(non-dimensional: P U / (0.5 rho U^2 S_t c)). The (omega_b x L)_y term vanishes: omega_b is along y.
For a uniform a the air's term is a x dP_mean/dx (v dP_x/du for beta = 0); without inflow it is zero.
These are the frozen-inflow tangents; the inflow response (the field's change with x) is the
fitted breakdown's ``inflow_response``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from insect_aero.blade_element import BodyMotion, WingModel, both_wing_loads, wing_geometry, wing_loads, wing_model
from insect_aero.cycle_means import DEFAULT_PHASES, sample_times
from insect_aero.inflow import actuator_disk, effective_body_velocity_m_s
from insect_aero.insects import InsectParams
from insect_aero.kinematics import wing_angles
from insect_aero.local_inflow import cell_grid, strip_air
from insect_aero.nondim import reference_scales
from insect_aero.wing_frames import wing_frames

from .trim import TrimResult


@dataclass(frozen=True)
class DerivativeTerms:
    """Closed-form terms of the derivatives at a trim (non-dimensional, as Table 3)."""

    mean_impulse_nd: tuple[float, float]                 # (P_x, P_z) U / (0.5 rho U^2 S_t c)
    added_mass_rotating_frame: dict                      # Xq, Zq of -omega_b x P_mean
    added_mass_munk: dict                                # Mu, Mw of -V x P_mean (body velocity only)
    rotational_body_rate: dict                           # Xq, Zq, Mq of (R1)
    rotational_chordwise_velocity: dict                  # the nine of (R2)
    #: Mu, Mw, Mq of sum_i <a_i x dP_i/dx> (A2): the Munk term of the moving air (zero without inflow)
    added_mass_munk_air: dict

    def as_dict(self) -> dict:
        return {"mean_impulse_nd": {"x": self.mean_impulse_nd[0], "z": self.mean_impulse_nd[1]},
                "added_mass_rotating_frame": dict(self.added_mass_rotating_frame),
                "added_mass_munk": dict(self.added_mass_munk),
                "added_mass_munk_air": dict(self.added_mass_munk_air),
                "rotational_body_rate": dict(self.rotational_body_rate),
                "rotational_chordwise_velocity": dict(self.rotational_chordwise_velocity)}


def _cross_y(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """y component of a x b for (..., 3) arrays."""
    return a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]


def derivative_terms(insect: InsectParams, trim: TrimResult, model: WingModel | None = None,
                     n_phase: int = DEFAULT_PHASES) -> DerivativeTerms:
    model = model if model is not None else wing_model(insect)
    scales = reference_scales(insect)
    kin = trim.kinematics
    angles = wing_angles(kin, sample_times(kin, n_phase))
    frames = wing_frames(angles, kin.stroke_plane_angle_rad)
    n, n_strips = len(angles), len(model.strips.radius_m)
    if trim.inflow.name == "local":
        # the cell field at trim, interpolated per strip and sample (the analysis's strip air)
        grid = cell_grid(model, kin, sample_times(kin, n_phase), trim.inflow.n_sectors,
                         trim.inflow.induced_power_factor)
        air = strip_air(grid, trim.induced_field_m_s)
        loads = wing_loads(model, wing_geometry(model, angles, frames), BodyMotion(), air).both_wings()
        v_eff = -np.stack([air.u_m_s, np.zeros_like(air.u_m_s), air.w_m_s], axis=-1)   # (N, S, 3)
    else:
        u_eff, w_eff = 0.0, 0.0
        if trim.inflow.active:
            disk = actuator_disk(insect, kin, trim.inflow.induced_power_factor)
            u_eff, w_eff = effective_body_velocity_m_s(disk, trim.induced_velocity_m_s, 0.0, 0.0)
        loads = both_wing_loads(model, angles, BodyMotion(u_m_s=u_eff, w_m_s=w_eff), frames)
        v_eff = np.broadcast_to(np.array([u_eff, 0.0, w_eff]), (n, n_strips, 3))
    impulse = loads.added_mass_impulse_n_s.mean(axis=0)
    # derivative of a force (N) per unit q (rad/s) -> per unit q+ = q c / U, over 0.5 rho U^2 S_t
    per_q = scales.velocity_m_s / scales.chord_m
    force_nd, moment_nd = scales.force_n, scales.moment_nm
    px, pz = impulse[0] * per_q / force_nd, impulse[2] * per_q / force_nd
    # = P U / (q_s c): per unit u+ (u = u+ U) of -V x P, over q_s c

    st = model.strips
    r, c = st.radius_m, st.chord_m                          # (S,)
    x_m = (st.pitch_axis_offset_nd - 0.5) * c
    es, ec, en = frames.e_span[:, None, :], frames.e_chord[:, None, :], frames.e_normal[:, None, :]
    w_rel = frames.omega_rel_rad_s[:, None, :]
    h = np.asarray(model.hinge_m, dtype=float)
    p_a = h + r[None, :, None] * es                         # (N, S, 3) pitch-axis point
    p_m = p_a + x_m[None, :, None] * ec                     # mid-chord
    # the strips' velocity relative to the air (body velocity zero at trim): -a + om x r e_s
    v_c0 = np.sum((v_eff + r[None, :, None] * np.cross(w_rel, es)) * ec, axis=-1)   # (N, S)
    psi_dot = np.sum(w_rel * es, axis=-1)                   # omega_rel . e_s (N, S)
    e_y = np.array([0.0, 1.0, 0.0])
    weight = model.rotational_coefficient * model.air_density_kg_m3 * st.width_m * c * c   # (S,)

    def pair_means(scalar: np.ndarray) -> tuple[float, float, float]:
        """Cycle-mean (X, Z, M_y) of the wing pair for strip forces weight * scalar * e_n at p_m."""
        f = (weight * scalar)[..., None] * en
        force = 2.0 * f.sum(axis=1).mean(axis=0)
        moment = 2.0 * _cross_y(p_m, f).sum(axis=1).mean(axis=0)
        return float(force[0]), float(force[2]), float(moment)

    body_rate = pair_means(v_c0 * np.sum(e_y * es, axis=-1))
    rot_body = {"Xq": body_rate[0] * per_q / force_nd, "Zq": body_rate[1] * per_q / force_nd,
                "Mq": body_rate[2] * per_q / moment_nd}
    dvc = {"u": ec[..., 0] * np.ones_like(r), "w": ec[..., 2] * np.ones_like(r),
           "q": np.sum(np.cross(e_y, p_a) * ec, axis=-1)}
    scale = {"u": scales.velocity_m_s, "w": scales.velocity_m_s, "q": per_q}
    chordwise = {}
    for var, d in dvc.items():
        fx, fz, my = pair_means(psi_dot * d)
        chordwise.update({f"X{var}": fx * scale[var] / force_nd, f"Z{var}": fz * scale[var] / force_nd,
                          f"M{var}": my * scale[var] / moment_nd})
    u_ref = scales.velocity_m_s
    munk_scale = u_ref / moment_nd
    # (A2) the air's Munk term: 2 <sum_i (a_i x m_a (dv_nm/dx) e_n)_y> (the pair: twice the right wing)
    added_mass = 0.25 * np.pi * model.air_density_kg_m3 * st.width_m * c * c          # m_a (S,)
    a_air = -v_eff
    dvnm = {"u": en[..., 0] * np.ones_like(r), "w": en[..., 2] * np.ones_like(r),
            "q": np.sum(np.cross(e_y, p_m) * en, axis=-1)}
    munk_air = {}
    for var, d in dvnm.items():
        moment = 2.0 * float(_cross_y(a_air, (added_mass * d)[..., None] * en).sum(axis=1).mean(axis=0))
        munk_air[f"M{var}"] = moment * scale[var] / moment_nd
    return DerivativeTerms(
        mean_impulse_nd=(float(px), float(pz)),
        added_mass_rotating_frame={"Xq": float(-pz), "Zq": float(px)},
        added_mass_munk={"Mu": float(impulse[2] * munk_scale), "Mw": float(-impulse[0] * munk_scale)},
        rotational_body_rate=rot_body,
        rotational_chordwise_velocity={k: chordwise[k] for k in
                                       ("Xu", "Zu", "Mu", "Xw", "Zw", "Mw", "Xq", "Zq", "Mq")},
        added_mass_munk_air=munk_air)
