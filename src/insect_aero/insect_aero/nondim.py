"""Reference scales of the paper and the conversions between SI and non-dimensional values.

Sun, Wang & Xiong (2007) §2.3: reference length c (mean chord), velocity U = 2 Phi n r2
(mean flapping speed at r2), time c/U; forces by 0.5 rho U^2 S_t, moments by
0.5 rho U^2 S_t c, m+ = m / (0.5 rho S_t c), I+ = I_y / (0.5 rho S_t c^3), g+ = g c / U^2,
S_t = 2 S (both wings). This module is the one place where those conversions live.
"""

from __future__ import annotations

from dataclasses import dataclass

from .insects import InsectParams


@dataclass(frozen=True)
class ReferenceScales:
    chord_m: float                 # c
    velocity_m_s: float            # U = 2 Phi n r2
    time_s: float                  # c / U
    wingbeat_frequency_hz: float   # n
    force_n: float                 # 0.5 rho U^2 S_t
    moment_nm: float               # 0.5 rho U^2 S_t c
    mass_nd: float                 # m+ (whole insect mass, as the paper uses in Eq. 28)
    inertia_nd: float              # I_y+
    gravity_nd: float              # g+
    weight_coefficient: float      # C_G = m g / (0.5 rho U^2 S_t)  (paper §2.6)

    @property
    def wingbeat_period_nd(self) -> float:
        """Wingbeat period in units of c/U."""
        return 1.0 / (self.wingbeat_frequency_hz * self.time_s)

    def uc_to_per_s(self, rate_uc: complex) -> complex:
        return rate_uc / self.time_s

    def uc_to_n(self, rate_uc: complex) -> complex:
        """An eigenvalue in U/c units to units of the wingbeat frequency n (paper Table 4)."""
        return rate_uc / (self.time_s * self.wingbeat_frequency_hz)


def reference_scales(insect: InsectParams) -> ReferenceScales:
    rho = insect.air_density_kg_m3
    c = insect.mean_chord_m
    r2 = insect.r2_over_R * insect.wing_length_m
    u_ref = 2.0 * insect.stroke_amplitude_rad * insect.wingbeat_frequency_hz * r2
    s_t = 2.0 * insect.wing_area_m2
    q_s = 0.5 * rho * u_ref**2 * s_t
    return ReferenceScales(
        chord_m=c,
        velocity_m_s=u_ref,
        time_s=c / u_ref,
        wingbeat_frequency_hz=insect.wingbeat_frequency_hz,
        force_n=q_s,
        moment_nm=q_s * c,
        mass_nd=insect.mass_kg / (0.5 * rho * s_t * c),
        inertia_nd=insect.pitch_inertia_kg_m2 / (0.5 * rho * s_t * c**3),
        gravity_nd=insect.gravity_m_s2 * c / u_ref**2,
        weight_coefficient=insect.mass_kg * insect.gravity_m_s2 / q_s,
    )
