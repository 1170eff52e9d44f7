"""The frame tree on the real bus: a subscriber with the standard tf2_msgs/msg/TFMessage type on
/tf and /tf_static (the QoS tf2_ros listeners use) receives odom -> base_link -> <side>_wing_root
-> <side>_wing from the running graph, every n-th step; the type has the standard hash.

The run ends on its own after a fixed number of steps; the deadlines are hang guards only.
"""
from __future__ import annotations

import dataclasses
import threading
import time

from insect_sim.graph.contract import TOPIC_TF, TOPIC_TF_STATIC
from insect_sim.graph.frames import FRAME_BASE, FRAME_ODOM, WING_SIDES, wing_frame, wing_root_frame
from insect_sim.graph.launcher import Launcher, hover_graph, ros_param

SPW = 32
STEPS = 4 * SPW
EVERY = 4                      # standard_topics_every_n_steps (both nodes' default)
HANG_GUARD_S = 600.0
PROBE = "tf_probe"
#: the RIHS01 hash of tf2_msgs/msg/TFMessage of a ROS 2 Jazzy/Kilted install, as `ros2 topic info
#: --verbose /tf` reports it there (the same definition gives the same hash)
STANDARD_TFMESSAGE_HASH = "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087"


def _specs():
    """The graph, with the probe's /tf reader among the named subscribers that the dynamics node
    waits for (so it gets every message from the first step)."""
    specs = hover_graph("hoverfly", SPW, STEPS, estimator=False, step_timeout_s=HANG_GUARD_S)
    out = []
    for s in specs:
        extra = ()
        if s.name == "dynamics":
            extra = (*ros_param("required_subscribers", ["/insect/body_state=aero", "/insect/stroboscopic_state=wing_kinematics",
                                                         f"{TOPIC_TF}={PROBE}"]),
                     *ros_param("startup_timeout_s", HANG_GUARD_S),
                     *ros_param("shutdown_ack_timeout_s", HANG_GUARD_S))
        out.append(dataclasses.replace(s, argv=s.argv + extra))
    return out


def test_tf_tree_on_the_bus(ros_env, ros_context):
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    from tf2_msgs.msg import TFMessage

    node = rclpy.create_node(PROBE, context=ros_context)
    dynamic, static = [], []
    # tf2_ros's listener QoS: /tf reliable volatile depth 100, /tf_static reliable transient local
    node.create_subscription(TFMessage, TOPIC_TF, dynamic.append,
                             QoSProfile(depth=100, history=HistoryPolicy.KEEP_LAST,
                                        reliability=ReliabilityPolicy.RELIABLE))
    node.create_subscription(TFMessage, TOPIC_TF_STATIC, static.append,
                             QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                                        reliability=ReliabilityPolicy.RELIABLE,
                                        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    executor = EventsExecutor(context=ros_context)
    executor.add_node(node)
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)
    spinner = threading.Thread(target=spin, daemon=True)
    spinner.start()
    launcher = Launcher(_specs(), env=ros_env, echo=lambda line: None, stop_timeout_s=HANG_GUARD_S)
    try:
        # the run ends by itself after STEPS; the timeout is a hang guard
        result = launcher.run(timeout_s=3 * HANG_GUARD_S)
        assert result.exit_code == 0, result.message
        expected = STEPS // EVERY + 1       # the body and both wings in one message, each n-th step
        deadline = time.monotonic() + HANG_GUARD_S
        while len(dynamic) < expected and time.monotonic() < deadline:
            time.sleep(0.02)
    finally:
        stop.set()
        spinner.join(timeout=5)
        executor.shutdown()
        node.destroy_node()

    # /tf_static: both hinges, fixed, from base_link
    assert len(static) == 1
    hinges = {t.child_frame_id: t for t in static[0].transforms}
    assert set(hinges) == {wing_root_frame(s) for s in WING_SIDES}
    assert all(t.header.frame_id == FRAME_BASE for t in hinges.values())
    assert hinges["right_wing_root"].transform.translation.z > 0      # the hinge is above the CoM

    # /tf: each n-th step, the body and both wings in one message, stamped in simulated time
    assert len(dynamic) == expected
    assert all(len(msg.transforms) == 3 for msg in dynamic)
    parent_of, stamps = {}, {}
    for msg in dynamic:
        for t in msg.transforms:
            parent_of.setdefault(t.child_frame_id, set()).add(t.header.frame_id)
            stamps.setdefault(t.child_frame_id, []).append(t.header.stamp.sec * 10**9 + t.header.stamp.nanosec)
    assert parent_of == {FRAME_BASE: {FRAME_ODOM}, **{wing_frame(s): {wing_root_frame(s)} for s in WING_SIDES}}
    assert len(stamps[FRAME_BASE]) == len(stamps["right_wing"]) == STEPS // EVERY + 1
    dt_ns = [b - a for a, b in zip(stamps[FRAME_BASE], stamps[FRAME_BASE][1:])]
    assert stamps["right_wing"] == stamps["left_wing"] == stamps[FRAME_BASE] and len(set(dt_ns)) <= 2
    # the complete tree: every frame reaches odom
    parent = {child: next(iter(p)) for child, p in parent_of.items()}
    parent.update({child: t.header.frame_id for child, t in hinges.items()})
    for frame in [wing_frame(s) for s in WING_SIDES]:
        chain = [frame]
        while chain[-1] in parent:
            chain.append(parent[chain[-1]])
        assert chain[-1] == FRAME_ODOM, chain


def test_tf_publishers_have_the_standard_type_and_hash(ros_env, ros_context):
    """The published type is the standard one, by name and by hash (what a subscriber of a full
    ROS 2 install matches against)."""
    import rclpy
    from tf2_msgs.msg import TFMessage
    from insect_sim.graph.contract import LATCHED_QOS

    node = rclpy.create_node("tf_type_probe", context=ros_context)
    try:
        publisher = node.create_publisher(TFMessage, TOPIC_TF_STATIC, LATCHED_QOS)
        infos = node.get_publishers_info_by_topic(TOPIC_TF_STATIC)
        mine = [i for i in infos if i.node_name == "tf_type_probe"]
        assert len(mine) == 1
        assert mine[0].topic_type == "tf2_msgs/msg/TFMessage"
        assert str(mine[0].topic_type_hash) == STANDARD_TFMESSAGE_HASH
        node.destroy_publisher(publisher)
    finally:
        node.destroy_node()
