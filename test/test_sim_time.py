"""Simulated time in a graph (issue 13 item 5), on the real bus.

- No node of the graph reads the per-step ``/clock`` (a reader wakes its process every step):
  the kinematics node is paced by the stroboscopic state (once per wingbeat), so with the
  parameter file it has ``use_sim_time`` false and no clock reader, and its messages are stamped
  with the simulated time of their step (t_k = k T / N).
- A node started with ``use_sim_time:=true`` follows its graph's clock: outside /insect the clock
  is remapped (``/clock:=/hf/clock``) and the node's time source follows the remapped topic, not
  the global /clock (a different time is published there too).
- Log stamps are not simulated time: rcutils stamps every log line (console and /rosout) with
  the system time (ros2/rcutils#432, #487), so the nodes' log lines that concern a step name it.

Every wait ends on an event; the deadline is a hang guard.
"""
from __future__ import annotations

from pathlib import Path

from insect_sim.graph.contract import LOCKSTEP_QOS, namespace_ros_args

CONFIG = Path(__file__).resolve().parents[1] / "src" / "insect_sim" / "config" / "hover.yaml"
HANG_GUARD_S = 600.0
PROBE = "sim_time_probe"


def _graph(ros_context, *extra):
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rosgraph_msgs.msg import Clock

    from insect_msgs.msg import BodyState, WingKinematics
    from insect_sim.nodes.kinematics_node import KinematicsNode

    kinematics = KinematicsNode(context=ros_context, cli_args=[
        "--ros-args", *namespace_ros_args("/hf"), "--params-file", str(CONFIG),
        "-p", f"required_subscribers:=['wing_kinematics={PROBE}']", *extra])
    probe = rclpy.create_node(PROBE, context=ros_context)
    received = []
    probe.create_subscription(WingKinematics, "/hf/wing_kinematics", received.append, LOCKSTEP_QOS)
    pubs = {"graph_clock": probe.create_publisher(Clock, "/hf/clock", LOCKSTEP_QOS),
            "global_clock": probe.create_publisher(Clock, "/clock", LOCKSTEP_QOS),
            "strobe": probe.create_publisher(BodyState, "/hf/stroboscopic_state", LOCKSTEP_QOS)}
    executor = EventsExecutor(context=ros_context)
    executor.add_node(kinematics)
    executor.add_node(probe)
    return kinematics, probe, executor, pubs, received


def _close(kinematics, probe, executor) -> None:
    executor.shutdown()
    probe.destroy_node()
    kinematics.destroy_node()


def test_kinematics_reads_no_clock_and_stamps_simulated_time(ros_context):
    from insect_msgs.msg import BodyState
    from insect_sim.graph.convert import stamp_from_seconds

    from conftest import wait_until_true

    kinematics, probe, executor, pubs, received = _graph(ros_context)
    spin = lambda: executor.spin_once(timeout_sec=0.02)  # noqa: E731
    try:
        assert kinematics.get_parameter("use_sim_time").value is False
        n = kinematics.setup.system.steps_per_wingbeat
        dt = kinematics.setup.system.dt_s
        # its reader of the stroboscopic state, and none of either clock
        wait_until_true(lambda: pubs["strobe"].get_subscription_count() >= 1, HANG_GUARD_S,
                        "the node's stroboscopic-state reader", poll=spin)
        assert pubs["graph_clock"].get_subscription_count() == 0
        assert pubs["global_clock"].get_subscription_count() == 0
        state = BodyState(step_index=0)
        pubs["strobe"].publish(state)
        lead = kinematics.get_parameter("lead_wingbeats").value
        # the state of wingbeat 0 releases wingbeats 0 .. lead, in one burst
        wait_until_true(lambda: len(received) >= (1 + lead) * n, HANG_GUARD_S,
                        "the kinematics of wingbeats 0 .. lead", poll=spin)
        for _ in range(20):
            spin()
    finally:
        _close(kinematics, probe, executor)
    assert [m.step_index for m in received] == list(range((1 + lead) * n))     # no more, in order
    for msg in received:
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        want = stamp_from_seconds(msg.step_index * dt)
        assert stamp == want.sec * 1_000_000_000 + want.nanosec, msg.step_index


def test_sim_time_node_follows_its_graphs_clock(ros_context):
    from rosgraph_msgs.msg import Clock

    from insect_sim.graph.convert import stamp_from_seconds

    from conftest import wait_until_true

    kinematics, probe, executor, pubs, _received = _graph(ros_context, "-p", "use_sim_time:=true")
    spin = lambda: executor.spin_once(timeout_sec=0.02)  # noqa: E731
    try:
        assert kinematics.get_parameter("use_sim_time").value is True
        assert kinematics.get_clock().now().nanoseconds == 0      # no /hf/clock yet
        t_ns = stamp_from_seconds(5 * kinematics.setup.system.dt_s)
        # the time source's reader of /hf/clock, and none of /clock
        wait_until_true(lambda: pubs["graph_clock"].get_subscription_count() >= 1, HANG_GUARD_S,
                        "the node's /hf/clock reader", poll=spin)
        assert pubs["global_clock"].get_subscription_count() == 0
        pubs["global_clock"].publish(Clock(clock=stamp_from_seconds(123.0)))
        pubs["graph_clock"].publish(Clock(clock=t_ns))
        expected = t_ns.sec * 1_000_000_000 + t_ns.nanosec
        wait_until_true(lambda: kinematics.get_clock().now().nanoseconds == expected, HANG_GUARD_S,
                        "the node's clock to follow /hf/clock", poll=spin)
    finally:
        _close(kinematics, probe, executor)
