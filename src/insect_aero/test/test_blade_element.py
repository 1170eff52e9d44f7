"""Quasi-steady blade-element loads: revolving-wing oracle, a slow loop reference for the
vectorised code, strip and phase convergence, symmetry and the added-mass cycle mean."""

import math

import numpy as np
import pytest

from insect_aero.blade_element import (BodyMotion, StripAir, both_wing_loads, right_wing_strip_forces,
                                       body_motion_components, wing_geometry, wing_loads, drag_coefficient,
                                       lift_coefficient, right_wing_loads, wing_model)
from insect_aero.cycle_means import mean_coefficients, sample_times
from insect_aero.insects import load_insect
from insect_aero.kinematics import WingAngles, kinematics_for, wing_angles
from insect_aero.nondim import reference_scales
from insect_aero.wing_frames import wing_frames

HOVERFLY = load_insect("hoverfly")
MODEL = wing_model(HOVERFLY)
SCALES = reference_scales(HOVERFLY)


def _steady_revolving(alpha_rad, stroke_rate, n=1, stroke=0.3):
    """A wing revolving at a constant rate with constant pitch (the robotic-wing experiments behind the fit)."""
    one = np.ones(n)
    # moving forward (phi decreasing) at pitch alpha: leading edge first at angle of attack alpha
    return WingAngles(stroke * one, -stroke_rate * one, 0 * one, alpha_rad * one, 0 * one, 0 * one,
                      0 * one, 0 * one, 0 * one, alpha_rad * one)


@pytest.mark.parametrize("alpha_deg", [10.0, 30.0, 45.0, 70.0])
def test_revolving_wing_reproduces_the_coefficient_fit(alpha_deg):
    alpha = math.radians(alpha_deg)
    rate = 800.0
    loads = right_wing_loads(MODEL, _steady_revolving(alpha, rate), BodyMotion())
    st = MODEL.strips
    q_s = 0.5 * HOVERFLY.air_density_kg_m3 * rate**2 * np.sum(st.chord_m * st.radius_m**2) * st.width_m
    f = loads.translational.force_n[0]
    frames = wing_frames(_steady_revolving(alpha, rate), 0.0)
    e_span = frames.e_span[0]
    e_motion = np.cross([0, 0, 1.0], e_span)          # direction of decreasing phi (forward stroke)
    e_motion = -e_motion                               # e_t points toward increasing phi
    lift = -f[2]
    drag = -np.dot(f, e_motion)
    assert lift / q_s == pytest.approx(float(lift_coefficient(alpha)), rel=1e-12)
    assert drag / q_s == pytest.approx(float(drag_coefficient(alpha)), rel=1e-12)
    # no pitch rate, no body rotation: no rotational force
    assert np.allclose(loads.rotational.force_n, 0.0, atol=1e-20)


def _slow_reference(model, angles, body, air=None):
    """Loop over samples and strips with plain floats: an independent oracle. ``air``: a StripAir
    (the velocities relative to the moving air, the Munk term with the relative velocity)."""
    def cross(a, b):
        return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]

    def dot(a, b):
        return sum(x * y for x, y in zip(a, b))

    def add(*vs):
        return [sum(c) for c in zip(*vs)]

    def scale(k, v):
        return [k * x for x in v]

    rho = model.air_density_kg_m3
    x0 = model.strips.pitch_axis_offset_nd
    beta = model.stroke_plane_angle_rad
    hinge = list(model.hinge_m)
    out_f, out_m = [], []
    for i in range(len(angles)):
        phi, psi = angles.stroke[i], angles.pitch[i]
        def to_body(v):
            return [v[0] * math.cos(beta) - v[2] * math.sin(beta), v[1],
                    v[0] * math.sin(beta) + v[2] * math.cos(beta)]
        e_s = to_body([-math.sin(phi), math.cos(phi), 0.0])
        e_t = to_body([-math.cos(phi), -math.sin(phi), 0.0])
        e_z = to_body([0.0, 0.0, 1.0])
        e_c = add(scale(-math.cos(psi), e_t), scale(-math.sin(psi), e_z))
        e_n = cross(e_s, e_c)
        w_rel = add(scale(angles.stroke_rate[i], e_z), scale(angles.pitch_rate[i], e_s))
        w_rel_dot = add(scale(angles.stroke_accel[i], e_z), scale(angles.pitch_accel[i], e_s),
                        scale(angles.stroke_rate[i] * angles.pitch_rate[i], cross(e_z, e_s)))
        V = [body.u_m_s, 0.0, body.w_m_s]
        wb = [0.0, body.q_rad_s, 0.0]
        F = [0.0, 0.0, 0.0]
        M = [0.0, 0.0, 0.0]
        for j, (r, c) in enumerate(zip(model.strips.radius_m, model.strips.chord_m)):
            dr = model.strips.width_m
            a, a_dot = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
            if air is not None:
                a = [air.u_m_s[i, j], 0.0, air.w_m_s[i, j]]
                a_dot = [air.u_rate_m_s2[i, j], 0.0, air.w_rate_m_s2[i, j]]
            rho_a = scale(r, e_s)
            p_a = add(hinge, rho_a)
            v = add(V, cross(wb, p_a), cross(w_rel, rho_a), scale(-1, a))
            vc, vn = dot(v, e_c), dot(v, e_n)
            sp = math.hypot(vc, vn)
            alpha = math.atan2(abs(vn), abs(vc))
            a_deg = math.degrees(alpha)
            cl = 0.225 + 1.58 * math.sin(math.radians(2.13 * a_deg - 7.20))
            cd = 1.92 - 1.55 * math.cos(math.radians(2.04 * a_deg - 9.82))
            # lift normal to v, on the side opposing the normal velocity; drag along -v
            v_plane = add(scale(vc, e_c), scale(vn, e_n))
            lift_dir = add(scale(vc, e_n), scale(-vn, e_c))
            lift_dir = scale(-math.copysign(1, vn) * math.copysign(1, vc) / sp, lift_dir)
            q = 0.5 * rho * sp * sp * c * dr
            f_tr = add(scale(q * cl, lift_dir), scale(-q * cd / sp, v_plane))
            x_cp = 0.25 + 0.5 * alpha / math.pi
            x_app = (x0 - x_cp) * c if vc >= 0 else (x0 - (1 - x_cp)) * c
            m_tr = cross(add(p_a, scale(x_app, e_c)), f_tr)
            om_s = dot(add(w_rel, wb), e_s)
            f_rot = scale(math.pi * (0.75 - x0) * rho * c * c * dr * vc * om_s, e_n)
            p_m = add(p_a, scale((x0 - 0.5) * c, e_c))
            m_rot = cross(p_m, f_rot)
            rho_m = add(rho_a, scale((x0 - 0.5) * c, e_c))
            pdot = cross(w_rel, rho_m)
            v_m = add(V, cross(wb, p_m), pdot, scale(-1, a))
            ma = math.pi * rho * c * c * dr / 4
            vnm = dot(v_m, e_n)
            P = scale(ma * vnm, e_n)
            vm_rate = add(cross(wb, pdot), cross(w_rel_dot, rho_m), cross(w_rel, pdot), scale(-1, a_dot))
            en_rate = cross(w_rel, e_n)
            vnm_rate = dot(vm_rate, e_n) + dot(v_m, en_rate)
            Pdot = add(scale(ma * vnm_rate, e_n), scale(ma * vnm, en_rate))
            f_am = scale(-1, add(Pdot, cross(wb, P)))
            m_am = add(cross(p_m, f_am), scale(-1, cross(v_m, P)))
            F = add(F, f_tr, f_rot, f_am)
            M = add(M, m_tr, m_rot, m_am)
        out_f.append(F)
        out_m.append(M)
    return np.array(out_f), np.array(out_m)


@pytest.mark.parametrize("name", ["hoverfly", "bumblebee"])
def test_vectorised_loads_match_the_slow_loop_reference(name):
    insect = load_insect(name)
    model = wing_model(insect, n_strips=12)
    kin = kinematics_for(insect, math.radians(25), math.radians(35), math.radians(4))
    angles = wing_angles(kin, sample_times(kin, 24))
    body = BodyMotion(u_m_s=0.3, w_m_s=-0.2, q_rad_s=15.0)
    fast = right_wing_loads(model, angles, body).total
    f_ref, m_ref = _slow_reference(model, angles, body)
    assert np.max(np.abs(fast.force_n - f_ref)) < 1e-12 * np.max(np.abs(f_ref))
    assert np.max(np.abs(fast.moment_nm - m_ref)) < 1e-12 * np.max(np.abs(m_ref))


def _some_air(n, s, seed=3):
    rng = np.random.default_rng(seed)
    return StripAir(*(scale * rng.standard_normal((n, s)) for scale in (0.4, 0.8, 30.0, 60.0)))


@pytest.mark.parametrize("name", ["hoverfly", "bumblebee"])
def test_loads_relative_to_a_per_strip_air_velocity_match_the_slow_loop(name):
    insect = load_insect(name)
    model = wing_model(insect, n_strips=12)
    kin = kinematics_for(insect, math.radians(25), math.radians(35), math.radians(4))
    angles = wing_angles(kin, sample_times(kin, 24))
    body = BodyMotion(u_m_s=0.3, w_m_s=-0.2, q_rad_s=15.0)
    air = _some_air(24, 12)
    fast = wing_loads(model, wing_geometry(model, angles), body, air).total
    f_ref, m_ref = _slow_reference(model, angles, body, air)
    assert np.max(np.abs(fast.force_n - f_ref)) < 1e-12 * np.max(np.abs(f_ref))
    assert np.max(np.abs(fast.moment_nm - m_ref)) < 1e-12 * np.max(np.abs(m_ref))


def test_no_air_and_still_air_give_the_same_floats_and_uniform_air_is_a_body_velocity():
    kin = kinematics_for(HOVERFLY, math.radians(25), math.radians(35), math.radians(4))
    angles = wing_angles(kin, sample_times(kin, 40))
    geometry = wing_geometry(MODEL, angles)
    body = BodyMotion(u_m_s=0.3, w_m_s=-0.2, q_rad_s=15.0)
    plain = wing_loads(MODEL, geometry, body)
    zeros = np.zeros((40, MODEL.strip_constants.n_strips))
    still = wing_loads(MODEL, geometry, body, StripAir(zeros, zeros, zeros, zeros))
    for part in ("translational", "rotational", "added_mass"):
        assert np.array_equal(getattr(plain, part).force_n, getattr(still, part).force_n)
        assert np.array_equal(getattr(plain, part).moment_nm, getattr(still, part).moment_nm)
    # a uniform, steady air velocity a is the body moving at V - a
    a_u, a_w = 0.1, -0.9
    moving = wing_loads(MODEL, geometry, body, StripAir(zeros + a_u, zeros + a_w, zeros, zeros)).total
    shifted = wing_loads(MODEL, geometry, BodyMotion(u_m_s=0.3 - a_u, w_m_s=-0.2 - a_w, q_rad_s=15.0)).total
    assert np.allclose(moving.force_n, shifted.force_n, rtol=0, atol=1e-13 * np.abs(shifted.force_n).max())
    assert np.allclose(moving.moment_nm, shifted.moment_nm, rtol=0, atol=1e-13 * np.abs(shifted.moment_nm).max())


def test_strip_forces_add_up_to_the_circulatory_force():
    kin = kinematics_for(HOVERFLY, math.radians(25), math.radians(35), math.radians(4))
    angles = wing_angles(kin, sample_times(kin, 40))
    geometry = wing_geometry(MODEL, angles)
    motion = body_motion_components(BodyMotion(u_m_s=0.3, w_m_s=-0.2, q_rad_s=15.0))
    air = _some_air(40, MODEL.strip_constants.n_strips)
    per_strip = right_wing_strip_forces(MODEL, geometry, motion, air)
    loads = wing_loads(MODEL, geometry, BodyMotion(u_m_s=0.3, w_m_s=-0.2, q_rad_s=15.0), air)
    circulatory = loads.translational.force_n + loads.rotational.force_n
    assert per_strip.shape == (40, MODEL.strip_constants.n_strips, 3)
    assert np.allclose(per_strip.sum(axis=1), circulatory, rtol=0, atol=1e-12 * np.abs(circulatory).max())


def test_strip_and_phase_convergence():
    kin = kinematics_for(HOVERFLY, math.radians(20), math.radians(21), math.radians(2))
    lifts = [mean_coefficients(wing_model(HOVERFLY, n), kin, SCALES).lift for n in (8, 16, 32, 64, 256)]
    diffs = np.abs(np.diff(lifts))
    assert np.all(diffs[1:] < diffs[:-1])                   # monotone convergence
    assert abs(lifts[2] - lifts[-1]) < 0.005 * lifts[-1]    # default 32 strips within 0.5 %
    phases = [mean_coefficients(MODEL, kin, SCALES, n_phase=n).lift for n in (60, 120, 480)]
    assert abs(phases[1] - phases[2]) < 1e-3 * phases[2]    # default 120 phases within 0.1 %


def test_mirrored_strokes_give_mirrored_horizontal_force():
    # alpha_d = alpha_u, phi_bar = 0, beta = 0: the upstroke is the fore-aft mirror image of the
    # downstroke, so X(t + T/2) = -X(t) and Z(t + T/2) = Z(t).
    kin = kinematics_for(HOVERFLY, math.radians(30), math.radians(30), 0.0)
    t = sample_times(kin, 40)
    a = both_wing_loads(MODEL, wing_angles(kin, t), BodyMotion()).total.force_n
    b = both_wing_loads(MODEL, wing_angles(kin, t + kin.period_s / 2), BodyMotion()).total.force_n
    scale = np.max(np.abs(a))
    assert np.max(np.abs(a[:, 0] + b[:, 0])) < 1e-9 * scale
    assert np.max(np.abs(a[:, 2] - b[:, 2])) < 1e-9 * scale
    assert abs(mean_coefficients(MODEL, kin, SCALES).horizontal) < 1e-12
    # and the wing pair has no lateral force, roll or yaw moment
    pair = both_wing_loads(MODEL, wing_angles(kin, t), BodyMotion()).total
    assert np.max(np.abs(pair.force_n[:, 1])) < 1e-15 and np.max(np.abs(pair.moment_nm[:, [0, 2]])) < 1e-15


@pytest.mark.parametrize("u, w", [(0.0, 0.0), (0.2, 0.0), (0.0, -0.3)])
def test_added_mass_force_has_zero_cycle_mean(u, w):
    # complete impulse form: F = -dP/dt with P periodic -> zero mean for steady translation
    kin = kinematics_for(HOVERFLY, math.radians(25), math.radians(30), math.radians(3))
    t = sample_times(kin, 2000)
    loads = both_wing_loads(MODEL, wing_angles(kin, t), BodyMotion(u_m_s=u, w_m_s=w))
    peak = np.max(np.abs(loads.added_mass.force_n))
    assert np.max(np.abs(loads.added_mass.force_n.mean(axis=0))) < 1e-3 * peak


def test_added_mass_force_is_minus_the_impulse_rate():
    kin = kinematics_for(HOVERFLY, math.radians(25), math.radians(30), math.radians(3))
    t = sample_times(kin, 50)
    h = kin.period_s * 1e-6
    body = BodyMotion(u_m_s=0.2, w_m_s=-0.1)             # no rotation: body-axis rate is inertial
    f = right_wing_loads(MODEL, wing_angles(kin, t), body).added_mass.force_n
    p_plus = right_wing_loads(MODEL, wing_angles(kin, t + h), body).added_mass_impulse_n_s
    p_minus = right_wing_loads(MODEL, wing_angles(kin, t - h), body).added_mass_impulse_n_s
    fd = -(p_plus - p_minus) / (2 * h)
    assert np.max(np.abs(fd - f)) < 1e-6 * np.max(np.abs(f))


def test_added_mass_resists_acceleration_and_munk_moment_turns_broadside():
    # a strip accelerating along its normal feels a force against the acceleration (dF/da = -m_a),
    # and in steady oblique translation the Munk moment turns it broadside to the flow
    # wing at rest relative to the body, spanwise along y (stroke angle 0): e_n, e_c in the x-z plane
    angles = _steady_revolving(math.radians(30), 0.0, stroke=0.0)
    fr = wing_frames(angles, 0.0)
    e_n = fr.e_normal[0]
    a = 1.0
    still = right_wing_loads(MODEL, angles, BodyMotion())
    acc = right_wing_loads(MODEL, angles, BodyMotion(u_dot_m_s2=a * e_n[0], w_dot_m_s2=a * e_n[2]))
    st = MODEL.strips
    m_a = 0.25 * math.pi * HOVERFLY.air_density_kg_m3 * np.sum(st.chord_m**2) * st.width_m
    df = (acc.added_mass.force_n[0] - still.added_mass.force_n[0]) / a
    assert np.dot(df, e_n) == pytest.approx(-m_a, rel=1e-12)
    # body moving leading edge first, with the air meeting the lower surface (positive alpha)
    e_c = fr.e_chord[0]
    v = 0.5 * e_c - 0.2 * e_n
    munk = right_wing_loads(MODEL, angles, BodyMotion(u_m_s=v[0], w_m_s=v[2]))
    m_munk = munk.added_mass.moment_nm[0] - np.cross(
        MODEL.hinge_m + 0 * e_c, munk.added_mass.force_n[0])      # steady: the force is zero anyway
    assert np.allclose(munk.added_mass.force_n[0], 0.0, atol=1e-18)
    # positive rotation about the span raises the leading edge, i.e. increases alpha
    assert np.dot(m_munk, fr.e_span[0]) > 0


def test_staged_geometry_is_bit_identical_per_sample_and_stages_compose():
    """Stage (a) of sample j computed among N samples equals stage (a) of sample j alone, bit for
    bit (so a phase table of it may be cached), and (a) then (b) is right_wing_loads exactly."""
    from insect_aero.blade_element import (body_motion_components, pair_longitudinal_loads,
                                           right_wing_load_array, wing_geometry, wing_loads)
    kin = kinematics_for(HOVERFLY, math.radians(25), math.radians(35), math.radians(4))
    angles = wing_angles(kin, sample_times(kin, 40))
    table = wing_geometry(MODEL, angles)
    body = BodyMotion(u_m_s=np.array([0.3]), w_m_s=np.array([-0.2]), q_rad_s=np.array([15.0]),
                      w_dot_m_s2=np.array([2.0]))
    for j in range(len(angles)):
        one = wing_geometry(MODEL, angles.at(j))
        assert np.array_equal(one.velocity, table.row(j).velocity)
        assert np.array_equal(one.basis, table.row(j).basis)
        direct = right_wing_loads(MODEL, angles.at(j), body)
        cached = wing_loads(MODEL, table.row(j), body)
        for part in ("translational", "rotational", "added_mass", "total"):
            assert np.array_equal(getattr(direct, part).force_n, getattr(cached, part).force_n)
            assert np.array_equal(getattr(direct, part).moment_nm, getattr(cached, part).moment_nm)
        assert np.array_equal(direct.added_mass_impulse_n_s, cached.added_mass_impulse_n_s)
        # the wing pair's longitudinal totals from the array equal both_wings().total exactly
        pair = direct.both_wings().total
        fx, fz, my = pair_longitudinal_loads(right_wing_load_array(MODEL, one, body_motion_components(body)))
        assert (fx[0], fz[0], my[0]) == (pair.force_n[0, 0], pair.force_n[0, 2], pair.moment_nm[0, 1])


def test_one_geometry_broadcasts_over_body_states():
    from insect_aero.blade_element import wing_geometry, wing_loads
    kin = kinematics_for(HOVERFLY, math.radians(25), math.radians(35), math.radians(4))
    angles = wing_angles(kin, np.array([0.3 * kin.period_s]))
    u = np.array([0.0, 0.2, -0.1])
    many = wing_loads(MODEL, wing_geometry(MODEL, angles), BodyMotion(u_m_s=u, q_rad_s=3.0)).total
    for i, ui in enumerate(u):
        one = right_wing_loads(MODEL, angles, BodyMotion(u_m_s=ui, q_rad_s=3.0)).total
        np.testing.assert_allclose(many.force_n[i], one.force_n[0], rtol=1e-14, atol=1e-14 * np.max(np.abs(one.force_n)))
        np.testing.assert_allclose(many.moment_nm[i], one.moment_nm[0], rtol=1e-14,
                                   atol=1e-14 * np.max(np.abs(one.moment_nm)))


def test_compiled_one_sample_loads_agree_with_the_array_form():
    """One sample and one body state go through the compiled loops (loads_kernel.py, numba is
    pinned); the same sample among two takes the numpy array form: they agree to round-off, at
    stroke reversal too (v_c through zero) and for a body moving in all of u, w, q."""
    from insect_aero import loads_kernel
    from insect_aero.blade_element import WingGeometry, body_motion_components, right_wing_load_array, wing_geometry
    pytest.importorskip("numba")
    assert loads_kernel.one_sample_loads is not None
    kin = kinematics_for(HOVERFLY, math.radians(25), math.radians(35), math.radians(4))
    angles = wing_angles(kin, sample_times(kin, 64))
    table = wing_geometry(MODEL, angles)
    for u, w, q in ((0.0, 0.0, 0.0), (0.3, -0.2, 15.0), (-0.5, 0.4, -40.0)):
        motion = body_motion_components(BodyMotion(np.array([u]), np.array([w]), np.array([q])))
        for j in range(len(angles)):
            one = table.row(j)
            compiled = right_wing_load_array(MODEL, one, motion)
            two = WingGeometry(np.repeat(one.velocity, 2, axis=0), np.repeat(one.basis, 2, axis=0))
            array = right_wing_load_array(MODEL, two, np.repeat(motion, 2, axis=0))[:1]
            scale = np.max(np.abs(array.reshape(-1, 3)), axis=0)
            np.testing.assert_allclose(compiled.reshape(-1, 3), array.reshape(-1, 3), rtol=0,
                                       atol=1e-13 * np.max(scale))
            # with a per-strip air (the local inflow's): the compiled loops take it too
            air = _some_air(1, MODEL.strip_constants.n_strips)
            air2 = StripAir(*(np.repeat(a, 2, axis=0) for a in (air.u_m_s, air.w_m_s, air.u_rate_m_s2,
                                                                  air.w_rate_m_s2)))
            compiled = right_wing_load_array(MODEL, one, motion, air)
            array = right_wing_load_array(MODEL, two, np.repeat(motion, 2, axis=0), air2)[:1]
            np.testing.assert_allclose(compiled.reshape(-1, 3), array.reshape(-1, 3), rtol=0,
                                       atol=1e-13 * np.max(np.abs(array.reshape(-1, 3))))
