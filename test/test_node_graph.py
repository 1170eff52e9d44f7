"""The node graph on a real Fast DDS bus: real node processes started by the launcher.

- the bus run reproduces the in-process coupled scheme (library functions, same disturbance) to
  1e-12, while bad injection calls are rejected with a reason and change nothing;
- determinism: two recorded runs give identical body-state sequences (and the recorder has every
  one of them);
- a node killed mid-run is reported by the launcher, which stops the others;
- launch, inject through the service, the estimator converges, shut down.
"""

from __future__ import annotations

import math
import threading
import time

import numpy as np

from insect_aero.kinematics import wing_angles
from insect_sim.graph.contract import (LOCKSTEP_QOS, SERVICE_INJECT, TOPIC_CLOCK, TOPIC_IDENTIFIED,
                                     TOPIC_STATE)
from insect_sim.dynamics.stepper import advance, aero_sample, kinematics_time_s
from insect_sim.dynamics.disturbance_requests import DisturbanceLimits, apply_request, parse_request
from insect_sim.graph.launcher import SCRIPT_WEIGHTS, Launcher, hover_graph
from insect_sim.graph.sim_setup import build_setup
from insect_sim.dynamics.orbit import find_periodic_orbit

SPW = 32


class BusProbe:
    """A test-side node: collects body states and identified reports, calls the injection service."""

    def __init__(self, context):
        import rclpy
        from rclpy.experimental import EventsExecutor
        from rosgraph_msgs.msg import Clock

        from insect_msgs.msg import BodyState, StabilityReport
        from insect_msgs.srv import InjectDisturbance
        self.node = rclpy.create_node("test_probe", context=context)
        self.states = {}
        self.reports = []
        self.sim_time_s = 0.0
        self.node.create_subscription(BodyState, TOPIC_STATE, self._on_state, LOCKSTEP_QOS)
        self.node.create_subscription(StabilityReport, TOPIC_IDENTIFIED, self.reports.append, LOCKSTEP_QOS)
        self.node.create_subscription(Clock, TOPIC_CLOCK, self._on_clock, LOCKSTEP_QOS)
        self.client = self.node.create_client(InjectDisturbance, SERVICE_INJECT)
        self._srv_type = InjectDisturbance
        self.executor = EventsExecutor(context=context)
        self.executor.add_node(self.node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    def _on_state(self, msg):
        self.states[msg.step_index] = msg

    def _on_clock(self, msg):
        self.sim_time_s = msg.clock.sec + msg.clock.nanosec * 1e-9

    def inject(self, names, values, at_step=0, timeout_s=10.0):
        request = self._srv_type.Request(names=list(names), values=[float(v) for v in values],
                                         at_step=at_step, description="test")
        future = self.client.call_async(request)
        deadline = time.monotonic() + timeout_s
        while not future.done():
            assert time.monotonic() < deadline, "the injection service did not answer"
            time.sleep(0.01)
        return future.result()

    def close(self):
        self._stop.set()
        self._thread.join(timeout=5)
        self.node.destroy_node()


def _run_launcher(specs, env):
    launcher = Launcher(specs, env=env, echo=lambda line: None)
    box = {}
    thread = threading.Thread(target=lambda: box.setdefault("result", launcher.run(timeout_s=240)), daemon=True)
    thread.start()
    return launcher, thread, box


def _wait(predicate, timeout_s, what):
    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.02)


def _in_process_reference(steps, script):
    """The same run in-process: the library calls of the three nodes, same disturbances."""
    setup = build_setup("hoverfly", SPW, "midpoint")
    system = setup.system
    orbit = find_periodic_orbit(system, scheme="coupled", load_mode="midpoint")
    limits = DisturbanceLimits()
    due = {e["at_step"]: parse_request(list(e["values"]), list(e["values"].values()), limits, system,
                                       e["at_step"] * system.dt_s) for e in script}
    y = np.array(orbit.samples[0], dtype=float)
    out = []
    dt = system.dt_s
    for k in range(steps + 1):
        if k in due:
            y = apply_request(system, y, k * dt, due[k], orbit.samples[k % SPW])
        out.append(y.copy())
        if k == steps:
            break
        angles = wing_angles(system.kinematics, kinematics_time_s(system, k, "midpoint"))
        y = advance(system, y, aero_sample(system, angles, y, breakdown=False), k * dt, dt)
    return np.array(out)


def test_bus_reproduces_in_process_run_and_rejects_bad_calls(ros_env, ros_context):
    steps = 50 * SPW     # the unstable mode grows ~6 % a wingbeat: stay in the linear range
    script = [{"at_step": 2 * SPW, "values": {"du_nd": 0.004, "dtheta_rad": 0.003}}]
    specs = hover_graph("hoverfly", SPW, steps, script, estimator=False, extra_state_subscribers=1)
    probe = BusProbe(ros_context)
    launcher, thread, box = _run_launcher(specs, ros_env)
    try:
        assert probe.client.wait_for_service(timeout_sec=60.0)
        bad = [
            (["du_nd"], [math.nan], "must be finite"),
            (["dw_nd"], [math.inf], "must be finite"),
            (["du_nd"], [0.9], "exceeds the linear-range limit"),
            (["impulse_z_n_s"], [1.0], "out of range"),
            (["impulse_z_n_s"], [5e-5], "exceeds the linear-range limit"),
            (["wind"], [0.01], "unknown"),
            (["du_nd", "dw_nd"], [0.01], "2 names but 1 values"),
            (["du_nd", "du_nd"], [0.01, 0.01], "twice"),
            ([], [], "empty request"),
        ]
        for names, values, reason in bad:
            response = probe.inject(names, values)
            assert not response.accepted and reason in response.message, (names, response.message)
        _wait(lambda: len(probe.states) > 10, 60, "the graph to step")
        past = probe.inject(["du_nd"], [0.001], at_step=1)
        assert not past.accepted and "not in the future" in past.message
        thread.join(timeout=240)
        result = box["result"]
        assert result.exit_code == 0, result.message
        # the last states were acknowledged by the probe's reader before the dynamics node left
        _wait(lambda: len(probe.states) >= steps + 1, 30, "the probe to take every state")
    finally:
        probe.close()
        if thread.is_alive():
            launcher.stop()
    assert sorted(probe.states) == list(range(steps + 1)), "a body state was dropped"
    bus = np.array([[m.u_m_s, m.w_m_s, m.q_rad_s, m.theta_rad, m.x_m, m.z_m]
                    for _, m in sorted(probe.states.items())])
    ref = _in_process_reference(steps, script)
    scale = np.max(np.abs(ref), axis=0)
    # identical arithmetic on identical floats: the only room is none; 1e-12 is the bound
    assert np.max(np.abs(bus - ref) / scale) < 1e-12


def _bag_states(path):
    from mcap_ros2.reader import read_ros2_messages
    return [(m.ros_msg.step_index, m.ros_msg.u_m_s, m.ros_msg.w_m_s, m.ros_msg.q_rad_s, m.ros_msg.theta_rad,
             m.ros_msg.x_m, m.ros_msg.z_m, m.log_time_ns)
            for m in read_ros2_messages(str(path), topics=[TOPIC_STATE])]


def test_two_recorded_runs_are_identical(ros_env, tmp_path):
    steps = 10 * SPW
    script = [{"at_step": SPW, "values": {"dw_nd": 0.005}},
              {"at_step": 5 * SPW + 7, "values": {"impulse_m_n_m_s": 1e-12}}]
    runs = []
    for i in range(2):
        path = tmp_path / f"run{i}.mcap"
        specs = hover_graph("hoverfly", SPW, steps, script, record=str(path), estimator=False)
        # each run in its own domain: nothing of the first run's graph can reach the second
        env = {**ros_env, "ROS_DOMAIN_ID": str((int(ros_env["ROS_DOMAIN_ID"]) + 100 * i) % 230)}
        result = Launcher(specs, env=env, echo=lambda line: None).run(timeout_s=120)
        assert result.exit_code == 0, result.message
        runs.append(_bag_states(path))
    # the recorder got every body state of the lock-step run, in order
    assert [r[0] for r in runs[0]] == list(range(steps + 1))
    assert runs[0] == runs[1]


def test_a_killed_node_is_reported_and_the_rest_stopped(ros_env, ros_context):
    specs = hover_graph("hoverfly", SPW, 10**6, [], estimator=False, extra_state_subscribers=1)
    probe = BusProbe(ros_context)
    launcher, thread, box = _run_launcher(specs, ros_env)
    try:
        _wait(lambda: len(probe.states) > 3 * SPW, 90, "the graph to step")
        aero = next(c for c in launcher.children if c.spec.name == "aero")
        aero.process.kill()
        thread.join(timeout=60)
        result = box["result"]
    finally:
        probe.close()
        if thread.is_alive():
            launcher.stop()
    assert result.exit_code == 1
    assert "node 'aero' died (killed by SIGKILL)" in result.message
    assert all(code is not None for code in result.exit_codes.values()), result.exit_codes


def test_launch_inject_converge_shut_down(ros_env, ros_context):
    from insect_aero.insects import load_insect
    from insect_aero.nondim import reference_scales
    from insect_stability.derivatives import compute_derivatives
    from insect_stability.identification import match_eigenvalues
    from insect_stability.linear_model import system_matrix
    from insect_stability.trim import solve_trim

    spw, segment = 64, 40
    steps = 400 * spw                      # an upper bound: the test stops the run once converged
    specs = hover_graph("hoverfly", spw, steps, [], estimator=True, extra_state_subscribers=1)
    probe = BusProbe(ros_context)
    launcher, thread, box = _run_launcher(specs, ros_env)
    try:
        assert probe.client.wait_for_service(timeout_sec=60.0)
        first = (max(probe.states, default=0) // spw + 3) * spw
        for i, (name, weight) in enumerate(SCRIPT_WEIGHTS.items()):
            response = probe.inject(["reset_to_trim", name], [1, 0.005 * weight], at_step=first + i * segment * spw)
            assert response.accepted, response.message
            assert response.effective_step == first + i * segment * spw
        _wait(lambda: probe.reports and probe.reports[-1].converged, 240, "a converged estimate")
        launcher.request_stop()              # shut down: SIGINT to every node
        thread.join(timeout=60)
        result = box["result"]
    finally:
        probe.close()
        if thread.is_alive():
            launcher.stop()
    final = next(r for r in probe.reports if r.converged)     # the first estimate called converged
    assert final.fit_quality > 0.99
    insect = load_insect("hoverfly")
    scales = reference_scales(insect)
    a = system_matrix(compute_derivatives(insect, solve_trim(insect)).derivatives, scales)
    expected = np.linalg.eigvals(a)
    identified = np.array([complex(m.real_uc, m.imag_uc) for m in final.modes] +
                          [complex(m.real_uc, -m.imag_uc) for m in final.modes if m.imag_uc != 0])
    _, rel = match_eigenvalues(expected, identified)
    assert np.max(rel) < 0.05, (expected, identified)
    # every node shut down cleanly on the launcher's SIGINT
    assert result.exit_code == 128 + 2 and all(code == 0 for code in result.exit_codes.values()), result
