"""The stability estimator told the control law, on a real Fast DDS bus (issue 12 item 5): the
launcher's graph with ``controller="paper"`` and the estimator on, recorded.

- the estimator does not change the lock-step: the bus states equal the in-process closed loop
  (insect_sim.dynamics.closed_loop) to 1e-12;
- every ClosedLoopReport in the bag is the offline ``identify_closed_loop`` of the recorded
  states and controls up to its wingbeat (same run: the same function on the same floats, so
  equal to rounding; 1e-9 relative leaves room only for a different BLAS summation order), one
  per wingbeat from the first that can be fitted, every control checked against the law;
- the final closed-loop eigenvalues are near the design's (docs/control.md §7, hoverfly at 2000
  wingbeats: within 0.07 % on the wingbeat plant, the default; 6.9 % on the cycle average);
- with the controller the open-loop ``stability/identified`` is not published (it would be
  neither A nor the closed loop), and without a dither the report says the open-loop A is not
  identified.

Every wait ends on an event; the timeouts are hang guards only.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from insect_sim.graph.contract import (TOPIC_CLOSED_LOOP, TOPIC_CONTROL, TOPIC_EVENTS, TOPIC_IDENTIFIED, TOPIC_STATE,
                                       qualified)
from insect_sim.graph.launcher import Launcher, hover_graph, ros_param

SPW = 32
WINGBEATS = 130
EVERY = 25
HANG_GUARD_S = 600.0
NAMES = ("du_nd", "dw_nd", "dq_nd", "dtheta_rad")
SCRIPT = [{"at_step": j * SPW, "values": {NAMES[i % 4]: 0.005}} for i, j in enumerate(range(5, WINGBEATS, EVERY))]


def _messages(path, topic):
    from mcap_ros2.reader import read_ros2_messages
    return [m.ros_msg for m in read_ros2_messages(str(path), topics=[topic])]


def _run(env, bag, **kwargs):
    specs = hover_graph("hoverfly", SPW, WINGBEATS * SPW, SCRIPT, record=str(bag), controller="paper",
                        step_timeout_s=HANG_GUARD_S, **kwargs)
    guards = (*ros_param("startup_timeout_s", HANG_GUARD_S), *ros_param("shutdown_ack_timeout_s", HANG_GUARD_S))
    specs = [dataclasses.replace(s, argv=s.argv + guards) if s.name == "dynamics" else s for s in specs]
    lines = []
    result = Launcher(specs, env=env, echo=lines.append, stop_timeout_s=HANG_GUARD_S,
                      stall_timeout_s=HANG_GUARD_S).run(timeout_s=3 * HANG_GUARD_S)
    return result, lines


def _law():
    """The controller's law, by the nodes' function (graph/control_parameters: the default plant)."""
    from insect_sim.graph.control_parameters import ControlLawValues, build_control_law
    return build_control_law(ControlLawValues("hoverfly", SPW, load_mode="midpoint")).law


def test_estimator_identifies_the_closed_loop_online_as_offline(ros_env, tmp_path):
    from insect_stability.closed_loop_identification import identify_closed_loop
    from insect_sim.dynamics.closed_loop import run_closed_loop
    from insect_sim.dynamics.disturbance_requests import DisturbanceLimits, parse_request
    from insect_sim.dynamics.orbit import find_periodic_orbit
    from insect_sim.graph.sim_setup import build_setup

    bag = tmp_path / "run.mcap"
    result, lines = _run(ros_env, bag)
    assert result.exit_code == 0, result.message
    states = _messages(bag, qualified(TOPIC_STATE))
    controls = _messages(bag, qualified(TOPIC_CONTROL))
    events = _messages(bag, qualified(TOPIC_EVENTS))
    reports = _messages(bag, qualified(TOPIC_CLOSED_LOOP))
    assert [m.step_index for m in states] == list(range(WINGBEATS * SPW + 1))
    assert [e.effective_step for e in events] == [e["at_step"] for e in SCRIPT]
    assert _messages(bag, qualified(TOPIC_IDENTIFIED)) == []

    # the lock-step is the in-process closed loop's (the estimator reads, never writes, it)
    system = build_setup("hoverfly", SPW, "midpoint").system
    law = _law()
    orbit = find_periodic_orbit(system, scheme="coupled", load_mode="midpoint")
    due = {e["at_step"]: [parse_request(list(e["values"]), list(e["values"].values()), DisturbanceLimits(), system,
                                        e["at_step"] * system.dt_s)] for e in SCRIPT}
    ref = run_closed_loop(system, orbit, law, WINGBEATS * SPW, "midpoint", due)
    bus = np.array([[m.u_m_s, m.w_m_s, m.q_rad_s, m.theta_rad, m.x_m, m.z_m] for m in states])
    assert np.max(np.abs(bus - ref.states) / np.max(np.abs(ref.states), axis=0)) < 1e-12

    # one report per wingbeat, in order, from the first the fit determines up to the last state
    assert reports, "no closed-loop report"
    wingbeats = [r.wingbeat_index for r in reports]
    assert wingbeats == list(range(wingbeats[0], WINGBEATS + 1)) and wingbeats[0] > SCRIPT[0]["at_step"] // SPW
    assert all(r.law_verified and r.design == "paper" and r.delay_wingbeats == 1 for r in reports)
    assert all(not r.open_loop_identified and "not identifiable" in r.note for r in reports)
    assert not any("ERROR" in line for line in lines if line.startswith("[stability_estimator]")), lines

    x = np.array([[m.du_nd, m.dw_nd, m.dq_nd, m.dtheta_rad] for m in states])[::SPW]
    u = np.array([[m.stroke_amplitude_rad, m.mean_stroke_rad, m.alpha_equal_rad, m.alpha_differential_rad]
                  for m in controls])
    starts = [e.effective_step // SPW for e in events]
    for r in reports:
        w = r.wingbeat_index
        offline = identify_closed_loop(x[:w + 1], u[:w + 1], law, skip=[j - 1 for j in starts if j - 1 < w])
        online = np.array(r.closed_real_uc) + 1j * np.array(r.closed_imag_uc)
        scale = np.max(np.abs(offline.closed_eigenvalues_uc))
        assert np.max(np.abs(online - offline.closed_eigenvalues_uc)) <= 1e-9 * scale, w
        closed = np.array(r.closed_matrix).reshape(r.closed_matrix_size, r.closed_matrix_size)
        np.testing.assert_allclose(closed, offline.closed_matrix, rtol=0.0, atol=1e-9 * np.max(np.abs(closed)))
        assert r.n_events == sum(1 for j in starts if j - 1 < w)
    final = reports[-1]
    assert final.converged, [(r.wingbeat_index, r.relative_difference) for r in reports[-6:]]
    # near the design: docs/control.md §7, 2000 wingbeats: 0.07 % on the wingbeat plant (6.9 % on the
    # cycle average); this run is 130 wingbeats with fewer disturbances: bound 10 %
    assert max(final.relative_difference) < 0.10, list(final.relative_difference)
    design = np.array(final.design_real_uc) + 1j * np.array(final.design_imag_uc)
    np.testing.assert_array_equal(design, offline.design_eigenvalues_uc)

    # the Foxglove layout's closed-loop plot (tools/foxglove): each path one float of the report
    from support.foxglove import layout, resolve
    for path in (p["value"] for p in layout()["configById"]["Plot!closed_loop"]["paths"]):
        topic, rest = path.split(".", 1)
        assert topic == qualified(TOPIC_CLOSED_LOOP)
        values = resolve(final, "." + rest)
        assert len(values) == 1 and isinstance(values[0], float), (path, values)
    assert len(final.closed_real_uc) == 4           # the four plotted: none left out

    # analyze-bag replays the closed-loop estimator on the bag: every live report, to the bit
    from insect_sim.cli.analyze_bag import analyse_path
    c = analyse_path(bag)[0].closed_loop
    assert (c.verdict, c.matched, c.live_reports, c.law_verified) == ("IDENTICAL", len(reports), len(reports), True)
    assert (c.last_wingbeat, c.converged_offline) == (final.wingbeat_index, final.converged)
    # with another law than the run's (another input weight) it says so
    other = analyse_path(bag, law_values={"input_weight_scale": 10.0})[0].closed_loop
    assert other.verdict == "DIFFERENT" and not other.law_verified and other.max_design_relative_difference > 0.01


def test_estimator_told_another_law_says_so(ros_env, tmp_path):
    """The estimator's law parameters differ from the controller's: one ERROR line, and no report
    is verified or converged (the closed loop of a law the plant did not get means nothing)."""
    from insect_sim.graph.launcher import hover_graph as graph
    bag = tmp_path / "other.mcap"
    wingbeats, script = 40, [{"at_step": 3 * SPW, "values": {"dq_nd": 0.005}}]
    specs = graph("hoverfly", SPW, wingbeats * SPW, script, record=str(bag), controller="paper",
                  step_timeout_s=HANG_GUARD_S)
    specs = [dataclasses.replace(s, argv=s.argv + ros_param("input_weight_scale", 10.0))
             if s.name == "stability_estimator" else s for s in specs]
    lines = []
    result = Launcher(specs, env=ros_env, echo=lines.append, stop_timeout_s=HANG_GUARD_S,
                      stall_timeout_s=HANG_GUARD_S).run(timeout_s=3 * HANG_GUARD_S)
    assert result.exit_code == 0, result.message
    errors = [line for line in lines if line.startswith("[stability_estimator]") and "ERROR" in line]
    assert len(errors) == 1 and "is not the law's" in errors[0], errors
    reports = _messages(bag, qualified(TOPIC_CLOSED_LOOP))
    assert reports and not any(r.law_verified or r.converged for r in reports)
