"""Simulated time in a graph (issue 13 item 5), on the real bus.

- The node that reads the graph's clock (the kinematics node) has ``use_sim_time`` true from the
  parameter file, and its ROS clock is the graph's simulated time: in a graph outside /insect the
  clock is remapped (``/clock:=/hf/clock``), and the node's time source follows the remapped topic,
  not the global /clock (a different time is published there too).
- Its messages are stamped with the simulated time of their step (t_k = k T / N).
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


def test_clock_reader_follows_its_graphs_simulated_time(ros_context):
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rosgraph_msgs.msg import Clock

    from insect_msgs.msg import WingKinematics
    from insect_sim.graph.convert import stamp_from_seconds
    from insect_sim.nodes.kinematics_node import KinematicsNode

    from conftest import wait_until_true

    kinematics = KinematicsNode(context=ros_context, cli_args=[
        "--ros-args", *namespace_ros_args("/hf"), "--params-file", str(CONFIG),
        "-p", f"required_subscribers:=['wing_kinematics={PROBE}']"])
    probe = rclpy.create_node(PROBE, context=ros_context)
    received = []
    probe.create_subscription(WingKinematics, "/hf/wing_kinematics", received.append, LOCKSTEP_QOS)
    graph_clock = probe.create_publisher(Clock, "/hf/clock", LOCKSTEP_QOS)
    global_clock = probe.create_publisher(Clock, "/clock", LOCKSTEP_QOS)
    executor = EventsExecutor(context=ros_context)
    executor.add_node(kinematics)
    executor.add_node(probe)
    try:
        assert kinematics.get_parameter("use_sim_time").value is True
        assert kinematics.get_clock().now().nanoseconds == 0      # no /hf/clock yet
        dt = kinematics.setup.system.dt_s
        step = 5
        t_ns = stamp_from_seconds(step * dt)
        # two readers of /hf/clock in the node (the lock-step and the time source) and none of /clock
        wait_until_true(lambda: graph_clock.get_subscription_count() >= 2, HANG_GUARD_S,
                        "the node's /hf/clock readers", poll=lambda: executor.spin_once(timeout_sec=0.02))
        assert global_clock.get_subscription_count() == 0
        global_clock.publish(Clock(clock=stamp_from_seconds(123.0)))
        graph_clock.publish(Clock(clock=t_ns))
        expected = t_ns.sec * 1_000_000_000 + t_ns.nanosec
        wait_until_true(lambda: kinematics.get_clock().now().nanoseconds == expected and len(received) >= step + 1,
                        HANG_GUARD_S, "the node's clock to follow /hf/clock",
                        poll=lambda: executor.spin_once(timeout_sec=0.02))
    finally:
        executor.shutdown()
        probe.destroy_node()
        kinematics.destroy_node()
    # the messages up to the clock's step (and the lead ahead): stamped t_k of their own step
    for msg in received:
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        want = stamp_from_seconds(msg.step_index * dt)
        assert stamp == want.sec * 1_000_000_000 + want.nanosec, msg.step_index
    assert [m.step_index for m in received] == list(range(len(received)))
