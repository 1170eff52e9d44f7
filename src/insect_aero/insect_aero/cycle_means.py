"""Wingbeat-cycle averages of the wing-pair loads, non-dimensional as in the paper.

X+ = X / (0.5 rho U^2 S_t), Z+ likewise, M+ = M / (0.5 rho U^2 S_t c) (paper §2.3), body axes
(x forward, z down). The vertical-force coefficient is C_L = -Z+ and the horizontal one C_H = X+
(paper §2.5; at equilibrium the body axes are the horizontal/vertical axes). The average is the
mean over ``n_phase`` equally spaced phases of one wingbeat (the rectangle rule, which is the
trapezoid rule for a periodic function); its convergence is tested.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from insect_aero.blade_element import (BodyMotion, Loads, StripAir, WingGeometry, WingModel, both_wing_loads, wing_geometry,
                                      wing_loads)
from insect_aero.kinematics import WingKinematicsParams, wing_angles
from insect_aero.nondim import ReferenceScales
from insect_aero.wing_frames import wing_frames

DEFAULT_PHASES = 120


@dataclass(frozen=True)
class MeanCoefficients:
    x_nd: float   # X+
    z_nd: float   # Z+
    m_nd: float   # M+

    @property
    def lift(self) -> float:
        """C_L, vertical force (up) coefficient."""
        return -self.z_nd

    @property
    def horizontal(self) -> float:
        """C_H, horizontal force (forward) coefficient."""
        return self.x_nd


def sample_times(kin: WingKinematicsParams, n_phase: int = DEFAULT_PHASES) -> np.ndarray:
    return (np.arange(n_phase) + 0.5) / n_phase * kin.period_s


@dataclass(frozen=True)
class MeanBreakdown:
    """Cycle means of the translational, rotational and added-mass parts and of their sum."""

    translational: MeanCoefficients
    rotational: MeanCoefficients
    added_mass: MeanCoefficients
    total: MeanCoefficients

    def part(self, name: str) -> MeanCoefficients:
        return getattr(self, name)


#: the parts of :class:`MeanBreakdown` (those of ``blade_element.WingLoadBreakdown``)
LOAD_PARTS = ("translational", "rotational", "added_mass")


def _mean(loads: Loads, scales: ReferenceScales) -> MeanCoefficients:
    f = loads.force_n.mean(axis=0)
    m = loads.moment_nm.mean(axis=0)
    return MeanCoefficients(f[0] / scales.force_n, f[2] / scales.force_n, m[1] / scales.moment_nm)


@dataclass(frozen=True)
class CycleGeometry:
    """The body-motion independent stage of the loads at the ``n_phase`` phases of ``kin``, for
    many cycle means at the same kinematics (derivative series, momentum solves)."""

    kinematics: WingKinematicsParams
    n_phase: int
    geometry: WingGeometry


def cycle_geometry(model: WingModel, kin: WingKinematicsParams, n_phase: int = DEFAULT_PHASES) -> CycleGeometry:
    angles = wing_angles(kin, sample_times(kin, n_phase))
    return CycleGeometry(kin, n_phase, wing_geometry(model, angles, wing_frames(angles, kin.stroke_plane_angle_rad)))


def mean_breakdown(model: WingModel, kin: WingKinematicsParams, scales: ReferenceScales,
                   u_nd: float = 0.0, w_nd: float = 0.0, q_nd: float = 0.0,
                   n_phase: int = DEFAULT_PHASES, geometry: CycleGeometry | None = None,
                   air: StripAir | None = None) -> MeanBreakdown:
    """Cycle-mean X+, Z+, M+ of the wing pair with the body in steady motion (u, w, q), per part.

    The total is the mean of the summed loads (not the sum of the part means), so it is the
    same floating-point number as :func:`mean_coefficients`. ``geometry`` (of the same
    ``kin`` and ``n_phase``) skips the geometry stage; the loads are the same floats
    (both_wing_loads is that stage followed by wing_loads; tested). ``air``: the air velocity
    at the strips of the right wing at the ``n_phase`` samples (the left wing sees its mirror
    image), for the local inflow."""
    body = BodyMotion(u_m_s=scales.velocity_si(u_nd), w_m_s=scales.velocity_si(w_nd),
                      q_rad_s=scales.rate_si(q_nd))
    if air is not None and geometry is None:
        geometry = cycle_geometry(model, kin, n_phase)
    if geometry is not None:
        if geometry.kinematics != kin or geometry.n_phase != n_phase:
            raise ValueError("cycle geometry of other kinematics or phase count")
        loads = wing_loads(model, geometry.geometry, body, air).both_wings()
    else:
        angles = wing_angles(kin, sample_times(kin, n_phase))
        frames = wing_frames(angles, kin.stroke_plane_angle_rad)
        loads = both_wing_loads(model, angles, body, frames)
    return MeanBreakdown(_mean(loads.translational, scales), _mean(loads.rotational, scales),
                         _mean(loads.added_mass, scales), _mean(loads.total, scales))


def mean_coefficients(model: WingModel, kin: WingKinematicsParams, scales: ReferenceScales,
                      u_nd: float = 0.0, w_nd: float = 0.0, q_nd: float = 0.0,
                      n_phase: int = DEFAULT_PHASES) -> MeanCoefficients:
    """Cycle-mean X+, Z+, M+ of the wing pair with the body in steady motion (u, w, q)."""
    return mean_breakdown(model, kin, scales, u_nd, w_nd, q_nd, n_phase).total
