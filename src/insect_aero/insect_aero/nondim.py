"""Reference scales of the paper and the conversions between SI and non-dimensional values.

Sun, Wang & Xiong (2007) §2.3: reference length c (mean chord), velocity U = 2 Phi n r2
(mean flapping speed at r2), time c/U; forces by 0.5 rho U^2 S_t, moments by
0.5 rho U^2 S_t c, m+ = m / (0.5 rho S_t c), I+ = I_y / (0.5 rho S_t c^3), g+ = g c / U^2,
S_t = 2 S (both wings). This module is the one place where those conversions live.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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

    # SI <-> non-dimensional values of the body state (scalars or arrays)
    def velocity_nd(self, velocity_m_s):
        """A velocity in m/s in units of U."""
        return velocity_m_s / self.velocity_m_s

    def velocity_si(self, velocity_nd):
        """A velocity in units of U in m/s."""
        return velocity_nd * self.velocity_m_s

    def rate_nd(self, rate_rad_s):
        """A pitch rate in rad/s in units of U/c."""
        return rate_rad_s * self.time_s

    def rate_si(self, rate_nd):
        """A pitch rate in units of U/c in rad/s."""
        return rate_nd / self.time_s

    def length_nd(self, length_m):
        """A length in m in units of c."""
        return length_m / self.chord_m

    def time_nd(self, time_s):
        """A time in s in units of c/U."""
        return time_s / self.time_s

    def state_to_nd(self, states) -> np.ndarray:
        """(..., >= 4) SI body states (u, w, q, theta, ...) -> (..., 4) (u+, w+, q+, theta),
        with one multiplication by the reciprocal scales for whole arrays."""
        s = np.asarray(states, dtype=float)
        return s[..., :4] * np.array([1.0 / self.velocity_m_s, 1.0 / self.velocity_m_s, self.time_s, 1.0])

    def state_to_si(self, states_nd) -> np.ndarray:
        """(..., 4) (u+, w+, q+, theta) -> (..., 4) SI (u, w, q, theta), one multiplication."""
        return np.asarray(states_nd, dtype=float) * np.array([self.velocity_m_s, self.velocity_m_s,
                                                               1.0 / self.time_s, 1.0])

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
