"""The flight controller on a real Fast DDS bus (issue 12 items 4 and 6): real node processes
started by the launcher with ``controller="paper"``, recorded.

- two runs (each in its own domain, at the same time) are identical message for message on the
  body state and the control topic (determinism), and the bag holds every control message;
- the bus run equals the in-process closed loop (insect_sim.dynamics.closed_loop, the same law
  on the same design plant built the node's way, kinematics and loads) to 1e-12, and the controls
  sent equal the in-process ones exactly; also with ``inflow uniform``, ``inflow local`` and
  ``aero paper_derivatives`` (one run each);
- a bad control parameter is refused by the node with one ERROR line (test/test_bad_inputs.py has
  the rows for every parameter; here the launcher's view: the graph does not start).

Every wait ends on an event; the timeouts are hang guards only.
"""

from __future__ import annotations

import dataclasses
import threading

import numpy as np
import pytest

from insect_sim.graph.contract import TOPIC_CONTROL, TOPIC_STATE, TOPIC_TF, qualified
from insect_sim.graph.launcher import Launcher, hover_graph, ros_param

SPW = 32
WINGBEATS = 16
HANG_GUARD_S = 600.0
SCRIPT = [{"at_step": 2 * SPW, "values": {"du_nd": 0.004, "dtheta_rad": 0.003}},
          {"at_step": 7 * SPW + 5, "values": {"dq_nd": 0.003}}]


def _graph(**kwargs):
    specs = hover_graph("hoverfly", SPW, WINGBEATS * SPW, SCRIPT, estimator=False, step_timeout_s=HANG_GUARD_S,
                        **kwargs)
    guards = (*ros_param("startup_timeout_s", HANG_GUARD_S), *ros_param("shutdown_ack_timeout_s", HANG_GUARD_S))
    return [dataclasses.replace(s, argv=s.argv + guards) if s.name == "dynamics" else s for s in specs]


def _messages(path, topic):
    from mcap_ros2.reader import read_ros2_messages
    return [m.ros_msg for m in read_ros2_messages(str(path), topics=[topic])]


def _payloads(path, topic):
    from insect_sim.recording.bag_io import open_bag
    return [m.data for m in open_bag(path).messages({topic})]


def _in_process(inflow="none", aero="blade_element"):
    """The graph's run in-process; the law on the node's default plant (the wingbeat plant of
    this load model, control_law.DEFAULT_PLANT), built by the node's function."""
    from insect_sim.dynamics.closed_loop import run_closed_loop
    from insect_sim.dynamics.disturbance_requests import DisturbanceLimits, parse_request
    from insect_sim.dynamics.orbit import find_periodic_orbit
    from insect_sim.graph.control_parameters import ControlLawValues, build_control_law
    from insect_sim.graph.sim_setup import build_setup
    system = build_setup("hoverfly", SPW, "midpoint", inflow, aero).system
    orbit = find_periodic_orbit(system, scheme="coupled", load_mode="midpoint")
    due = {e["at_step"]: [parse_request(list(e["values"]), list(e["values"].values()), DisturbanceLimits(), system,
                                        e["at_step"] * system.dt_s)] for e in SCRIPT}
    law = build_control_law(ControlLawValues("hoverfly", SPW, inflow, aero, load_mode="midpoint")).law
    assert law.plant == "wingbeat"
    return run_closed_loop(system, orbit, law, WINGBEATS * SPW, "midpoint", due)


def _assert_bus_equals_in_process(path, ref):
    states = _messages(path, qualified(TOPIC_STATE))
    controls = _messages(path, qualified(TOPIC_CONTROL))
    assert [m.step_index for m in states] == list(range(WINGBEATS * SPW + 1))
    bus = np.array([[m.u_m_s, m.w_m_s, m.q_rad_s, m.theta_rad, m.x_m, m.z_m] for m in states])
    scale = np.max(np.abs(ref.states), axis=0)
    assert np.max(np.abs(bus - ref.states) / scale) < 1e-12
    # the controls sent: the same law on the same floats
    sent = np.array([[m.stroke_amplitude_rad, m.mean_stroke_rad, m.alpha_equal_rad, m.alpha_differential_rad]
                     for m in controls])
    np.testing.assert_array_equal(sent[:len(ref.outputs)], ref.controls())
    assert np.max(np.abs(sent[:, 1])) > 1e-4          # the controller did act (dphibar, rad)
    return controls


def test_controlled_graph_is_deterministic_and_equals_the_in_process_closed_loop(ros_env, ros_domains, tmp_path):
    paths = [tmp_path / f"run{i}.mcap" for i in range(2)]
    results = {}

    domains = [ros_domains() for _ in paths]

    def run(i):
        env = {**ros_env, "ROS_DOMAIN_ID": str(domains[i])}
        launcher = Launcher(_graph(record=str(paths[i]), controller="paper"), env=env, echo=lambda line: None,
                            stop_timeout_s=HANG_GUARD_S, stall_timeout_s=HANG_GUARD_S)
        results[i] = launcher.run(timeout_s=3 * HANG_GUARD_S)

    threads = [threading.Thread(target=run, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for i in range(2):
        assert results[i].exit_code == 0, results[i].message
    # determinism: the same bytes on the lock-step topic and the control topic
    for topic in (qualified(TOPIC_STATE), qualified(TOPIC_CONTROL)):
        first, second = (_payloads(p, topic) for p in paths)
        assert first == second, topic
    states = _messages(paths[0], qualified(TOPIC_STATE))
    controls = _messages(paths[0], qualified(TOPIC_CONTROL))
    assert [m.step_index for m in states] == list(range(WINGBEATS * SPW + 1))
    # the zero control of wingbeat 0, then one per wingbeat from the state at its start
    assert [m.wingbeat_index for m in controls] == list(range(WINGBEATS + 2))
    assert not controls[0].measured and all(m.measured for m in controls[1:])
    assert [m.measured_wingbeat_index for m in controls[1:]] == list(range(WINGBEATS + 1))

    ref = _in_process()
    _assert_bus_equals_in_process(paths[0], ref)
    assert all(m.design == "paper" and m.saturated_wingbeats == 0 for m in controls)
    _assert_wing_frames_follow_the_controls(paths[0], ref)


def _assert_wing_frames_follow_the_controls(path, ref):
    """/tf's wing frames (every 4th step, the dynamics node's default) are those of the applied
    controls (graph.frames.ControlledWingFlap fed with the in-process run's outputs), and differ
    from the trim's once the controller acts."""
    from insect_sim.graph.frames import ControlledWingFlap, WingFlapCache
    from insect_sim.graph.sim_setup import build_setup
    system = build_setup("hoverfly", SPW, "midpoint").system
    applied, trim = ControlledWingFlap(system), WingFlapCache(system)
    tf = _messages(path, TOPIC_TF)
    dt = system.dt_s
    steps = [round((m.transforms[0].header.stamp.sec + m.transforms[0].header.stamp.nanosec * 1e-9) / dt) for m in tf]
    assert steps == list(range(0, WINGBEATS * SPW + 1, 4))
    outputs = sorted(ref.outputs, key=lambda o: o.wingbeat_index)
    moved = 0.0
    for k, m in zip(steps, tf):
        for o in outputs:
            if o.wingbeat_index <= k // SPW + 1:
                applied.add(o.wingbeat_index, o.control)
        want = applied.quaternions(k)
        wings = {t.child_frame_id.removesuffix("_wing"): t.transform.rotation for t in m.transforms[1:]}
        assert set(wings) == set(want)
        for side, q in want.items():
            r = wings[side]
            assert (r.x, r.y, r.z, r.w) == q, (k, side)
            moved = max(moved, float(np.max(np.abs(np.array(q) - np.array(trim.quaternions(k)[side])))))
    assert moved > 1e-4, moved


@pytest.mark.parametrize("inflow, aero", [("uniform", "blade_element"), ("local", "blade_element"),
                                         ("none", "paper_derivatives")])
def test_controlled_graph_equals_in_process_for_the_other_load_models(ros_env, ros_domains, tmp_path, inflow, aero):
    """The controller's plant and the graph's loads from the same load model (one run each)."""
    path = tmp_path / "run.mcap"
    env = {**ros_env, "ROS_DOMAIN_ID": str(ros_domains())}
    result = Launcher(_graph(record=str(path), controller="paper", inflow=inflow, aero=aero), env=env,
                      echo=lambda line: None, stop_timeout_s=HANG_GUARD_S,
                      stall_timeout_s=HANG_GUARD_S).run(timeout_s=3 * HANG_GUARD_S)
    assert result.exit_code == 0, result.message
    _assert_bus_equals_in_process(path, _in_process(inflow, aero))


def test_controller_off_changes_nothing_in_the_graph():
    """Off: the same processes and parameters as a graph built without the controller options."""
    assert hover_graph("hoverfly", SPW, 100, SCRIPT) == hover_graph("hoverfly", SPW, 100, SCRIPT, controller="off")
    on = hover_graph("hoverfly", SPW, 100, SCRIPT, controller="lqr", controller_options={"delay_wingbeats": 2})
    names = [s.name for s in on]
    assert "flight_controller" in names
    ctl = next(s for s in on if s.name == "flight_controller").argv
    assert "design:='lqr'" in " ".join(ctl) and "delay_wingbeats:=2" in " ".join(ctl)


def test_bad_controller_parameter_stops_the_graph_with_one_error(ros_env):
    specs = [dataclasses.replace(s, argv=s.argv + ros_param("input_limit_deg", 45.0))
             if s.name == "flight_controller" else s for s in _graph(controller="paper")]
    lines = []
    result = Launcher(specs, env=ros_env, echo=lines.append, stop_timeout_s=HANG_GUARD_S,
                      stall_timeout_s=HANG_GUARD_S).run(timeout_s=3 * HANG_GUARD_S)
    assert result.exit_code == 1 and "node 'flight_controller' died (exit code 2)" in result.message
    errors = [line for line in lines if line.startswith("[flight_controller]") and "ERROR" in line]
    assert len(errors) == 1 and "parameter input_limit_deg" in errors[0], errors
