"""Longitudinal equations of motion of the body plus two flapping wings (Sun, Wang & Xiong 2007,
Eqs. 6-7 = Appendix A Eqs. A14/A39; equivalently Eqs. 10-15), wing motion prescribed relative
to the body.  See docs/dynamics.md for the derivation and every modelling choice.

Frames and state (SI): the paper's body axes (x forward, y right, z down, pitch nose-up
positive), origin at the centre of mass of the *wingless* body, x_b horizontal at equilibrium.
State y = (u, w, q, theta, x, z): body-CM velocity components along x_b, z_b, pitch rate, pitch
angle, inertial position of the body CM (x forward, z down) with
    x_dot = u cos(theta) + w sin(theta),  z_dot = -u sin(theta) + w cos(theta),  theta_dot = q,
gravity in body axes g (-sin theta, 0, cos theta) (paper Eq. 22).

Derivation (Newton-Euler with generalised speeds (u, w, q), equivalent to Eqs. A14 and A39): each
wing is a rigid body of mass m_w whose mass centre sits at r(t) from the body CM (body axes) and
whose angular velocity is omega_b + omega_rel(t); r, r_dot, r_ddot, omega_rel, omega_rel_dot and
the wing inertia tensor J(t) (about its own mass centre, rotated into body axes) are prescribed.
The force equation is  F_A + m_tot g = m_tot (V_dot + omega_b x V) + sum m_w [omega_b_dot x r
+ omega_b x (omega_b x r) + 2 omega_b x r_dot + r_ddot], and the moment about the body CM is
M_A + sum m_w r x g = I_b omega_b_dot + sum [m_w r x a_w + J alpha_w + omega_w x J omega_w].
The left wing is the mirror image of the right one in the x-z plane, so the lateral force and
the roll and yaw moments cancel exactly and the longitudinal motion is an exact invariant
sub-space: only the longitudinal equations are integrated (stated limitation: no lateral motion).
Collecting the terms in (u_dot, w_dot, q_dot) gives the symmetric, time-periodic mass matrix

    [ m_tot     0      S_z ]          S = 2 m_w (r_x, r_z)  (first moment of the wing pair)
    [   0     m_tot   -S_x ]          I_q = I_b + sum m_w (r_x^2 + r_z^2) + sum J_yy
    [  S_z    -S_x     I_q ]

and every other term goes to the right-hand side (:func:`accelerations`).  All prescribed
quantities are reduced to eleven scalars per wingbeat phase (:class:`PhaseTerms`); with a fixed
number of steps per wingbeat they are tabulated once at the half-step phases (the motion is
periodic), so a step needs no numpy geometry at all.

Mass: m_bd = insect.body_mass_kg (= m - 2 m_w) plus the two wings; I_b = Table 1 I_y (body).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from insect_aero.blade_element import WingGeometry, WingModel, wing_geometry, wing_model
from insect_aero.insects import InsectParams
from insect_aero.kinematics import WingAngles, WingKinematicsParams, wing_angles
from insect_aero.nondim import ReferenceScales, reference_scales
from insect_aero.planform import WingInertia, wing_inertia
from insect_aero.wing_frames import WingFrames, wing_frames

STATE_NAMES = ("u_m_s", "w_m_s", "q_rad_s", "theta_rad", "x_m", "z_m")
N_STATE = 6


@dataclass(frozen=True)
class PhaseTerms:
    """Prescribed inertial terms of the wing pair at sample times; each field an array (N,).

    S*, Sd*, Sdd*: first moment 2 m_w r of the pair and its first/second time derivatives
    (relative to the body), x and z components.  I_q: pitch inertia of body + wings about the
    body CM.  K = 2 sum m_w (r_x r_x' + r_z r_z').  W0, W1: the q-independent and q-linear parts
    of the pitching moment of the wings' rotational/relative motion, and L0 the y angular
    momentum of the wings' relative motion (used only for the conservation check).
    """

    Sx: np.ndarray
    Sz: np.ndarray
    Sdx: np.ndarray
    Sdz: np.ndarray
    Sddx: np.ndarray
    Sddz: np.ndarray
    Iq: np.ndarray
    K: np.ndarray
    W0: np.ndarray
    W1: np.ndarray
    L0: np.ndarray

    def row(self, j: int) -> tuple[float, ...]:
        return tuple(float(getattr(self, f)[j]) for f in _TERM_FIELDS)


_TERM_FIELDS = ("Sx", "Sz", "Sdx", "Sdz", "Sddx", "Sddz", "Iq", "K", "W0", "W1", "L0")


@dataclass(frozen=True)
class WingPointMotion:
    """Right-wing mass centre and inertia in body axes at sample times (arrays (N,3), (N,3,3))."""

    r_m: np.ndarray
    r_dot_m_s: np.ndarray
    r_ddot_m_s2: np.ndarray
    inertia_body_kg_m2: np.ndarray
    omega_rel_rad_s: np.ndarray
    omega_rel_dot_rad_s2: np.ndarray


def wing_point_motion(inertia: WingInertia, hinge_m: np.ndarray, frames: WingFrames) -> WingPointMotion:
    """Mass centre of the right wing: hinge + cm_span e_span + cm_chord e_chord (planform module
    convention), rates by rigid rotation omega_rel about the hinge."""
    rho = inertia.cm_span_m * frames.e_span + inertia.cm_chord_m * frames.e_chord
    w = frames.omega_rel_rad_s
    wd = frames.omega_rel_dot_rad_s2
    r_dot = np.cross(w, rho)
    r_ddot = np.cross(wd, rho) + np.cross(w, r_dot)
    rot = np.stack([frames.e_span, frames.e_chord, frames.e_normal], axis=-1)   # columns
    j_body = rot @ inertia.inertia_cm_kg_m2 @ np.transpose(rot, (0, 2, 1))
    return WingPointMotion(hinge_m + rho, r_dot, r_ddot, j_body, w, wd)


def phase_terms(pm: WingPointMotion, mass_wing_kg: float, body_inertia_kg_m2: float) -> PhaseTerms:
    m = mass_wing_kg
    r, rd, rdd, J, w, wd = (pm.r_m, pm.r_dot_m_s, pm.r_ddot_m_s2, pm.inertia_body_kg_m2,
                            pm.omega_rel_rad_s, pm.omega_rel_dot_rad_s2)
    ey = np.array([0.0, 1.0, 0.0])
    Jw = np.einsum("nij,nj->ni", J, w)
    Jwd = np.einsum("nij,nj->ni", J, wd)
    ey_x_w = np.cross(ey, w)
    J_eyxw = np.einsum("nij,nj->ni", J, ey_x_w)
    J_ey = J[:, :, 1]
    w_x_Jw = np.cross(w, Jw)
    w_x_Jey = np.cross(w, J_ey)
    two = 2.0   # the pair: every longitudinal term of the left wing equals the right wing's
    return PhaseTerms(
        Sx=two * m * r[:, 0], Sz=two * m * r[:, 2],
        Sdx=two * m * rd[:, 0], Sdz=two * m * rd[:, 2],
        Sddx=two * m * rdd[:, 0], Sddz=two * m * rdd[:, 2],
        Iq=body_inertia_kg_m2 + two * (m * (r[:, 0] ** 2 + r[:, 2] ** 2) + J[:, 1, 1]),
        K=two * 2.0 * m * (r[:, 2] * rd[:, 2] + r[:, 0] * rd[:, 0]),
        W0=two * (m * (r[:, 2] * rdd[:, 0] - r[:, 0] * rdd[:, 2]) + Jwd[:, 1] + w_x_Jw[:, 1]),
        W1=two * (J_eyxw[:, 1] + w_x_Jey[:, 1]),
        L0=two * (m * (r[:, 2] * rd[:, 0] - r[:, 0] * rd[:, 2]) + Jw[:, 1]),
    )


def accelerations(terms: tuple[float, ...], m_tot: float, g: float, u, w, q, c, s,
                  fx, fz, my):
    """(u_dot, w_dot, q_dot) from the mass-matrix system; scalars or equal-shape arrays.

    ``c, s`` = cos/sin(theta); ``fx, fz, my`` the aerodynamic force (N) and pitching moment about
    the body CM (N m); ``g`` = 0 switches gravity off."""
    Sx, Sz, Sdx, Sdz, Sddx, Sddz, Iq, K, W0, W1, _ = terms
    gx = -g * s
    gz = g * c
    r1 = fx + m_tot * (gx - q * w) + q * q * Sx - 2.0 * q * Sdz - Sddx
    r2 = fz + m_tot * (gz + q * u) + q * q * Sz + 2.0 * q * Sdx - Sddz
    r3 = my + Sz * gx - Sx * gz - q * (w * Sz + u * Sx) - q * K - W0 - q * W1
    inv_m = 1.0 / m_tot
    q_dot = (r3 - (Sz * r1 - Sx * r2) * inv_m) / (Iq - (Sz * Sz + Sx * Sx) * inv_m)
    u_dot = (r1 - Sz * q_dot) * inv_m
    w_dot = (r2 + Sx * q_dot) * inv_m
    return u_dot, w_dot, q_dot


@dataclass(frozen=True)
class BodyWingSystem:
    """Everything the dynamics need for one insect at fixed wing kinematics (frozen).

    ``steps_per_wingbeat`` fixes the tabulated phases: the half-step phases j T / (2 N) hold the
    inertial terms, wing angles and frames, so that any step time t_k = k T / N (and the RK4
    stage times) are table look-ups.  Other times are evaluated directly (slower, same physics).
    """

    insect: InsectParams
    kinematics: WingKinematicsParams
    model: WingModel
    inertia: WingInertia
    scales: ReferenceScales
    steps_per_wingbeat: int
    mass_total_kg: float
    body_inertia_kg_m2: float
    gravity_m_s2: float
    table_terms: PhaseTerms          # at the 2N half-step phases
    table_angles: WingAngles
    table_frames: WingFrames
    #: the ``paper_derivatives`` aero model (dynamics/paper_loads.py); None: the blade-element loads
    deviation_loads: object | None = None
    #: the uniform induced velocity (dynamics/paper_loads.InflowShift); None: air at rest
    inflow_shift: object | None = None
    #: the local cell field (insect_aero.local_inflow.LinearisedField); None: no local inflow
    local_inflow: object | None = None

    @property
    def period_s(self) -> float:
        return self.kinematics.period_s

    @cached_property
    def dt_s(self) -> float:
        # cached: the steppers read it several times a step (a frozen field's function)
        return self.period_s / self.steps_per_wingbeat

    @cached_property
    def _half_step_s(self) -> float:
        return 0.5 * self.dt_s

    def table_index(self, t_s: float) -> int | None:
        """Index of ``t_s`` in the half-step table, or None if it is not (to 1e-9 of a half step)
        on the table grid."""
        x = t_s / self._half_step_s
        j = round(x)
        if abs(x - j) > 1e-9 * max(1.0, abs(x)):
            return None
        return int(j) % (2 * self.steps_per_wingbeat)

    def terms_at(self, t_s: float) -> tuple[float, ...]:
        j = self.table_index(t_s)
        if j is not None:
            return self._rows[j]
        return self.terms_direct(np.array([t_s])).row(0)

    def step_terms(self, t_s: float, dt_s: float) -> tuple[tuple[float, ...], ...]:
        """The terms at the RK4 stage times t, t + dt/2, t + dt of a step: when ``t_s`` is on
        the table grid and ``dt_s`` is the system's step, the next two table rows (one look-up
        instead of three)."""
        j = self.table_index(t_s) if dt_s == self.dt_s else None
        if j is None:
            return self.terms_at(t_s), self.terms_at(t_s + 0.5 * dt_s), self.terms_at(t_s + dt_s)
        rows, n2 = self._rows, 2 * self.steps_per_wingbeat
        return rows[j], rows[(j + 1) % n2], rows[(j + 2) % n2]

    def terms_direct(self, t_s: np.ndarray) -> PhaseTerms:
        angles = wing_angles(self.kinematics, t_s)
        frames = wing_frames(angles, self.kinematics.stroke_plane_angle_rad)
        pm = wing_point_motion(self.inertia, self.model.hinge_m, frames)
        return phase_terms(pm, self.inertia.mass_kg, self.body_inertia_kg_m2)

    @property
    def _rows(self) -> tuple[tuple[float, ...], ...]:
        rows = self.__dict__.get("_rows_cache")
        if rows is None:
            rows = tuple(self.table_terms.row(j) for j in range(2 * self.steps_per_wingbeat))
            object.__setattr__(self, "_rows_cache", rows)
        return rows

    def aero_geometry(self, j: int) -> WingGeometry:
        """Stage (a) of the blade-element loads (:func:`insect_aero.blade_element.wing_geometry`)
        at half-step phase ``j``, tabulated once from ``table_angles``/``table_frames``: bit-identical
        to ``wing_geometry(model, table_angles.at(j))`` (tested)."""
        rows = self.__dict__.get("_geometry_cache")
        if rows is None:
            table = wing_geometry(self.model, self.table_angles, self.table_frames)
            rows = tuple(table.row(i) for i in range(len(table)))
            object.__setattr__(self, "_geometry_cache", rows)
        return rows[j]

    def mass_matrix(self, t_s: float) -> np.ndarray:
        Sx, Sz, *_rest = self.terms_at(t_s)
        Iq = _rest[4]
        m = self.mass_total_kg
        return np.array([[m, 0.0, Sz], [0.0, m, -Sx], [Sz, -Sx, Iq]])

    def with_gravity(self, gravity_m_s2: float) -> "BodyWingSystem":
        """The same system with another gravity (0 for the conservation checks)."""
        import dataclasses
        out = dataclasses.replace(self, gravity_m_s2=float(gravity_m_s2))
        for cache in ("_rows_cache", "_geometry_cache"):      # gravity-independent tables
            if cache in self.__dict__:
                object.__setattr__(out, cache, self.__dict__[cache])
        return out


def make_system(insect: InsectParams, kinematics: WingKinematicsParams,
                steps_per_wingbeat: int = 64, model: WingModel | None = None) -> BodyWingSystem:
    if int(steps_per_wingbeat) != steps_per_wingbeat or steps_per_wingbeat < 4:
        raise ValueError(f"steps_per_wingbeat must be an integer >= 4, got {steps_per_wingbeat!r}")
    n = int(steps_per_wingbeat)
    model = model if model is not None else wing_model(insect)
    inertia = wing_inertia(insect)
    t = np.arange(2 * n) * (kinematics.period_s / (2 * n))
    angles = wing_angles(kinematics, t)
    frames = wing_frames(angles, kinematics.stroke_plane_angle_rad)
    pm = wing_point_motion(inertia, model.hinge_m, frames)
    m_tot = insect.body_mass_kg + 2.0 * inertia.mass_kg
    terms = phase_terms(pm, inertia.mass_kg, insect.pitch_inertia_kg_m2)
    return BodyWingSystem(insect, kinematics, model, inertia, reference_scales(insect), n, m_tot,
                          insect.pitch_inertia_kg_m2, insect.gravity_m_s2, terms, angles, frames)


def momenta(system: BodyWingSystem, t_s: float, y, about: str = "origin") -> tuple[float, float, float]:
    """Inertial linear momentum (P_x forward, P_z down) and the y angular momentum of body +
    wings about the inertial origin (``about="origin"``) or about the moving centre of mass of
    the whole system (``about="system_cm"``; conserved too for a free system, and free of the
    large X x P part whose position error dominates the drift about a fixed point)."""
    Sx, Sz, Sdx, Sdz, _, _, Iq, _, _, _, L0 = system.terms_at(t_s)
    u, w, q, th, x, z = (float(v) for v in y)
    m = system.mass_total_kg
    pbx = m * u + q * Sz + Sdx
    pbz = m * w - q * Sx + Sdz
    c, s = math.cos(th), math.sin(th)
    pfx = c * pbx + s * pbz
    pfz = -s * pbx + c * pbz
    # position of the wing-pair mass centre offset does not enter: H about O uses the body CM
    h_cm = Iq * q + u * Sz - w * Sx + L0
    if about == "system_cm":
        sx, sz = Sx / m, Sz / m       # system CM relative to the body CM, body axes
        return pfx, pfz, h_cm - (sz * pbx - sx * pbz)
    if about != "origin":
        raise ValueError(f"about must be 'origin' or 'system_cm', got {about!r}")
    h = h_cm + (z * pfx - x * pfz)
    return pfx, pfz, h
