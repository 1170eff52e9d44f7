"""Prescribed wing kinematics relative to the body (paper §2.4; Sun & Xiong 2005, J Exp Biol
208:447-459, "Materials and methods").

Angles of one wing, all analytic in time with their first and second derivatives:

* stroke (positional) angle phi, in the stroke plane, measured from the body's lateral axis and
  positive toward the tail. Simple harmonic about the mean stroke angle phi_bar:
      phi(t) = phi_bar + (Phi/2) cos(2 pi n t),
  so the downstroke (0 <= phase < 1/2) runs from phi_max (rear) to phi_min (front), as in the
  paper's Fig. 4. With this sign convention a positive phi_bar moves the wings backward, which
  is what balances the nose-up moment of a hinge lying ahead of the centre of mass; the paper's
  Table 2 values of phi_bar are positive for exactly the insects whose hinge lies ahead
  (chi < chi_0), and 0 for the dronefly (chi = chi_0).
* geometric pitch psi of the chord about the span axis, relative to the stroke plane: the angle
  between the chord (trailing edge -> leading edge) and the direction of the downstroke.
  psi = alpha_d in mid-downstroke and pi - alpha_u in mid-upstroke, where the wing again moves
  leading edge first, at angle of attack alpha_u.
  Around each stroke reversal the wing flips with the harmonic rate profile of Sun & Tang
  (2002) / Sun & Xiong (2005):
      psi_dot = (Delta / dt_r) (1 - cos(2 pi (t - t_s) / dt_r)),   t_s <= t <= t_s + dt_r,
  which integrates to the flip Delta = +-(pi - alpha_u - alpha_d); the rotation is symmetric
  about the reversal (it starts dt_r/2 before it).
* deviation: zero (the paper's kinematics have none); kept so that messages and users can carry it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .insects import InsectParams


@dataclass(frozen=True)
class WingKinematicsParams:
    """What fixes the wing motion: Table 1 values plus the three trim unknowns (paper §2.6)."""

    stroke_amplitude_rad: float    # Phi
    wingbeat_frequency_hz: float   # n
    mean_stroke_rad: float         # phi_bar
    alpha_down_rad: float          # alpha_d
    alpha_up_rad: float            # alpha_u
    flip_fraction: float           # flip duration / wingbeat period
    stroke_plane_angle_rad: float  # beta

    def __post_init__(self) -> None:
        for name in ("stroke_amplitude_rad", "wingbeat_frequency_hz", "mean_stroke_rad",
                     "alpha_down_rad", "alpha_up_rad", "flip_fraction", "stroke_plane_angle_rad"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"{name} must be finite, got {value!r}")
        if self.wingbeat_frequency_hz <= 0.0:
            raise ValueError(f"wingbeat_frequency_hz must be positive, got {self.wingbeat_frequency_hz}")
        if not 0.0 < self.flip_fraction <= 0.5:
            raise ValueError(f"flip_fraction must be in (0, 0.5], got {self.flip_fraction}")

    @property
    def period_s(self) -> float:
        return 1.0 / self.wingbeat_frequency_hz


def kinematics_for(insect: InsectParams, alpha_down_rad: float, alpha_up_rad: float,
                   mean_stroke_rad: float) -> WingKinematicsParams:
    return WingKinematicsParams(
        stroke_amplitude_rad=insect.stroke_amplitude_rad,
        wingbeat_frequency_hz=insect.wingbeat_frequency_hz,
        mean_stroke_rad=mean_stroke_rad,
        alpha_down_rad=alpha_down_rad,
        alpha_up_rad=alpha_up_rad,
        flip_fraction=insect.flip_fraction,
        stroke_plane_angle_rad=insect.stroke_plane_angle_rad,
    )


@dataclass(frozen=True)
class WingAngles:
    """Angles (rad), rates (rad/s) and accelerations (rad/s^2) of one wing; arrays of shape (N,)."""

    stroke: np.ndarray
    stroke_rate: np.ndarray
    stroke_accel: np.ndarray
    pitch: np.ndarray
    pitch_rate: np.ndarray
    pitch_accel: np.ndarray
    deviation: np.ndarray
    deviation_rate: np.ndarray
    deviation_accel: np.ndarray
    angle_of_attack: np.ndarray   # nominal, relative to the stroke direction

    def __len__(self) -> int:
        return int(self.stroke.shape[0])

    def at(self, index: int) -> "WingAngles":
        """The sample ``index`` as a length-1 WingAngles."""
        return WingAngles(*(np.atleast_1d(getattr(self, f)[index]) for f in _ANGLE_FIELDS))


_ANGLE_FIELDS = ("stroke", "stroke_rate", "stroke_accel", "pitch", "pitch_rate", "pitch_accel",
                 "deviation", "deviation_rate", "deviation_accel", "angle_of_attack")


def wingbeat_phase(kin: WingKinematicsParams, time_s: np.ndarray) -> np.ndarray:
    """Phase within the wingbeat in [0, 1); 0 is the start of the downstroke."""
    cycles = np.asarray(time_s, dtype=float) * kin.wingbeat_frequency_hz
    return cycles - np.floor(cycles)


def _flip(phase_into_flip: np.ndarray, delta: float, flip_duration_s: float):
    """Harmonic flip: angle increment, rate and acceleration at s = (t - t_s)/dt_r in [0, 1]."""
    s = phase_into_flip
    two_pi_s = 2.0 * math.pi * s
    increment = delta * (s - np.sin(two_pi_s) / (2.0 * math.pi))
    rate = (delta / flip_duration_s) * (1.0 - np.cos(two_pi_s))
    accel = (delta / flip_duration_s**2) * 2.0 * math.pi * np.sin(two_pi_s)
    return increment, rate, accel


def wing_angles(kin: WingKinematicsParams, time_s: np.ndarray | float) -> WingAngles:
    """Analytic angles, rates and accelerations at the times ``time_s`` (s)."""
    t = np.atleast_1d(np.asarray(time_s, dtype=float))
    omega = 2.0 * math.pi * kin.wingbeat_frequency_hz
    half_amp = 0.5 * kin.stroke_amplitude_rad
    stroke = kin.mean_stroke_rad + half_amp * np.cos(omega * t)
    stroke_rate = -half_amp * omega * np.sin(omega * t)
    stroke_accel = -half_amp * omega**2 * np.cos(omega * t)

    phase = wingbeat_phase(kin, t)
    f = kin.flip_fraction
    flip_s = f * kin.period_s
    psi_down = kin.alpha_down_rad
    psi_up = math.pi - kin.alpha_up_rad
    delta = psi_up - psi_down                        # supination (end of downstroke)

    pitch = np.empty_like(t)
    pitch_rate = np.zeros_like(t)
    pitch_accel = np.zeros_like(t)
    # mid-downstroke plateau, mid-upstroke plateau
    down = (phase >= 0.5 * f) & (phase < 0.5 - 0.5 * f)
    up = (phase >= 0.5 + 0.5 * f) & (phase < 1.0 - 0.5 * f)
    pitch[down] = psi_down
    pitch[up] = psi_up
    # supination: phase in [0.5 - f/2, 0.5 + f/2), from psi_down to psi_up
    sup = (phase >= 0.5 - 0.5 * f) & (phase < 0.5 + 0.5 * f)
    inc, rate, acc = _flip((phase[sup] - (0.5 - 0.5 * f)) / f, delta, flip_s)
    pitch[sup], pitch_rate[sup], pitch_accel[sup] = psi_down + inc, rate, acc
    # pronation: phase in [1 - f/2, 1) or [0, f/2), from psi_up back to psi_down
    pro = ~(down | up | sup)
    s_pro = np.where(phase[pro] >= 0.5, phase[pro] - (1.0 - 0.5 * f), phase[pro] + 0.5 * f) / f
    inc, rate, acc = _flip(s_pro, -delta, flip_s)
    pitch[pro], pitch_rate[pro], pitch_accel[pro] = psi_up + inc, rate, acc

    downstroke = phase < 0.5
    angle_of_attack = np.where(downstroke, pitch, math.pi - pitch)
    zeros = np.zeros_like(t)
    return WingAngles(stroke, stroke_rate, stroke_accel, pitch, pitch_rate, pitch_accel,
                      zeros, zeros.copy(), zeros.copy(), angle_of_attack)


# ---------------------------------------------------------------- control inputs
#
# Sun & Wang (2007), "Flight stabilization control of a hovering model insect", J Exp Biol
# 210:2714-2722, Summary: dPhi and dphi_bar are changes in the stroke amplitude and the mean
# stroke angle; dalpha1 is an equal change, dalpha2 a differential change, of the geometric angles
# of attack of the down- and upstroke. We read "differential" as alpha_d + dalpha2 and
# alpha_u - dalpha2 (a positive dalpha2 raises the downstroke angle and lowers the upstroke one).

CONTROL_NAMES = ("dPhi", "dphibar", "dalpha1", "dalpha2")


@dataclass(frozen=True)
class ControlInputs:
    """Changes of the wing kinematics from trim (rad); the zero control is the trim."""

    stroke_amplitude_rad: float = 0.0      # dPhi
    mean_stroke_rad: float = 0.0           # dphi_bar
    alpha_equal_rad: float = 0.0           # dalpha1: alpha_d += d, alpha_u += d
    alpha_differential_rad: float = 0.0    # dalpha2: alpha_d += d, alpha_u -= d

    def __post_init__(self) -> None:
        for name, value in zip(CONTROL_NAMES, self.as_array()):
            if not math.isfinite(value):
                raise ValueError(f"control input {name} must be finite, got {value!r}")

    def as_array(self) -> np.ndarray:
        """(dPhi, dphi_bar, dalpha1, dalpha2) in rad, the order of :data:`CONTROL_NAMES`."""
        return np.array([self.stroke_amplitude_rad, self.mean_stroke_rad, self.alpha_equal_rad,
                         self.alpha_differential_rad])

    @classmethod
    def from_array(cls, values) -> "ControlInputs":
        v = [float(x) for x in np.asarray(values, dtype=float).reshape(-1)]
        if len(v) != len(CONTROL_NAMES):
            raise ValueError(f"a control vector has {len(CONTROL_NAMES)} entries {CONTROL_NAMES}, got {len(v)}")
        return cls(*v)

    @classmethod
    def single(cls, name: str, value_rad: float) -> "ControlInputs":
        """One input by its name in :data:`CONTROL_NAMES`, the others zero."""
        if name not in CONTROL_NAMES:
            raise ValueError(f"unknown control input {name!r}; known: {', '.join(CONTROL_NAMES)}")
        v = np.zeros(len(CONTROL_NAMES))
        v[CONTROL_NAMES.index(name)] = value_rad
        return cls.from_array(v)


ZERO_CONTROL = ControlInputs()


def apply_control(kin: WingKinematicsParams, control: ControlInputs) -> WingKinematicsParams:
    """The kinematics with ``control`` held constant. The zero control returns ``kin`` itself, so
    the trim kinematics are reproduced bit for bit."""
    if control == ZERO_CONTROL:
        return kin
    amplitude = kin.stroke_amplitude_rad + control.stroke_amplitude_rad
    if amplitude <= 0.0:
        raise ValueError(f"dPhi = {control.stroke_amplitude_rad} rad leaves a stroke amplitude "
                         f"{amplitude} rad <= 0")
    return WingKinematicsParams(
        stroke_amplitude_rad=amplitude,
        wingbeat_frequency_hz=kin.wingbeat_frequency_hz,
        mean_stroke_rad=kin.mean_stroke_rad + control.mean_stroke_rad,
        alpha_down_rad=kin.alpha_down_rad + control.alpha_equal_rad + control.alpha_differential_rad,
        alpha_up_rad=kin.alpha_up_rad + control.alpha_equal_rad - control.alpha_differential_rad,
        flip_fraction=kin.flip_fraction,
        stroke_plane_angle_rad=kin.stroke_plane_angle_rad,
    )


def _blend_step(s: np.ndarray):
    """sigma(s) = s - sin(2 pi s)/(2 pi) on [0, 1] and its first two derivatives in s: the flip's
    own profile, so sigma' and sigma'' vanish at both ends (C2 joins to 0 and 1)."""
    two_pi_s = 2.0 * math.pi * s
    return (s - np.sin(two_pi_s) / (2.0 * math.pi), 1.0 - np.cos(two_pi_s),
            2.0 * math.pi * np.sin(two_pi_s))


def controlled_wing_angles(kin: WingKinematicsParams, controls, time_s) -> WingAngles:
    """Wing angles when ``controls[k]`` (a sequence of :class:`ControlInputs`) is the control of
    wingbeat k, i.e. of the times k T <= t < (k+1) T, and the change from ``controls[k-1]`` is
    blended over the pronation flip centred on t = k T (phase in [-f/2, f/2), f the flip
    fraction): a = (1 - sigma) a_{k-1} + sigma a_k with the C2 step sigma of :func:`_blend_step`,
    the rates and accelerations by the product rule, so angles, rates and accelerations are
    continuous across every change. Times before 0 use ``controls[0]``, times after the last
    wingbeat the last control. Outside the blend windows the angles are exactly
    ``wing_angles(apply_control(kin, controls[k]), t)``.
    """
    controls = tuple(controls)
    if not controls:
        raise ValueError("controls must hold at least one ControlInputs")
    t = np.atleast_1d(np.asarray(time_s, dtype=float))
    half = 0.5 * kin.flip_fraction
    cycles = t * kin.wingbeat_frequency_hz
    k_new = np.floor(cycles + half).astype(int)        # the wingbeat whose control is (being) applied
    s = (cycles - k_new + half) / kin.flip_fraction    # position in the blend window, >= 1 outside
    blending = s < 1.0
    last = len(controls) - 1
    k_new_c = np.clip(k_new, 0, last)
    k_old_c = np.where(blending, np.clip(k_new - 1, 0, last), k_new_c)
    blending &= k_old_c != k_new_c
    new = _angles_at(kin, controls, k_new_c, t)
    fields = {f: getattr(new, f).copy() for f in _ANGLE_FIELDS}
    if np.any(blending):
        idx = np.flatnonzero(blending)
        sigma, dsig, ddsig = _blend_step(s[idx])
        rate_s = kin.wingbeat_frequency_hz / kin.flip_fraction      # ds/dt
        dsig, ddsig = dsig * rate_s, ddsig * rate_s**2
        old = _angles_at(kin, controls, k_old_c[idx], t[idx])
        for angle, rate, accel in (("stroke", "stroke_rate", "stroke_accel"),
                                   ("pitch", "pitch_rate", "pitch_accel"),
                                   ("deviation", "deviation_rate", "deviation_accel")):
            a1, r1, c1 = fields[angle][idx], fields[rate][idx], fields[accel][idx]
            a0, r0, c0 = getattr(old, angle), getattr(old, rate), getattr(old, accel)
            da, dr = a1 - a0, r1 - r0
            fields[angle][idx] = a0 + sigma * da
            fields[rate][idx] = r0 + sigma * dr + dsig * da
            fields[accel][idx] = c0 + sigma * (c1 - c0) + 2.0 * dsig * dr + ddsig * da
        fields["angle_of_attack"][idx] = old.angle_of_attack + sigma * (fields["angle_of_attack"][idx]
                                                                         - old.angle_of_attack)
    return WingAngles(**fields)


def _angles_at(kin: WingKinematicsParams, controls, indices: np.ndarray, t: np.ndarray) -> WingAngles:
    """wing_angles of control ``controls[indices[i]]`` at ``t[i]``."""
    fields = {f: np.empty_like(t) for f in _ANGLE_FIELDS}
    for j in np.unique(indices):
        mask = indices == j
        angles = wing_angles(apply_control(kin, controls[j]), t[mask])
        for f in _ANGLE_FIELDS:
            fields[f][mask] = getattr(angles, f)
    return WingAngles(**fields)
