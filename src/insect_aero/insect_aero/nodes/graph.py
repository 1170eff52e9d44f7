"""Names, QoS and small helpers shared by every node of the hover graph.

This module sits in the lowest package so that all nodes (insect_aero, insect_stability,
insect_sim) share one definition of the graph's interface; docs/node_graph.md documents it.
"""

from __future__ import annotations

import sys
import time
from contextlib import contextmanager
from pathlib import Path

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
#: Reports that a late subscriber should still get (the latest derivative-based modes).
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)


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


class ParameterError(ValueError):
    """A node parameter with a bad value; the message is ``parameter <name>: <reason>``."""


@contextmanager
def parameter_value(name: str, *errors: type[Exception]):
    """Turn the domain error (``ValueError`` by default, e.g. InsectParameterError) raised while
    a parameter's value is interpreted into a :class:`ParameterError` naming the parameter."""
    try:
        yield
    except (errors or (ValueError,)) as error:
        raise ParameterError(f"parameter {name}: {error}") from None


def _bad_parameter_message(error: Exception) -> str:
    """One line for an rclpy parameter exception (range, type) or a :class:`ParameterError`.

    rclpy's exceptions read ``<message>: <parameter name>``; the name is put first."""
    text = " ".join(str(error).split())
    if isinstance(error, ParameterError) or ": " not in text:
        return text
    message, name = text.rsplit(": ", 1)
    return f"parameter {name}: {message.replace(' for parameter.', '.')}"


def run_nodes(make_nodes, args=None, done=None) -> int:
    """The ``main()`` of a node process: init rclpy with our signal handling, build the nodes,
    spin them on one EventsExecutor until SIGINT/SIGTERM or ``done(nodes)``; call each node's
    ``on_shutdown(signalled=...)`` if it has one; return the exit code (``exit_code`` of the
    first node that has one, else 0). A node that refuses a parameter value (rclpy's range and
    type checks, or :class:`ParameterError`) ends the process with one ERROR line and status 2."""
    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.executors import ExternalShutdownException
    from rclpy.experimental import EventsExecutor
    from rclpy.signals import SignalHandlerOptions

    from rclpy.impl.implementation_singleton import rclpy_implementation

    stop = StopFlag().install()
    code = 0
    try:
        ros = rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except rclpy_implementation.RCLError as error:
        # --ros-args that rcl cannot parse (rcl has logged "Failed to parse global arguments")
        reason = " ".join(str(error).split(", at ")[0].split())
        print(f"{Path(sys.argv[0]).stem or 'node'}: error: --ros-args: {reason}", file=sys.stderr)
        return 2
    with ros:
        try:
            nodes = list(make_nodes())
        except (ParameterError, ParameterException) as error:
            # a bad parameter: one ERROR line naming it, exit status 2, no traceback
            rclpy.logging.get_logger(Path(sys.argv[0]).stem or "node").error(
                _bad_parameter_message(error))
            return 2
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
