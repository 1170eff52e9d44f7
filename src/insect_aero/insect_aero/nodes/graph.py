"""Names, QoS and small helpers shared by every node of the hover graph.

This module sits in the lowest package so that all nodes (insect_aero, insect_stability,
insect_sim) share one definition of the graph's interface; docs/node_graph.md documents it.
"""

from __future__ import annotations

import time

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

NAMESPACE = "/insect"
TOPIC_CLOCK = "/clock"
TOPIC_KINEMATICS = f"{NAMESPACE}/wing_kinematics"
TOPIC_LOADS = f"{NAMESPACE}/aero_loads"
TOPIC_STATE = f"{NAMESPACE}/body_state"
TOPIC_EVENTS = f"{NAMESPACE}/disturbance_events"
TOPIC_ODOM = f"{NAMESPACE}/odom"
TOPIC_WRENCH = f"{NAMESPACE}/aero_wrench"
TOPIC_JOINTS = f"{NAMESPACE}/wing_joints"
TOPIC_TF = "/tf"
TOPIC_IDENTIFIED = f"{NAMESPACE}/stability/identified"
TOPIC_DERIVATIVE_MODES = f"{NAMESPACE}/stability/derivatives"
SERVICE_INJECT = f"{NAMESPACE}/inject_disturbance"
SERVICE_RESET = f"{NAMESPACE}/reset_to_trim"

#: insect_msgs/WingState field -> insect_aero.kinematics.WingAngles attribute
WING_STATE_FIELDS = (("stroke_rad", "stroke"), ("stroke_rate_rad_s", "stroke_rate"),
                     ("stroke_accel_rad_s2", "stroke_accel"), ("pitch_rad", "pitch"),
                     ("pitch_rate_rad_s", "pitch_rate"), ("pitch_accel_rad_s2", "pitch_accel"),
                     ("deviation_rad", "deviation"), ("deviation_rate_rad_s", "deviation_rate"),
                     ("deviation_accel_rad_s2", "deviation_accel"),
                     ("angle_of_attack_rad", "angle_of_attack"))

#: Lock-step traffic: reliable, keep-all (a reliable keep-last writer may overwrite samples a
#: slow reader - e.g. the recorder - has not acknowledged; keep-all makes the writer wait).
LOCKSTEP_QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
#: Services of the graph (both sides: the server and every client). rclpy's default service QoS
#: keeps the last 10 requests and responses: a burst of calls overwrites requests before the
#: server takes them and responses before the client does (measured: 10-23 of 200 answered).
#: Keep-all makes both the request and the response writer wait instead.
SERVICE_QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
#: Reports that a late subscriber should still get (the latest derivative-based modes).
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)


def parse_endpoint_list(entries, what: str) -> dict[str, tuple[str, ...]]:
    """``["TOPIC=NODE", ...]`` (a string-array parameter) -> {topic: (node names)}."""
    out: dict[str, list[str]] = {}
    for entry in entries:
        topic, sep, node = str(entry).partition("=")
        if not sep or not topic.startswith("/") or not node:
            raise ValueError(f"{what}: {entry!r} is not TOPIC=NODE (e.g. /clock=wing_kinematics)")
        out.setdefault(topic, []).append(node)
    return {k: tuple(v) for k, v in out.items()}


def unmatched_endpoints(node, topic: str, entity, required_nodes, side: str) -> str | None:
    """Why ``entity`` (our publisher when ``side`` is "subscribers", our subscription when it is
    "publishers") is not yet matched with the named nodes' endpoints on ``topic``; None when it is.

    Counting matches is not enough: any other node on the domain (a second recorder, a
    ``ros2 topic echo``) adds one. So: every named node must have an endpoint on the topic in the
    ROS graph, and our entity must be matched with every discovered endpoint that it can match
    (compatible QoS) - then the named ones are among the matched.
    """
    from rclpy.qos import QoSCompatibility, qos_check_compatible

    if side == "subscribers":
        infos = node.get_subscriptions_info_by_topic(topic)
        matched = entity.get_subscription_count()
        compatible = [i for i in infos
                      if qos_check_compatible(entity.qos_profile, i.qos_profile)[0] != QoSCompatibility.ERROR]
    else:
        infos = node.get_publishers_info_by_topic(topic)
        matched = entity.get_publisher_count()
        compatible = [i for i in infos
                      if qos_check_compatible(i.qos_profile, entity.qos_profile)[0] != QoSCompatibility.ERROR]
    present = {i.node_name for i in infos}
    missing = [n for n in required_nodes if n not in present]
    if missing:
        return f"{side} of {topic}: no endpoint of {', '.join(missing)} yet"
    if matched < len(compatible):
        return f"{side} of {topic}: {matched} of {len(compatible)} discovered endpoints matched"
    return None


def declare_required_subscribers(node, default) -> dict[str, tuple[str, ...]]:
    """The ``required_subscribers`` parameter (string array ``TOPIC=NODE``) of a node."""
    from rcl_interfaces.msg import ParameterDescriptor
    value = node.declare_parameter("required_subscribers", list(default), ParameterDescriptor(
        description="TOPIC=NODE: nodes whose subscriptions must be matched before the first publish",
        read_only=True)).value
    return parse_endpoint_list(value, "required_subscribers")


def wait_for_named_subscribers(node, publishers: dict, required: dict, timeout_s: float) -> list[str]:
    """Wait (sleeping; the graph is discovered by the middleware's own threads) until each
    publisher in ``publishers`` ({topic: publisher}) is matched with the ``required`` nodes'
    subscriptions ({topic: names}); what is still missing after ``timeout_s`` (empty: all)."""
    deadline = time.monotonic() + timeout_s
    while True:
        missing = [why for topic, names in required.items()
                   if (why := (unmatched_endpoints(node, topic, publishers[topic], names, "subscribers")
                               if topic in publishers else f"{topic} is not published by this node"))]
        if not missing or time.monotonic() > deadline:
            return missing
        time.sleep(0.02)


def wait_for_subscribers(node, publishers_and_counts, timeout_s: float, executor=None) -> bool:
    """Spin until each publisher has at least its count of matched subscriptions."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if all(pub.get_subscription_count() >= n for pub, n in publishers_and_counts):
            return True
        if executor is not None:
            executor.spin_once(timeout_sec=0.05)
        else:
            time.sleep(0.05)
    return False


class StopFlag:
    """SIGINT/SIGTERM set a flag instead of raising, so a node can finish its work cleanly.

    Use with ``rclpy.init(signal_handler_options=SignalHandlerOptions.NO)``: rclpy's own handler
    does not stop ``EventsExecutor.spin()`` here (it keeps spinning at full CPU), so every node
    spins with ``spin_once`` in :func:`spin_until` instead.
    """

    def __init__(self) -> None:
        self.signal: int | None = None

    def install(self) -> "StopFlag":
        import signal

        def handler(signum, _frame):
            self.signal = signum

        signal.signal(signal.SIGINT, handler)
        signal.signal(signal.SIGTERM, handler)
        return self

    def __bool__(self) -> bool:
        return self.signal is not None


def spin_until(executor, stop: StopFlag, done=lambda: False, poll_s: float = 0.05) -> None:
    """Spin ``executor`` until a stop signal or ``done()``."""
    while not stop and not done():
        executor.spin_once(timeout_sec=poll_s)


def run_nodes(make_nodes, args=None, done=None) -> int:
    """The ``main()`` of a node process: init rclpy with our signal handling, build the nodes,
    spin them on one EventsExecutor until SIGINT/SIGTERM or ``done(nodes)``; call each node's
    ``on_shutdown(signalled=...)`` if it has one; return the exit code (``exit_code`` of the
    first node that has one, else 0)."""
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.experimental import EventsExecutor
    from rclpy.signals import SignalHandlerOptions

    stop = StopFlag().install()
    code = 0
    with rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO):
        nodes = list(make_nodes())
        executor = EventsExecutor()
        for node in nodes:
            executor.add_node(node)
        try:
            spin_until(executor, stop, (lambda: done(nodes)) if done else (lambda: False))
        except ExternalShutdownException:
            pass
        for node in nodes:
            code = code or int(getattr(node, "exit_code", 0) or 0)
            finish = getattr(node, "on_shutdown", None)
            if finish is not None:
                finish(signalled=bool(stop))
        # destroy explicitly so the endpoints leave the graph now, not at a lease timeout
        for node in nodes:
            executor.remove_node(node)
            node.destroy_node()
    return code
