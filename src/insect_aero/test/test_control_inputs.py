"""Control inputs of the wing kinematics (Sun & Wang 2007): definitions, the zero control is the
trim bit for bit, and the once-per-wingbeat change is continuous in angles, rates and
accelerations (analytic rates against central differences across the blend window)."""

import math

import numpy as np
import pytest

from insect_aero.insects import load_insect
from insect_aero.kinematics import (ZERO_CONTROL, ControlInputs, apply_control, controlled_wing_angles,
                                    kinematics_for, wing_angles)

KIN = kinematics_for(load_insect("hoverfly"), math.radians(30), math.radians(40), math.radians(3))
STEP = ControlInputs(math.radians(5), math.radians(-4), math.radians(3), math.radians(2))
FIELDS = ("stroke", "stroke_rate", "stroke_accel", "pitch", "pitch_rate", "pitch_accel", "angle_of_attack")


def test_zero_control_reproduces_the_trim_kinematics_bit_for_bit():
    assert apply_control(KIN, ZERO_CONTROL) is KIN
    t = np.linspace(-0.3, 3.7, 4001) * KIN.period_s
    ref = wing_angles(KIN, t)
    got = controlled_wing_angles(KIN, [ZERO_CONTROL] * 4, t)
    for f in FIELDS:
        assert np.array_equal(getattr(got, f), getattr(ref, f)), f


def test_definitions_of_the_four_inputs():
    d = math.radians(2)
    k = apply_control(KIN, ControlInputs.single("dPhi", d))
    assert k.stroke_amplitude_rad == KIN.stroke_amplitude_rad + d
    k = apply_control(KIN, ControlInputs.single("dphibar", d))
    assert k.mean_stroke_rad == KIN.mean_stroke_rad + d
    k = apply_control(KIN, ControlInputs.single("dalpha1", d))
    assert (k.alpha_down_rad, k.alpha_up_rad) == (KIN.alpha_down_rad + d, KIN.alpha_up_rad + d)
    k = apply_control(KIN, ControlInputs.single("dalpha2", d))
    assert (k.alpha_down_rad, k.alpha_up_rad) == (KIN.alpha_down_rad + d, KIN.alpha_up_rad - d)
    # mid-stroke the wing holds the new angles of attack
    a = wing_angles(k, np.array([0.25, 0.75]) * KIN.period_s)
    assert a.angle_of_attack == pytest.approx([KIN.alpha_down_rad + d, KIN.alpha_up_rad - d])


def test_bad_controls_are_refused():
    with pytest.raises(ValueError, match="dPhi"):
        ControlInputs(float("nan"))
    with pytest.raises(ValueError, match="stroke amplitude"):
        apply_control(KIN, ControlInputs(-2 * KIN.stroke_amplitude_rad))
    with pytest.raises(ValueError, match="unknown control"):
        ControlInputs.single("dn", 0.1)


def test_change_is_applied_at_the_stroke_reversal_and_is_c2():
    T, f = KIN.period_s, KIN.flip_fraction
    controls = [ZERO_CONTROL, STEP, ZERO_CONTROL]
    # outside the blend windows each wingbeat has exactly its control's kinematics
    t_in = np.linspace(1 + f / 2, 2 - f / 2, 50)[1:-1] * T
    exact = wing_angles(apply_control(KIN, STEP), t_in)
    got = controlled_wing_angles(KIN, controls, t_in)
    for fld in FIELDS:
        assert np.array_equal(getattr(got, fld), getattr(exact, fld))
    # across both switches: analytic rate/accel against central differences of angle/rate
    t = np.linspace(0.5, 2.5, 4001) * T
    h = T * 1e-6
    a, ap, am = (controlled_wing_angles(KIN, controls, x) for x in (t, t + h, t - h))
    for angle, rate, accel in (("stroke", "stroke_rate", "stroke_accel"), ("pitch", "pitch_rate", "pitch_accel")):
        fd_rate = (getattr(ap, angle) - getattr(am, angle)) / (2 * h)
        fd_accel = (getattr(ap, rate) - getattr(am, rate)) / (2 * h)
        assert np.max(np.abs(fd_rate - getattr(a, rate))) < 1e-6 * np.max(np.abs(getattr(a, rate)))
        assert np.max(np.abs(fd_accel - getattr(a, accel))) < 1e-5 * np.max(np.abs(getattr(a, accel)))
    # no jumps at the window edges: one-sided values 2e-9 T apart agree to 1e-6 of each field's
    # range (a smooth field moves ~1e-8 of it over that interval; a jump would be O(1))
    for edge in (1 - f / 2, 1 + f / 2, 2 - f / 2, 2 + f / 2):
        eps = 1e-9 * T
        lo, hi = (controlled_wing_angles(KIN, controls, edge * T + x) for x in (-eps, eps))
        for fld in FIELDS[:-1]:
            scale = np.max(np.abs(getattr(a, fld)))
            assert abs(getattr(hi, fld)[0] - getattr(lo, fld)[0]) < 1e-6 * scale, (edge, fld)
