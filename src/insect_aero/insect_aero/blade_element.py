"""Quasi-steady blade-element aerodynamics of one flapping wing, with the body's motion.

Per strip (chord c, width dr, span position r from the hinge), with air at rest (no induced
velocity: a plain quasi-steady model, see docs/physics.md for what that implies):

* local velocity: the strip's pitch-axis point moves at  v = V + omega_b x p + omega_rel x (r e_span)
  (body translation V = (u, 0, w), body pitch rate omega_b = (0, q, 0), p = position relative to
  the body centre of mass, omega_rel = wing angular velocity relative to the body). The spanwise
  component is discarded (strip theory); v_c = v.e_chord (> 0: leading edge first), v_n = v.e_normal.
* translational lift and drag: Dickinson, Lehmann & Sane (1999, Science 284:1954-1960), fits to
  their revolving-wing data (alpha in degrees):
      C_L = 0.225 + 1.58 sin(2.13 alpha - 7.20),   C_D = 1.92 - 1.55 cos(2.04 alpha - 9.82),
  alpha = atan2(|v_n|, |v_c|) in [0, 90 deg] (a trailing-edge-first strip is treated as a plate
  with its edges swapped); drag opposes v, lift is normal to v on the side that opposes v_n.
  The fit leaves C_L(0) = 0.03 and C_L(90 deg) = 0.10 where the lift direction flips; those
  jumps are multiplied by |v|^2 and occur only around stroke reversal, where the strip speed is
  small, and the derivative series stay smooth (tested).
* centre of pressure of the translational force: x_cp/c = 1/4 + (1/4) alpha/(pi/2) from the
  effective leading edge: the quarter chord of thin-aerofoil theory at small alpha, mid-chord at
  90 deg by symmetry, linear in between (ASSUMPTION with those two end points; Dickinson et al.
  1999 report the centre of pressure moving aft with alpha in that range). It is continuous when the strip changes from leading-
  to trailing-edge first (alpha = 90 deg). (The fit 0.05 + 0.82 alpha/pi of Whitney & Wood 2010
  jumps by 0.08 c there, which made the q-series noisy: measured, see docs/physics.md.)
* rotational circulation: Sane & Dickinson (2002, J Exp Biol 205:1087-1096) with the thin-
  aerofoil speed: normal force C_rot rho c^2 dr v_c Omega_s, C_rot = pi (3/4 - x0) for a pitch
  axis x0 chords behind the leading edge, v_c the signed chordwise speed (the small-alpha speed of
  thin-aerofoil theory, continuous through v_c = 0; |v| sgn(v_c) jumps at mid-flip and made the
  derivative series noisy), Omega_s = (omega_b + omega_rel).e_span.
  Applied at mid-chord (ASSUMPTION).
* added mass: the complete inviscid form. The fluid impulse of a flat-plate strip is
  P = m_a v_nm e_normal (the fluid is pushed along the plate's normal motion) with m_a = pi rho c^2 dr / 4 (2-D flat plate, e.g. Sedov 1965) and v_nm
  the normal velocity of the mid-chord. The force is F = -dP/dt (inertial rate) and the moment
  about the body centre of mass M = p_m x F - v_m x P (impulse theorem about a moving point,
  e.g. Saffman 1992 §4.2; the second term is the Munk moment). Because P is periodic when the body
  is in steady motion, the cycle mean of F is exactly zero, unlike the normal-only form of
  Sane & Dickinson (2001), whose non-zero mean would carry part of the weight. The body's own
  acceleration enters dP/dt through ``BodyMotion.*_dot``; the added-mass moment of inertia of
  the pitching plate (order rho c^4) is neglected.

Everything is vectorised over samples (time or phase) and strips.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .insects import InsectParams
from .kinematics import WingAngles
from .loads_kernel import one_sample_loads
from .planform import DEFAULT_STRIPS, Strips, hinge_position_m, make_strips
from .wing_frames import WingFrames, mirror_to_left, wing_frames

# Dickinson, Lehmann & Sane (1999) coefficient fits (alpha in degrees)
CL_OFFSET, CL_AMPLITUDE, CL_FREQ, CL_PHASE_DEG = 0.225, 1.58, 2.13, -7.20
CD_OFFSET, CD_AMPLITUDE, CD_FREQ, CD_PHASE_DEG = 1.92, -1.55, 2.04, -9.82
# centre of pressure from the (effective) leading edge, fraction of chord: 1/4 at 0, 1/2 at 90 deg
CP_OFFSET_ND, CP_SLOPE_PER_RAD = 0.25, 0.25 / (math.pi / 2)


_CL_PHASE_RAD = math.radians(CL_PHASE_DEG)
_CD_PHASE_RAD = math.radians(CD_PHASE_DEG)
# (offset, amplitude, frequency, phase rad) of the two fits, for the compiled one-sample loads
_CL_FIT = np.array([CL_OFFSET, CL_AMPLITUDE, CL_FREQ, _CL_PHASE_RAD])
_CD_FIT = np.array([CD_OFFSET, CD_AMPLITUDE, CD_FREQ, _CD_PHASE_RAD])


def lift_coefficient(alpha_rad: np.ndarray) -> np.ndarray:
    """C_L(alpha) of the Dickinson et al. (1999) fit, alpha in rad."""
    return CL_OFFSET + CL_AMPLITUDE * np.sin(CL_FREQ * alpha_rad + _CL_PHASE_RAD)


def drag_coefficient(alpha_rad: np.ndarray) -> np.ndarray:
    """C_D(alpha) of the Dickinson et al. (1999) fit, alpha in rad."""
    return CD_OFFSET + CD_AMPLITUDE * np.cos(CD_FREQ * alpha_rad + _CD_PHASE_RAD)


@dataclass(frozen=True)
class WingModel:
    """What the blade-element model needs of one wing, precomputed once per insect."""

    strips: Strips
    hinge_m: np.ndarray              # right-wing hinge relative to the centre of mass, body axes
    air_density_kg_m3: float
    stroke_plane_angle_rad: float

    @property
    def rotational_coefficient(self) -> float:
        return math.pi * (0.75 - self.strips.pitch_axis_offset_nd)

    @cached_property
    def strip_constants(self) -> "_StripConstants":
        """Strip weights and constants of the loads stage (computed once per model)."""
        return _strip_constants(self)


def wing_model(insect: InsectParams, n_strips: int = DEFAULT_STRIPS) -> WingModel:
    return WingModel(make_strips(insect, n_strips), hinge_position_m(insect),
                     insect.air_density_kg_m3, insect.stroke_plane_angle_rad)


@dataclass(frozen=True)
class BodyMotion:
    """Body velocity (body axes) and its rates; scalars or arrays broadcastable to (N,)."""

    u_m_s: np.ndarray | float = 0.0
    w_m_s: np.ndarray | float = 0.0
    q_rad_s: np.ndarray | float = 0.0
    u_dot_m_s2: np.ndarray | float = 0.0
    w_dot_m_s2: np.ndarray | float = 0.0
    q_dot_rad_s2: np.ndarray | float = 0.0


@dataclass(frozen=True)
class StripAir:
    """Air velocity at every strip and sample of the right wing (body axes; x and z: a field of
    longitudinal motion, mirror-symmetric for the left wing), arrays (N, S), and its material
    rate along the strip path (m/s^2). The strip velocities of (B1, B7) and the Munk term of (B9)
    are taken relative to it (docs/physics.md, "Per-strip air velocity")."""

    u_m_s: np.ndarray
    w_m_s: np.ndarray
    u_rate_m_s2: np.ndarray
    w_rate_m_s2: np.ndarray


@dataclass(frozen=True)
class Loads:
    """Force (N) and moment about the body centre of mass (N m), body axes; arrays (N, 3)."""

    force_n: np.ndarray
    moment_nm: np.ndarray

    def __add__(self, other: "Loads") -> "Loads":
        return Loads(self.force_n + other.force_n, self.moment_nm + other.moment_nm)

    def mean(self) -> "Loads":
        return Loads(self.force_n.mean(axis=0, keepdims=True), self.moment_nm.mean(axis=0, keepdims=True))


@dataclass(frozen=True)
class WingLoadBreakdown:
    translational: Loads
    rotational: Loads
    added_mass: Loads
    #: fluid impulse P of the added-mass model (N s, body axes), (N, 3); F_added_mass = -dP/dt
    added_mass_impulse_n_s: np.ndarray | None = None
    total: Loads = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "total", self.translational + self.rotational + self.added_mass)

    def mirrored(self) -> "WingLoadBreakdown":
        """The same loads for the mirror-image (left) wing."""
        parts = [Loads(*mirror_to_left(p.force_n, p.moment_nm))
                 for p in (self.translational, self.rotational, self.added_mass)]
        impulse = None
        if self.added_mass_impulse_n_s is not None:
            impulse = mirror_to_left(self.added_mass_impulse_n_s, self.added_mass_impulse_n_s)[0]
        return WingLoadBreakdown(*parts, added_mass_impulse_n_s=impulse)

    def both_wings(self) -> "WingLoadBreakdown":
        """Right wing plus its mirror image: lateral force, roll and yaw cancel exactly."""
        left = self.mirrored()
        impulse = None
        if self.added_mass_impulse_n_s is not None:
            impulse = self.added_mass_impulse_n_s + left.added_mass_impulse_n_s
        return WingLoadBreakdown(self.translational + left.translational,
                                 self.rotational + left.rotational,
                                 self.added_mass + left.added_mass, impulse)


# --------------------------------------------------------------------------------------------
# Implementation: two stages, the equations (B1)-(B9) of docs/physics.md.
#
# Per strip i (span position r_i from the hinge, chord c_i, width dr, pitch axis x0 chords behind
# the leading edge, mid-chord offset x_i = (x0 - 1/2) c_i from the axis) and per sample, with the
# frames e_s, e_c, e_n (span, chord, normal), the wing's angular velocity om and its rate omd
# relative to the body, the hinge h from the body CM, e_x, e_y, e_z the body axes, and the body
# motion (u, w_b, q) and its rates:
#
# (a) geometry (:func:`wing_geometry`, wing angles only). Every strip velocity the loads need is
#     linear in the body motion m = (1, u, w, q, u_dot, w_dot, q_dot) with coefficients affine
#     in (1, r_i, x_i): stage (a) tabulates them, so stage (b) gets all strip velocities of B
#     body states with one matrix product. Every strip force is a strip scalar times a
#     per-sample vector, so the strip sums of forces and of (position x force) are strip sums of
#     scalars times per-sample vectors ("output vectors"): stage (a) tabulates those vectors
#     too, and stage (b) ends with one matrix product (strip sums) x (output vectors).
# (b) loads (:func:`right_wing_load_array`, geometry + body motion): strip velocities (B1, B7),
#     angle of attack (B2), force coefficients (B3), translational force (B4) and its centre of
#     pressure (B5), rotational force (B6), added mass (B8, B9); strip sums; outputs.
#
# The geometry is elementwise over samples (no reduction or product across samples), so the
# geometry of sample j computed among N samples is bit-identical to that of sample j alone
# (tested): callers may tabulate stage (a) per wingbeat phase.
# --------------------------------------------------------------------------------------------

# body-motion components m (rows of the velocity coefficients; :func:`body_motion_components`)
_M1, _MU, _MW, _MQ, _MUD, _MWD, _MQD = range(7)
_N_MOTION = 7
# strip velocity fields (blocks of S strips in a velocity row, and rows of the strip buffer)
_VN, _VC, _VNM, _VNM_RATE = range(4)        # v_n, v_c (pitch axis, B1); v_nm, dv_nm/dt (mid-chord, B7)
_N_FIELDS = 4
# strip forces (more rows of the strip buffer, after the velocities)
_FC, _MINUS_FN, _MINUS_XCP_FN = 4, 5, 6     # f_c, -f_n (B4), -a f_n (B5; a = arm from the axis)
_N_ROWS = 7
# strip-sum weights: sum_i (row)_i * weight_i
_W1, _WR, _WC2, _WC2R, _WC2X = range(5)     # 1, r, c^2, c^2 r, c^2 x
_N_WEIGHTS = 5
_N_SUMS = _N_ROWS * _N_WEIGHTS
# after the strip sums: the sums multiplied by a body-motion component (per body state)
_Q_VC_C2, _Q_VC_C2R, _Q_VC_C2X = _N_SUMS + 0, _N_SUMS + 1, _N_SUMS + 2     # q sum c^2 v_c {1, r, x}
_Q_VNM_C2, _Q_VNM_C2R, _Q_VNM_C2X = _N_SUMS + 3, _N_SUMS + 4, _N_SUMS + 5  # q sum c^2 v_nm {1, r, x}
_U_VNM_C2, _W_VNM_C2 = _N_SUMS + 6, _N_SUMS + 7                            # u, w sum c^2 v_nm
_N_COEF = _N_SUMS + 8
# outputs (3 columns each): forces and moments of the three parts, then the added-mass impulse
_F_TR, _M_TR, _F_ROT, _M_ROT, _F_AM, _M_AM, _P_AM = range(7)
_N_OUT = 7


def _sum(row: int, weight: int) -> int:
    """Index of the strip sum  sum_i row_i weight_i  in the coefficient vector."""
    return row * _N_WEIGHTS + weight


def _crosses(*pairs) -> tuple:
    """a x b for each pair of (N, 3) arrays, in one elementwise pass."""
    a = np.array([p[0] for p in pairs])                  # (K, N, 3)
    b = np.array([p[1] for p in pairs])
    out = np.empty(a.shape)
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return tuple(out)


def _dots(*pairs) -> tuple:
    """a . b for each pair of (N, 3) arrays, summed in a fixed order, in one elementwise pass."""
    p = np.array([q[0] for q in pairs]) * np.array([q[1] for q in pairs])
    return tuple(p[..., 0] + p[..., 1] + p[..., 2])


@dataclass(frozen=True)
class _StripConstants:
    n_strips: int
    affine: np.ndarray         # (3, S): 1, r, x  (strip coefficients of an affine field)
    weights: np.ndarray        # (S, 5): 1, r, c^2, c^2 r, c^2 x
    half_rho_c_dr: np.ndarray  # (S,) 1/2 rho c dr
    arm_mid_chord: np.ndarray  # x = (x0 - 1/2) c: the centre of pressure from the axis at 90 deg
    quarter_chord: np.ndarray  # c / 4
    cp_slope_chord: np.ndarray # CP_SLOPE_PER_RAD c
    rot_scale: float           # C_rot rho dr
    am_scale: float            # pi rho dr / 4  (m_a / c^2)
    no_air: np.ndarray         # (4, S) zeros: the compiled stage's air argument when there is none


def _strip_constants(model: "WingModel") -> _StripConstants:
    st = model.strips
    r, c, dr, x0 = st.radius_m, st.chord_m, st.width_m, st.pitch_axis_offset_nd
    x = (x0 - 0.5) * c
    rho = model.air_density_kg_m3
    c2 = c * c
    return _StripConstants(
        n_strips=int(r.shape[0]),
        affine=np.ascontiguousarray(np.stack([np.ones_like(r), r, x])),
        weights=np.ascontiguousarray(np.stack([np.ones_like(r), r, c2, c2 * r, c2 * x], axis=1)),
        half_rho_c_dr=0.5 * rho * c * dr,
        arm_mid_chord=x, quarter_chord=(0.5 - CP_OFFSET_ND) * c, cp_slope_chord=CP_SLOPE_PER_RAD * c,
        rot_scale=model.rotational_coefficient * rho * dr, am_scale=0.25 * math.pi * rho * dr,
        no_air=np.zeros((4, r.shape[0])))


@dataclass(frozen=True)
class WingGeometry:
    """Stage (a) of the loads: everything that depends on the wing angles only, N samples.

    ``velocity`` (N, 7, 4 S): the strip fields v_n, v_c, v_nm, dv_nm/dt (4 blocks of S) per
    body-motion component (1, u, w, q, u_dot, w_dot, q_dot); ``basis`` (N, 43, 21): the output
    vectors (forces, moments, impulse) per unit of each strip sum."""

    velocity: np.ndarray
    basis: np.ndarray

    def __len__(self) -> int:
        return int(self.velocity.shape[0])

    def row(self, j: int) -> "WingGeometry":
        """Sample ``j`` as a length-1 geometry (views)."""
        return WingGeometry(self.velocity[j:j + 1], self.basis[j:j + 1])


def wing_geometry(model: "WingModel", angles: WingAngles,
                  frames: WingFrames | None = None) -> WingGeometry:
    """Stage (a): the body-motion independent part of the right wing's loads at every sample of
    ``angles`` (pass ``frames`` = ``wing_frames(angles, beta)`` if already computed)."""
    fr = frames if frames is not None else wing_frames(angles, model.stroke_plane_angle_rad)
    k = model.strip_constants
    n = fr.e_span.shape[0]
    es, ec, en, om, omd = fr.e_span, fr.e_chord, fr.e_normal, fr.omega_rel_rad_s, fr.omega_rel_dot_rad_s2
    h, ex, ey, ez = np.empty((4,) + es.shape)
    h[:], ex[:], ey[:], ez[:] = model.hinge_m, (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
    # names: a_b = a x b, a_b__c = (a x b) x c; after them the dot products X_e = X . e
    # the cross products (two dependency levels)
    (om_es, om_ec, en_dot, omd_es, omd_ec, es_ec, es_en, ec_en, h_ec, h_en, ex_en, ez_en, ey_en, ey_es, ey_ec,
     ey_h) = _crosses((om, es), (om, ec), (om, en), (omd, es), (omd, ec), (es, ec), (es, en), (ec, en), (h, ec),
                      (h, en), (ex, en), (ez, en), (ey, en), (ey, es), (ey, ec), (ey, h))
    (om_om_es, om_om_ec, h_en_dot, es_en_dot, ec_en_dot, om_es__en, om_ec__en, h_ey_en, es_ey_en, ec_ey_en,
     ey_h__en, ey_es__en, ey_ec__en, ey_om_es, ey_om_ec) = _crosses(
        (om, om_es), (om, om_ec), (h, en_dot), (es, en_dot), (ec, en_dot), (om_es, en), (om_ec, en), (h, ey_en),
        (es, ey_en), (ec, ey_en), (ey_h, en), (ey_es, en), (ey_ec, en), (ey, om_es), (ey, om_ec))
    (om_es_ec, ey_h_ec, ey_es_ec, om_es_en, ey_h_en, ey_es_en, om_ec_en, ey_ec_en, omd_es_en, om_om_es_en, om_es_en_dot,
     omd_ec_en, om_om_ec_en, om_ec_en_dot, ey_h_en_dot, ey_om_es_en, ey_es_en_dot, ey_om_ec_en, ey_ec_en_dot,
     om_along_es) = _dots(
        (om_es, ec), (ey_h, ec), (ey_es, ec), (om_es, en), (ey_h, en), (ey_es, en), (om_ec, en), (ey_ec, en),
        (omd_es, en), (om_om_es, en), (om_es, en_dot), (omd_ec, en), (om_om_ec, en), (om_ec, en_dot), (ey_h, en_dot),
        (ey_om_es, en), (ey_es, en_dot), (ey_om_ec, en), (ey_ec, en_dot), (om, es))

    # velocity coefficients on (1, r, x) per body-motion component and field: (N, 7, 4, 3)
    coef = np.zeros((n, _N_MOTION, _N_FIELDS, 3))
    one, r, x = 0, 1, 2
    # (B1) v_a = V + omega_b x p_a + om x (r e_s),  p_a = h + r e_s,  V = u e_x + w_b e_z, omega_b = q e_y:
    #      v_c = v_a . e_c = u e_c,x + w_b e_c,z + q [(e_y x h) . e_c + r (e_y x e_s) . e_c] + r (om x e_s) . e_c
    coef[:, _MU, _VC, one], coef[:, _MW, _VC, one] = ec[:, 0], ec[:, 2]
    coef[:, _MQ, _VC, one], coef[:, _MQ, _VC, r] = ey_h_ec, ey_es_ec
    coef[:, _M1, _VC, r] = om_es_ec
    #      v_n = v_a . e_n, likewise
    coef[:, _MU, _VN, one], coef[:, _MW, _VN, one] = en[:, 0], en[:, 2]
    coef[:, _MQ, _VN, one], coef[:, _MQ, _VN, r] = ey_h_en, ey_es_en
    coef[:, _M1, _VN, r] = om_es_en
    # (B7) mid-chord point p_m = p_a + x e_c, rho_m = r e_s + x e_c, relative velocity p_m_dot = om x rho_m:
    #      v_nm = (V + omega_b x p_m + p_m_dot) . e_n = v_n + q x (e_y x e_c) . e_n + x (om x e_c) . e_n
    coef[:, :, _VNM] = coef[:, :, _VN]
    coef[:, _MQ, _VNM, x] = ey_ec_en
    coef[:, _M1, _VNM, x] = om_ec_en
    #      its rate (body axes, e_n_dot = om x e_n):
    #      dv_nm/dt = (V_dot + omega_b_dot x p_m + omega_b x p_m_dot + omd x rho_m + om x p_m_dot) . e_n
    #                 + (V + omega_b x p_m + p_m_dot) . e_n_dot
    coef[:, _MUD:_MQD + 1, _VNM_RATE] = coef[:, _MU:_MQ + 1, _VNM]    # V_dot + omega_b_dot x p_m: as V, omega_b in v_nm
    coef[:, _MU, _VNM_RATE, one], coef[:, _MW, _VNM_RATE, one] = en_dot[:, 0], en_dot[:, 2]   # V . e_n_dot
    coef[:, _MQ, _VNM_RATE, one] = ey_h_en_dot                                             # (e_y x h) . e_n_dot
    coef[:, _MQ, _VNM_RATE, r] = ey_om_es_en + ey_es_en_dot     # (e_y x (om x e_s)) . e_n + (e_y x e_s) . e_n_dot
    coef[:, _MQ, _VNM_RATE, x] = ey_om_ec_en + ey_ec_en_dot
    coef[:, _M1, _VNM_RATE, r] = omd_es_en + om_om_es_en + om_es_en_dot   # (omd x e_s + om x (om x e_s)) . e_n + (om x e_s) . e_n_dot
    coef[:, _M1, _VNM_RATE, x] = omd_ec_en + om_om_ec_en + om_ec_en_dot
    a = k.affine
    velocity = coef[..., 0, None] * a[0] + coef[..., 1, None] * a[1] + coef[..., 2, None] * a[2]

    # output vectors per unit strip sum: basis[:, sum, output] = scale * vector, (N, 43 sums, 7 outputs, 3)
    one_n = np.ones((n, 1))
    # (B6) C_rot rho dr times the om part of Omega_s = (om + q e_y) . e_s, and per unit q (e_y . e_s)
    rot_om, rot_q = k.rot_scale * om_along_es[:, None], k.rot_scale * es[:, 1, None]
    am = np.full((n, 1), -k.am_scale)                            # -m_a / c^2 (B9)
    entries = [
        # (B4, B5) translational: F_tr = sum f_c e_c + sum f_n e_n, applied at p_a + a e_c:
        #      M_tr = h x F_tr + sum r f_c (e_s x e_c) + sum r f_n (e_s x e_n) + sum a f_n (e_c x e_n)
        (_sum(_FC, _W1), _F_TR, one_n, ec), (_sum(_FC, _W1), _M_TR, one_n, h_ec),
        (_sum(_FC, _WR), _M_TR, one_n, es_ec),
        (_sum(_MINUS_FN, _W1), _F_TR, one_n, -en), (_sum(_MINUS_FN, _W1), _M_TR, one_n, -h_en),
        (_sum(_MINUS_FN, _WR), _M_TR, one_n, -es_en), (_sum(_MINUS_XCP_FN, _W1), _M_TR, one_n, -ec_en),
        # (B6) rotational: f_rot = C_rot rho c^2 dr v_c Omega_s along e_n at p_m:
        #      F_rot = C_rot rho dr Omega_s sum c^2 v_c e_n,  M_rot = sum p_m x f_rot e_n
        (_sum(_VC, _WC2), _F_ROT, rot_om, en), (_sum(_VC, _WC2), _M_ROT, rot_om, h_en),
        (_sum(_VC, _WC2R), _M_ROT, rot_om, es_en), (_sum(_VC, _WC2X), _M_ROT, rot_om, ec_en),
        (_Q_VC_C2, _F_ROT, rot_q, en), (_Q_VC_C2, _M_ROT, rot_q, h_en),
        (_Q_VC_C2R, _M_ROT, rot_q, es_en), (_Q_VC_C2X, _M_ROT, rot_q, ec_en),
        # (B8) added-mass impulse P_s = m_a v_nm e_n, m_a = pi rho c^2 dr / 4 (2-D flat plate)
        (_sum(_VNM, _WC2), _P_AM, am, -en),
        # (B9) F_s = -(dP_s/dt + omega_b x P_s) = -m_a [dv_nm/dt e_n + v_nm (e_n_dot + q e_y x e_n)],
        #      M_s = p_m x F_s - v_m x P_s,  v_m x e_n = u e_x x e_n + w_b e_z x e_n + q (e_y x p_m) x e_n
        #                                                + (om x rho_m) x e_n
        (_sum(_VNM_RATE, _WC2), _F_AM, am, en), (_sum(_VNM_RATE, _WC2), _M_AM, am, h_en),
        (_sum(_VNM_RATE, _WC2R), _M_AM, am, es_en), (_sum(_VNM_RATE, _WC2X), _M_AM, am, ec_en),
        (_sum(_VNM, _WC2), _F_AM, am, en_dot), (_sum(_VNM, _WC2), _M_AM, am, h_en_dot),
        (_sum(_VNM, _WC2R), _M_AM, am, es_en_dot + om_es__en), (_sum(_VNM, _WC2X), _M_AM, am, ec_en_dot + om_ec__en),
        (_Q_VNM_C2, _F_AM, am, ey_en), (_Q_VNM_C2, _M_AM, am, h_ey_en + ey_h__en),
        (_Q_VNM_C2R, _M_AM, am, es_ey_en + ey_es__en), (_Q_VNM_C2X, _M_AM, am, ec_ey_en + ey_ec__en),
        (_U_VNM_C2, _M_AM, am, ex_en), (_W_VNM_C2, _M_AM, am, ez_en),
    ]
    sums, outputs, scales, vectors = zip(*entries)
    basis = np.zeros((n, _N_COEF, _N_OUT, 3))
    basis[:, list(sums), list(outputs)] = (np.array(scales) * np.array(vectors)).transpose(1, 0, 2)
    return WingGeometry(velocity.reshape(n, _N_MOTION, _N_FIELDS * k.n_strips), basis.reshape(n, _N_COEF, 3 * _N_OUT))


def body_motion_components(body: BodyMotion) -> np.ndarray:
    """(B, 7) rows (1, u, w, q, u_dot, w_dot, q_dot) of ``body`` (fields broadcast to (B,))."""
    vals = [np.asarray(v, dtype=float) for v in (body.u_m_s, body.w_m_s, body.q_rad_s, body.u_dot_m_s2,
                                                  body.w_dot_m_s2, body.q_dot_rad_s2)]
    shape = np.broadcast_shapes(*(v.shape for v in vals))
    if len(shape) > 1:
        raise ValueError(f"BodyMotion fields must be scalars or 1-D, got shape {shape}")
    out = np.empty((shape[0] if shape else 1, 7))
    out[:, 0] = 1.0
    for i, v in enumerate(vals):
        out[:, i + 1] = v
    return out


def right_wing_load_array(model: "WingModel", geometry: WingGeometry, motion: np.ndarray,
                          air: StripAir | None = None) -> np.ndarray:
    """Stage (b): loads of the right wing from the geometry of N samples and the body motion
    ``motion`` (B, 7) (:func:`body_motion_components`; N and B equal, or one of them 1), with
    the air at rest or moving at ``air`` ((N or B, S) arrays).

    Returns (max(N, B), 21): force and moment (N, N m; about the body CM, body axes) of the
    translational, rotational and added-mass parts, then the added-mass impulse (N s)."""
    k = model.strip_constants
    if (one_sample_loads is not None and len(geometry) == 1 and motion.shape[0] == 1
            and (air is None or air.u_m_s.shape[0] == 1)):
        # one sample, one body state: the compiled loops (loads_kernel.py), the same equations
        out = np.empty((1, 3 * _N_OUT))
        if air is None:
            air_rows, has_air = k.no_air, False
        else:
            air_rows, has_air = np.concatenate([air.u_m_s, air.w_m_s, air.u_rate_m_s2, air.w_rate_m_s2]), True
        one_sample_loads(geometry.velocity[0], geometry.basis[0], motion[0], k.weights, k.half_rho_c_dr,
                         k.quarter_chord, k.cp_slope_chord, k.arm_mid_chord, _CL_FIT, _CD_FIT, air_rows, has_air,
                         out[0])
        return out
    strip, b = _strip_rows(model, geometry, motion, air)
    # strip sums, the q, u, w products of (B6, B9), and the outputs (see wing_geometry)
    coef = np.empty((b, _N_COEF))
    sums = coef[:, :_N_SUMS].reshape(b, _N_ROWS, _N_WEIGHTS)
    np.matmul(strip, k.weights, out=sums)
    _motion_products(coef, sums, motion)
    if air is not None:
        _air_munk_products(coef, strip, air, k)
    if len(geometry) == 1:
        return np.matmul(coef, geometry.basis[0])
    return np.matmul(coef[:, None, :], geometry.basis)[:, 0]


def right_wing_strip_forces(model: "WingModel", geometry: WingGeometry, motion: np.ndarray,
                            air: StripAir | None = None) -> np.ndarray:
    """The translational + rotational (circulatory) force of every strip of the right wing, the
    terms of the strip sums of :func:`right_wing_load_array` one strip at a time: (N, S, 3) (N,
    body axes). (Their sum over strips is that function's F_tr + F_rot, to rounding; tested.)"""
    k = model.strip_constants
    strip, b = _strip_rows(model, geometry, motion, air)
    s = k.n_strips
    coef = np.zeros((b, s, _N_COEF))
    # per-strip "sums": the strip's row times its weight
    sums = coef[:, :, :_N_SUMS].reshape(b, s, _N_ROWS, _N_WEIGHTS)
    sums[:] = strip.transpose(0, 2, 1)[:, :, :, None] * k.weights[None, :, None, :]
    q = motion[:, _MQ, None, None]
    coef[:, :, _Q_VC_C2:_Q_VC_C2X + 1] = sums[:, :, _VC, _WC2:] * q
    basis = geometry.basis.reshape(len(geometry), _N_COEF, _N_OUT, 3)
    forces = basis[:, :, [_F_TR, _F_ROT], :].sum(axis=2)       # (N, 43, 3): F_tr + F_rot per unit sum
    return np.einsum("bsk,bkj->bsj", coef, np.broadcast_to(forces, (b,) + forces.shape[1:]))


def _strip_rows(model: "WingModel", geometry: WingGeometry, motion: np.ndarray,
                air: StripAir | None) -> tuple[np.ndarray, int]:
    """The strip buffer (B, 7, S) of stage (b): velocities (B1, B7) and forces (B2-B5)."""
    k = model.strip_constants
    s = k.n_strips
    n_geom = len(geometry)
    b = max(n_geom, motion.shape[0])
    strip = np.empty((b, _N_ROWS, s))                     # rows: v_n, v_c, v_nm, dv_nm/dt, f_c, -f_n, -a f_n
    # (B1, B7) the strip velocities: body motion times the velocity coefficients
    if n_geom == 1 and b == 1:
        np.matmul(motion, geometry.velocity[0], out=strip.reshape(1, -1)[:, :_N_FIELDS * s])
    elif n_geom == 1:
        strip[:, :_N_FIELDS] = np.matmul(motion, geometry.velocity[0]).reshape(b, _N_FIELDS, s)
    else:
        strip[:, :_N_FIELDS] = np.matmul(motion[:, None, :], geometry.velocity).reshape(b, _N_FIELDS, s)
    if air is not None:
        # relative to the air: the air velocity a enters every field as a body velocity -a, its
        # material rate as a body acceleration -a_dot (the u, w, u_dot, w_dot rows of B1, B7)
        vel = geometry.velocity.reshape(n_geom, _N_MOTION, _N_FIELDS, s)
        strip[:, :_N_FIELDS] -= (air.u_m_s[:, None, :] * vel[:, _MU] + air.w_m_s[:, None, :] * vel[:, _MW]
                                 + air.u_rate_m_s2[:, None, :] * vel[:, _MUD]
                                 + air.w_rate_m_s2[:, None, :] * vel[:, _MWD])
    v_n, v_c = strip[:, _VN], strip[:, _VC]
    speed = np.hypot(v_c, v_n)
    # (B2) angle of attack in [0, 90 deg]: a trailing-edge-first strip is a plate with its edges swapped
    alpha = np.arctan2(np.abs(v_n), np.abs(v_c))
    # (B3, B4) lift normal to v on the side opposing v_n (sign -sgn(v_n) sgn(v_c) on (-v_n, v_c)
    # / |v|), drag along -v / |v|; magnitudes 1/2 rho |v|^2 c dr C, so per unit |v|: 1/2 rho |v| c dr C
    q_half = speed * k.half_rho_c_dr
    lift = q_half * lift_coefficient(alpha) * (np.sign(v_n) * np.sign(v_c))
    drag = q_half * drag_coefficient(alpha)
    f_c, minus_f_n = strip[:, _FC], strip[:, _MINUS_FN]
    np.multiply(lift, v_n, out=f_c)                       # f_c = L v_n - D v_c
    f_c -= drag * v_c
    np.multiply(lift, v_c, out=minus_f_n)                 # f_n = -L v_c - D v_n
    minus_f_n += drag * v_n
    # (B5) centre of pressure x_cp = 1/4 + slope alpha (chords) from the effective leading edge, at
    # the arm a = x0 - x_cp (v_c >= 0) or x0 - (1 - x_cp) (v_c < 0) chords from the axis along e_c
    # (v_c = +-0 gives alpha = 90 deg, where both are x0 - 1/2: the sign of a zero does not matter)
    arm = np.copysign(k.quarter_chord - k.cp_slope_chord * alpha, v_c)
    arm += k.arm_mid_chord
    np.multiply(arm, minus_f_n, out=strip[:, _MINUS_XCP_FN])
    return strip, b


def _motion_products(coef: np.ndarray, sums: np.ndarray, motion: np.ndarray) -> None:
    """The strip sums multiplied by a body-motion component: q in (B6, B9), u and w in the Munk
    term -V x P_s of (B9)."""
    q = motion[:, _MQ, None]
    coef[:, _Q_VC_C2:_Q_VC_C2X + 1] = sums[:, _VC, _WC2:] * q
    coef[:, _Q_VNM_C2:_Q_VNM_C2X + 1] = sums[:, _VNM, _WC2:] * q
    coef[:, _U_VNM_C2:_W_VNM_C2 + 1] = motion[:, _MU:_MW + 1] * sums[:, _VNM, _WC2, None]


def _air_munk_products(coef: np.ndarray, strip: np.ndarray, air: StripAir, k: _StripConstants) -> None:
    """The Munk term with the velocity relative to the air, -sum (V - a_i) x P_i: the u, w
    products become sum (u - a_u,i) c_i^2 v_nm,i and likewise for w."""
    c2 = k.weights[:, _WC2]
    v_nm = strip[:, _VNM]
    coef[:, _U_VNM_C2] -= (air.u_m_s * v_nm) @ c2
    coef[:, _W_VNM_C2] -= (air.w_m_s * v_nm) @ c2


def pair_longitudinal_loads(loads: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(F_x, F_z, M_y) of the wing pair from :func:`right_wing_load_array` output, bit-identical
    to ``WingLoadBreakdown(...).both_wings().total`` (the mirror image doubles x, z and y,
    exactly in floating point, and the parts are summed in the same order)."""
    total = loads[:, _PAIR_COLUMNS[0]]
    total += loads[:, _PAIR_COLUMNS[1]]
    total += loads[:, _PAIR_COLUMNS[2]]
    total *= 2.0
    return total[:, 0], total[:, 1], total[:, 2]


# F_x, F_z, M_y of the translational, rotational and added-mass parts in the load array
_PAIR_COLUMNS = tuple(np.array([6 * i, 6 * i + 2, 6 * i + 4]) for i in range(3))


def pair_longitudinal_loads_one(loads: np.ndarray) -> tuple[float, float, float]:
    """:func:`pair_longitudinal_loads` of a one-sample load array (1, 21) as Python floats:
    the same sums in the same order ((translational + rotational) + added mass, times 2), so
    the same floats, without the numpy calls."""
    row = loads[0].tolist()
    return tuple((row[c] + row[c + 6] + row[c + 12]) * 2.0 for c in (0, 2, 4))


def breakdown_from_array(loads: np.ndarray) -> WingLoadBreakdown:
    """The :func:`right_wing_load_array` output as a :class:`WingLoadBreakdown` (views)."""
    return WingLoadBreakdown(Loads(loads[:, 0:3], loads[:, 3:6]), Loads(loads[:, 6:9], loads[:, 9:12]),
                             Loads(loads[:, 12:15], loads[:, 15:18]), loads[:, 18:21])


def wing_loads(model: "WingModel", geometry: WingGeometry, body: BodyMotion,
               air: StripAir | None = None) -> WingLoadBreakdown:
    """Stage (b) as a breakdown: loads of the right wing from its geometry and the body motion
    (relative to the air moving at ``air``, if given)."""
    return breakdown_from_array(right_wing_load_array(model, geometry, body_motion_components(body), air))


def right_wing_loads(model: WingModel, angles: WingAngles, body: BodyMotion,
                     frames: WingFrames | None = None) -> WingLoadBreakdown:
    """Loads on the right wing at every sample of ``angles`` for the body motion ``body``:
    stage (a) :func:`wing_geometry`, then stage (b) :func:`wing_loads`."""
    return wing_loads(model, wing_geometry(model, angles, frames), body)


def both_wing_loads(model: WingModel, angles: WingAngles, body: BodyMotion,
                    frames: WingFrames | None = None) -> WingLoadBreakdown:
    """Loads of the wing pair (right wing + mirror image), body axes, about the centre of mass."""
    return right_wing_loads(model, angles, body, frames).both_wings()
