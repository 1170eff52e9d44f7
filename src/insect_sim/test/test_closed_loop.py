"""The closed loop in-process (insect_sim.dynamics.closed_loop, insect_stability.control_law,
insect_stability.closed_loop_identification): the same functions the flight-controller and
kinematics nodes call (the bus run equals this, test/test_flight_controller.py).

- the law: the sampled controller's output, the limits and the saturation count;
- the controlled kinematics with zero controls are the trim's (to rounding: the times are one
  period later), and the law off is the open-loop run bit for bit;
- the hoverfly hovers 2000 wingbeats with a disturbance (u, w, q, theta in turn) every 50
  wingbeats, every one decays; from that run the closed loop is identified with the inputs known.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from insect_aero.kinematics import ZERO_CONTROL, ControlInputs, wing_angles
from insect_stability.analysis import analyse_insect
from insect_stability.closed_loop_identification import identify_closed_loop
from insect_stability.control_law import (ControlLawError, check_input_limit, control_update, dither, initial_memory,
                                          make_law, startup_outputs)
from insect_stability.identification import match_eigenvalues
from insect_sim.dynamics.closed_loop import (controlled_wingbeat_angles, decay_ratios, every_n_wingbeats,
                                             run_closed_loop)
from insect_sim.dynamics.disturbance_requests import DisturbanceLimits, parse_request
from insect_sim.dynamics.orbit import find_periodic_orbit
from insect_sim.dynamics.stepper import advance, aero_sample, kinematics_time_s
from insect_sim.dynamics.wingbeat_plant import wingbeat_plant
from insect_sim.graph.sim_setup import build_setup

SPW = 32
DISTURBANCES = ("du_nd", "dw_nd", "dq_nd", "dtheta_rad")


@pytest.fixture(scope="module")
def analyses():
    return {name: analyse_insect(name, with_paper_check=False) for name in ("hoverfly",)}


def _sim(insect):
    system = build_setup(insect, SPW, "midpoint").system
    return system, find_periodic_orbit(system, scheme="coupled", load_mode="midpoint")


def _every_50(system, wingbeats, amplitude=0.005, first=5):
    """A step disturbance every 50 wingbeats at a wingbeat's first step: u, w, q, theta in turn."""
    due = every_n_wingbeats(system, wingbeats, amplitude, 50, first)
    assert [due[k][0] for k in sorted(due)[:4]] == [
        parse_request([name], [amplitude], DisturbanceLimits(), system, k * system.dt_s)
        for name, k in zip(DISTURBANCES, sorted(due))]
    return due


def test_law_is_the_sampled_controller_with_limits(analyses):
    law = make_law(analyses["hoverfly"], "lqr", delay_wingbeats=2, input_weight_scale=1.0,
                   limit_rad=math.radians(2.0))
    assert law.inputs == ("dPhi", "dphibar", "dalpha1", "dalpha2") and law.delay_wingbeats == 2
    assert [o.wingbeat_index for o in startup_outputs(law)] == [0, 1]
    mem = initial_memory(law)
    x = np.array([0.0, 0.0, 0.01, 0.0])
    mem, out = control_update(law, mem, 0, x)
    assert out.wingbeat_index == 2 and out.measured_wingbeat_index == 0
    np.testing.assert_array_equal(out.unsaturated_rad, law.controller.control(x, (np.zeros(4), np.zeros(4))))
    clipped = np.clip(out.unsaturated_rad, -law.limit_rad, law.limit_rad)
    np.testing.assert_array_equal(out.control.as_array(), clipped)
    assert out.saturated == tuple(abs(v) > law.limit_rad for v in out.unsaturated_rad) and any(out.saturated)
    assert out.saturated_wingbeats == 1
    # the memory holds what was sent (clipped), newest first
    np.testing.assert_array_equal(mem.sent[0], clipped)
    mem2, out2 = control_update(law, mem, 1, np.zeros(4))
    np.testing.assert_array_equal(out2.unsaturated_rad, law.controller.control(np.zeros(4), mem.sent))
    assert out2.saturated_wingbeats == 1 + any(out2.saturated)


@pytest.mark.parametrize("kwargs, reason", [
    ({"design": "pid"}, "design must be one of"),
    ({"delay_wingbeats": 0}, "delay_wingbeats must be an integer in 1..8"),
    ({"delay_wingbeats": 9}, "delay_wingbeats must be an integer in 1..8"),
    ({"input_weight_scale": 0.0}, "input_weight_scale must be finite and > 0"),
    ({"input_weight_scale": math.nan}, "input_weight_scale must be finite and > 0"),
    ({"limit_rad": 0.0}, "input limit must be > 0"),
    ({"limit_rad": math.radians(25.0)}, "<= 20 deg"),
    ({"dither_rad": math.radians(3.0)}, "the dither must be >= 0 and <= 2 deg"),
    ({"dither_rad": -0.001}, "the dither must be"),
])
def test_law_refuses_bad_settings(analyses, kwargs, reason):
    with pytest.raises(ControlLawError, match=reason):
        make_law(analyses["hoverfly"], **kwargs)
    if "limit_rad" in kwargs:
        with pytest.raises(ControlLawError, match=reason):
            check_input_limit(kwargs["limit_rad"])


def test_zero_controls_are_the_trim_kinematics_and_law_off_is_the_open_loop():
    system, orbit = _sim("hoverfly")
    zero = {k: ZERO_CONTROL for k in range(-1, 4)}
    angles = controlled_wingbeat_angles(system, 2, "midpoint", zero)
    trim = wing_angles(system.kinematics, np.array([kinematics_time_s(system, i, "midpoint") for i in range(SPW)]))
    # the same instant one period later: equal to rounding of cos(2 pi n (t + T))
    for field in ("stroke", "stroke_rate", "pitch", "pitch_rate", "pitch_accel"):
        a, b = getattr(angles, field), getattr(trim, field)
        assert np.max(np.abs(a - b)) <= 1e-9 * np.max(np.abs(b)), field
    with pytest.raises(KeyError):
        controlled_wingbeat_angles(system, 4, "midpoint", zero)
    # law None: exactly the open-loop loop of the graph without the controller
    due = _every_50(system, 3, first=1)
    run = run_closed_loop(system, orbit, None, 3 * SPW, "midpoint", due)
    y = np.array(orbit.samples[0], dtype=float)
    from insect_sim.dynamics.disturbance_requests import apply_request
    for k in range(3 * SPW + 1):
        for req in due.get(k, ()):
            y = apply_request(system, y, k * system.dt_s, req, orbit.samples[k % SPW])
        assert np.array_equal(run.states[k], y), k
        if k < 3 * SPW:
            ang = wing_angles(system.kinematics, kinematics_time_s(system, k, "midpoint"))
            y = advance(system, y, aero_sample(system, ang, y, breakdown=False), k * system.dt_s, system.dt_s)
    assert run.outputs == ()


def test_blend_keeps_angles_continuous_across_a_control_change():
    system, _ = _sim("hoverfly")
    c = ControlInputs(math.radians(3.0), math.radians(-4.0), math.radians(2.0), math.radians(1.0))
    controls = {0: ZERO_CONTROL, 1: c, 2: c}
    last = controlled_wingbeat_angles(system, 0, "midpoint", controls)
    first = controlled_wingbeat_angles(system, 1, "midpoint", controls)
    # one step apart across the pronation where the change is blended in: the angle moves by
    # about its rate times dt, not by the input's jump
    dt = system.dt_s
    for angle, rate in (("stroke", "stroke_rate"), ("pitch", "pitch_rate")):
        jump = getattr(first, angle)[0] - getattr(last, angle)[-1]
        predicted = 0.5 * (getattr(first, rate)[0] + getattr(last, rate)[-1]) * dt
        assert abs(jump - predicted) < 0.05 * abs(predicted) + 1e-6, angle


def test_hoverfly_hovers_2000_wingbeats_and_the_closed_loop_is_identified(analyses):
    """The issue's run (item 5): 2000 wingbeats, a disturbance every 50, each decays; then the
    closed loop identified from the same run with the inputs known, against the design (on the
    node's default plant, the wingbeat-resolved map)."""
    wingbeats = 2000
    system, orbit = _sim("hoverfly")
    law = make_law(analyses["hoverfly"], "paper", plant=wingbeat_plant(system, orbit, "midpoint"))
    due = _every_50(system, wingbeats)
    run = run_closed_loop(system, orbit, law, wingbeats * SPW, "midpoint", due)
    assert run.diverged_at_step is None
    assert len(run.states) == wingbeats * SPW + 1
    x = run.stroboscopic(SPW)
    starts = sorted(k // SPW for k in due)
    assert len(starts) == 40
    # decays: after 45 wingbeats under a fifth of its first wingbeats' size (the slowest
    # designed root, -0.0059 U/c, gives e^{-0.0059 * 45 T} = 0.13 for the heave mode)
    ratios = decay_ratios(x, starts)
    assert np.all(ratios < 0.2), ratios
    assert run.outputs[-1].saturated_wingbeats == 0
    ident = identify_closed_loop(x, run.controls()[:wingbeats + 1], law, skip=[j - 1 for j in starts])
    assert np.all(ident.fit_r2 > 0.999)
    # measured (docs/control.md §7): 0.04, 0.04, 0.07 % (the cycle-average plant: 0.1, 6.9, 6.4 %)
    assert np.all(ident.relative_difference < 0.005), ident.relative_difference
    assert np.all(ident.closed_eigenvalues_uc.real < 0)


def _identified_closed_loop(system, orbit, law, wingbeats):
    """The closed loop identified from a run of ``law`` with a disturbance every 50 wingbeats
    (transitions across a disturbance left out), as docs/control.md §7 measures it."""
    due = _every_50(system, wingbeats)
    run = run_closed_loop(system, orbit, law, wingbeats * SPW, "midpoint", due)
    assert run.diverged_at_step is None
    starts = sorted(k // SPW for k in due)
    return identify_closed_loop(run.stroboscopic(SPW), run.controls()[:wingbeats + 1], law,
                                skip=[j - 1 for j in starts])


@pytest.mark.parametrize("insect", ["dronefly", "bumblebee"])
def test_identified_closed_loop_is_the_design_on_the_wingbeat_plant(insect):
    """Issue 12's floor (5 %) for the dronefly and bumblebee, 400 wingbeats as docs/control.md
    §7; on the cycle-average plant the same runs give up to 9.1 and 8.0 %."""
    wingbeats = 400
    system, orbit = _sim(insect)
    law = make_law(analyse_insect(insect, with_paper_check=False), "paper",
                   plant=wingbeat_plant(system, orbit, "midpoint"))
    ident = _identified_closed_loop(system, orbit, law, wingbeats)
    # measured: dronefly 0.23, 0.03, 0.16 %; bumblebee 0.35, 1.04, 0.62 % (lqr: up to 2.9 %)
    assert np.all(ident.relative_difference < 0.025), ident.relative_difference


def test_with_a_dither_the_open_loop_a_is_identified_from_the_closed_loop_run(analyses):
    """A known +-0.2 deg excitation (control_law.dither) makes the plant identifiable from the
    closed-loop run (docs/control.md §7): its A against the periodic orbit's Floquet exponents
    (the wingbeat-resolved open loop, without any controller)."""
    law = make_law(analyses["hoverfly"], "paper", dither_rad=math.radians(0.2), dither_seed=7)
    signs = dither(law, 12) / law.dither_rad
    assert set(np.abs(signs)) == {1.0}
    np.testing.assert_array_equal(dither(law, 12), dither(law, 12))
    assert not np.array_equal(dither(law, 12), dither(law, 13)) or not np.array_equal(dither(law, 13), dither(law, 14))
    wingbeats = 400
    system, orbit = _sim("hoverfly")
    ident = _identified_closed_loop(system, orbit, law, wingbeats)
    floquet = np.log(orbit.floquet_multipliers.astype(complex)) / law.period_nd
    _, rel = match_eigenvalues(floquet, ident.open_eigenvalues_uc)
    # measured: 0.4 %, 3 %, 0.8 % (the pair); the phase-0 fit with u_{k+1} absorbed puts the
    # unstable pair at +0.0014 U/c instead of +0.0073
    assert np.all(rel < 0.06), rel
    assert np.all(ident.relative_difference < 0.10), ident.relative_difference
