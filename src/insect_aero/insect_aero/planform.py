"""Wing planform and blade-element strips.

Chord distribution: Ellington's (1984b, Phil Trans R Soc B 305:17-40) beta-distribution model,
c(r)/c_mean = r^(p-1) (1-r)^(q-1) / B(p, q) with r = radius / R, where
  r1 = (r2 / 0.929)^(1/0.732)                    (Ellington 1984b, Eq. 36: r2 = 0.929 r1^0.732)
  p  = r1 [r1 (1 - r1) / (r2^2 - r1^2) - 1]      (Ellington 1984b, Eqs. 37-38)
  q  = p (1 - r1) / r1
so that the planform has the Table 1 area moment r2 and mean chord c. The wing root is taken at
the wing hinge (ASSUMPTION: no root offset). Strips are of equal width, evaluated at their
midpoints (midpoint rule); the strip-count convergence is tested.

Mass: ASSUMPTION of uniform areal density, so the wing mass follows the chord; the chordwise
mass centre is at mid-chord.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import beta as beta_function

from .insects import InsectParameterError, InsectParams

DEFAULT_STRIPS = 32


@dataclass(frozen=True)
class Planform:
    r1_over_R: float
    r2_over_R: float
    p: float
    q: float


@dataclass(frozen=True)
class Strips:
    """Blade-element strips of one wing (arrays of shape (n_strips,), SI units)."""

    radius_m: np.ndarray       # strip midpoint distance from the hinge along the span
    chord_m: np.ndarray        # local chord
    width_m: float             # dr
    pitch_axis_offset_nd: float  # pitch axis behind the leading edge, fraction of local chord

    @property
    def area_m2(self) -> float:
        return float(np.sum(self.chord_m) * self.width_m)


def beta_planform(r2_over_R: float) -> Planform:
    r2 = r2_over_R
    r1 = (r2 / 0.929) ** (1.0 / 0.732)
    spread = r2 * r2 - r1 * r1
    if not (0.0 < r1 < 1.0) or spread <= 0.0:
        raise InsectParameterError(
            f"table1.r2_over_R: {r2_over_R} gives no valid Ellington planform (r1={r1:.3f})")
    p = r1 * (r1 * (1.0 - r1) / spread - 1.0)
    q = p * (1.0 - r1) / r1
    if p <= 0.0 or q <= 0.0:
        raise InsectParameterError(
            f"table1.r2_over_R: {r2_over_R} gives a non-physical beta planform (p={p:.3f}, q={q:.3f})")
    return Planform(r1_over_R=r1, r2_over_R=r2, p=p, q=q)


def chord_over_mean(planform: Planform, r_over_R: np.ndarray) -> np.ndarray:
    r = np.asarray(r_over_R, dtype=float)
    return r ** (planform.p - 1.0) * (1.0 - r) ** (planform.q - 1.0) / beta_function(planform.p, planform.q)


def make_strips(insect: InsectParams, n_strips: int = DEFAULT_STRIPS) -> Strips:
    if n_strips < 2:
        raise ValueError(f"n_strips must be at least 2, got {n_strips}")
    planform = beta_planform(insect.r2_over_R)
    r_nd = (np.arange(n_strips) + 0.5) / n_strips
    chord = insect.mean_chord_m * chord_over_mean(planform, r_nd)
    return Strips(
        radius_m=r_nd * insect.wing_length_m,
        chord_m=chord,
        width_m=insect.wing_length_m / n_strips,
        pitch_axis_offset_nd=insect.pitch_axis_from_leading_edge_nd,
    )


@dataclass(frozen=True)
class WingInertia:
    """Mass properties of one wing in the wing frame (e_span, e_chord, e_normal), about the hinge
    for the first moment and about the wing's own mass centre for the inertia tensor."""

    mass_kg: float
    cm_span_m: float          # mass centre along the span from the hinge
    cm_chord_m: float         # mass centre along e_chord from the pitch axis (toward leading edge +)
    inertia_cm_kg_m2: np.ndarray  # 3x3 about the wing mass centre, axes (span, chord, normal)


def wing_inertia(insect: InsectParams, n_strips: int = 400) -> WingInertia:
    """Mass properties of a flat wing of uniform areal density (ASSUMPTION, see module doc)."""
    strips = make_strips(insect, n_strips)
    dm = insect.wing_mass_kg * strips.chord_m / np.sum(strips.chord_m)
    r = strips.radius_m
    c = strips.chord_m
    # chordwise coordinate of a strip's mid-chord relative to the pitch axis (toward LE +)
    x_mid = (strips.pitch_axis_offset_nd - 0.5) * c
    m = float(np.sum(dm))
    r_cm = float(np.sum(dm * r) / m)
    x_cm = float(np.sum(dm * x_mid) / m)
    # second moments about the mass centre: each strip a uniform rod of length c along the chord
    srr = float(np.sum(dm * (r - r_cm) ** 2)) + float(np.sum(dm) * (strips.width_m ** 2) / 12.0)
    sxx = float(np.sum(dm * ((x_mid - x_cm) ** 2 + c * c / 12.0)))
    srx = float(np.sum(dm * (r - r_cm) * (x_mid - x_cm)))
    # flat plate: no extent along the normal
    inertia = np.array([
        [sxx, -srx, 0.0],
        [-srx, srr, 0.0],
        [0.0, 0.0, srr + sxx],
    ])
    return WingInertia(mass_kg=m, cm_span_m=r_cm, cm_chord_m=x_cm, inertia_cm_kg_m2=inertia)


def hinge_position_m(insect: InsectParams) -> np.ndarray:
    """Right-wing hinge relative to the body centre of mass, body axes (x fwd, y right, z down).

    Ellington (1984b): chi_0 is the free-hanging body angle, at which the centre of
    mass lies directly below the hinge. At the hover body angle chi the body is pitched nose-up
    by (chi - chi_0) from that attitude, which rotates the hinge (distance l1 from the centre of
    mass) by the same angle: hinge = l1 (-sin(chi - chi0), 0, -cos(chi - chi0)). The lateral
    hinge offset is neglected (ASSUMPTION: both wing roots on the body's plane of symmetry).
    """
    delta = insect.body_angle_rad - insect.free_body_angle_rad
    l1 = insect.hinge_to_cg_m
    return np.array([-l1 * math.sin(delta), 0.0, -l1 * math.cos(delta)])
