"""Node processes: signal handling, start-up and spinning, written once for every process of the
graph (the nodes' ``main()``, the recorder, the player, the launcher's monitor, the benchmarks'
clock watcher)."""

from __future__ import annotations

import sys
import time
from contextlib import contextmanager
from pathlib import Path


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


class NodeSession:
    """One node in a private rclpy context, for processes and threads that spin it themselves.

    Initialises a private :class:`rclpy.Context` with ``args`` (ROS arguments) and no rclpy
    signal handlers (the caller uses :class:`StopFlag` or its own), builds the node with
    ``make_node(context)`` and adds it to an EventsExecutor (none if not ``spin``: a node that
    only publishes). :meth:`close` (or leaving the ``with`` block) destroys the node, so its
    endpoints leave the graph now rather than at a lease timeout, and shuts the context down.
    """

    def __init__(self, make_node, args=None, spin: bool = True):
        import rclpy
        from rclpy.experimental import EventsExecutor
        from rclpy.signals import SignalHandlerOptions

        self.context = rclpy.Context()
        rclpy.init(args=args, context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = None
        self.executor = None
        try:
            self.node = make_node(self.context)
            if spin:
                self.executor = EventsExecutor(context=self.context)
                self.executor.add_node(self.node)
        except BaseException:
            self.close()
            raise

    def close(self) -> None:
        import rclpy
        if self.node is not None:
            self.node.destroy_node()
            self.node = None
        rclpy.try_shutdown(context=self.context)

    def __enter__(self) -> "NodeSession":
        return self

    def __exit__(self, *_exc) -> None:
        self.close()


def command_main(prog: str, module, argv: list[str] | None = None) -> int:
    """``main()`` of a node process that is also a command (recorder, player): ``module``'s
    ``add_arguments`` parse the arguments without the ROS ones (``--ros-args ...``), which go to
    ``module.run(args, ros_args=...)`` as they came."""
    import argparse
    import sys

    from rclpy.utilities import remove_ros_args
    argv = sys.argv if argv is None else [prog, *argv]
    parser = argparse.ArgumentParser(prog=prog, description=module.__doc__.split('\n\n')[0],
                                     epilog='See docs/recording.md.')
    module.add_arguments(parser)
    args = parser.parse_args(remove_ros_args(argv)[1:])
    return module.run(args, ros_args=argv)


def take_queued(node, *, max_s: float) -> tuple[int, bool]:
    """Take, without waiting, every message the node's subscriptions hold, one per subscription
    in turn, and run its callback; a subscription is done the first time its queue is empty, so
    everything received before the call is taken however long the callbacks take (a time-capped
    spin lost the tail of a burst on a loaded machine). Returns (messages taken, complete);
    ``complete`` is false if max_s ran out first (a publisher faster than the callbacks)."""
    pending = list(node.subscriptions)
    taken, started = 0, time.monotonic()
    while pending:
        if time.monotonic() - started > max_s:
            return taken, False
        still = []
        for subscription in pending:
            with subscription.handle:
                message_info = subscription.handle.take_message(subscription.msg_type,
                                                                subscription.raw)
            if message_info is None:
                continue
            subscription.callback(message_info[0])
            taken += 1
            still.append(subscription)
        pending = still
    return taken, True


def wait_acked(publishers, timeout_s: float) -> bool:
    """Poll ``wait_for_all_acked`` with short waits (one long wait can overrun a lot here)."""
    from rclpy.duration import Duration
    deadline = time.monotonic() + timeout_s
    pending = list(publishers)
    while pending:
        pending = [p for p in pending
                   if not p.wait_for_all_acked(Duration(nanoseconds=20_000_000))]
        if pending and time.monotonic() > deadline:
            return False
    return True
