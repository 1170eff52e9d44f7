"""`insect-hover smoke`: a smoke run of the ROS 2 bus with the project's own messages.

This process starts a second one (``python -m insect_sim.cli.smoke --echo``) that echoes
insect_msgs/BodyState from ``/insect_hover/smoke/ping`` back on ``/insect_hover/smoke/pong``.
Both use the real RMW (Fast DDS) with reliable QoS. After both endpoints are matched, this
process sends ``--count`` messages in lock-step (each waits for its echo), checks that each echo
is the message it sent, and prints a summary: discovery time and round-trip figures.
Exit code 0 if every message came back intact and in order, 1 otherwise.
"""
import argparse
import json
import math
import statistics
import subprocess
import sys
import time

from .arguments import int_range, positive_float

PING = '/insect_hover/smoke/ping'
PONG = '/insect_hover/smoke/pong'


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--count', type=int_range(1), default=200,
                        help='number of messages to exchange (default: %(default)s)')
    parser.add_argument('--timeout', type=positive_float, default=30.0,
                        help='seconds allowed for discovery and for each echo '
                             '(default: %(default)s)')
    parser.add_argument('--json', action='store_true',
                        help='print the summary as one JSON object instead of text')


def _qos():
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(depth=100, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE)


def _body_state(k: int):
    """The k-th test message: every field a distinct function of k."""
    from insect_msgs.msg import BodyState
    msg = BodyState()
    msg.header.stamp.sec = k // 1000
    msg.header.stamp.nanosec = (k % 1000) * 1_000_000
    msg.header.frame_id = 'body'
    msg.step_index = k
    msg.wingbeat_index = k // 100
    msg.phase = (k % 100) / 100.0
    for i, name in enumerate(('u_m_s', 'w_m_s', 'q_rad_s', 'theta_rad', 'x_m', 'z_m',
                              'u_nd', 'w_nd', 'q_nd', 'x_nd', 'z_nd', 'time_nd')):
        setattr(msg, name, k + i / 16.0)
    msg.status = BodyState.STATUS_OK
    return msg


def _echo(lifetime_s: float) -> int:
    """Child process: echo every BodyState until interrupted or lifetime_s has passed."""
    import rclpy
    from insect_msgs.msg import BodyState
    from rclpy.executors import ExternalShutdownException

    deadline = time.monotonic() + lifetime_s
    try:
        with rclpy.init():
            node = rclpy.create_node('insect_hover_smoke_echo')
            pub = node.create_publisher(BodyState, PONG, _qos())
            node.create_subscription(BodyState, PING, pub.publish, _qos())
            while rclpy.ok() and time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    return 0


def _exchange(args: argparse.Namespace, child: subprocess.Popen) -> dict:
    import rclpy
    from insect_msgs.msg import BodyState
    from rclpy.executors import SingleThreadedExecutor

    summary = {'sent': 0, 'echoed': 0, 'errors': []}
    received = []
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node('insect_hover_smoke', context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        pub = node.create_publisher(BodyState, PING, _qos())
        node.create_subscription(BodyState, PONG, received.append, _qos())
        summary['rmw'] = rclpy.get_rmw_implementation_identifier()
        summary['domain_id'] = context.get_domain_id()

        start = time.monotonic()
        deadline = start + args.timeout
        while pub.get_subscription_count() < 1 or node.count_publishers(PONG) < 1:
            if child.poll() is not None:
                raise RuntimeError(f'echo process exited early with code {child.returncode}')
            if time.monotonic() > deadline:
                raise RuntimeError(f'no echo process matched within {args.timeout} s '
                                   '(check ROS_DOMAIN_ID / ROS_AUTOMATIC_DISCOVERY_RANGE)')
            executor.spin_once(timeout_sec=0.05)
        summary['discovery_s'] = time.monotonic() - start

        round_trips = []
        for k in range(1, args.count + 1):
            sent = _body_state(k)
            t0 = time.perf_counter()
            pub.publish(sent)
            summary['sent'] += 1
            deadline = time.monotonic() + args.timeout
            while not received:
                if time.monotonic() > deadline:
                    raise RuntimeError(f'message {k}: no echo within {args.timeout} s')
                executor.spin_once(timeout_sec=0.05)
            round_trips.append(time.perf_counter() - t0)
            echo = received.pop(0)
            if echo != sent:
                summary['errors'].append(f'message {k}: echo differs: {echo}')
            summary['echoed'] += 1
        if round_trips:
            ordered = sorted(round_trips)
            summary['round_trip_ms'] = {
                'mean': 1e3 * statistics.fmean(ordered),
                'median': 1e3 * statistics.median(ordered),
                'p99': 1e3 * ordered[min(len(ordered) - 1, math.ceil(0.99 * len(ordered)) - 1)],
                'max': 1e3 * ordered[-1],
            }
    finally:
        rclpy.try_shutdown(context=context)
    return summary


def run(args: argparse.Namespace) -> int:
    if args.count < 1:
        print('insect-hover smoke: error: --count must be at least 1', file=sys.stderr)
        return 2
    lifetime = args.timeout * (args.count + 2) + 10.0
    child = subprocess.Popen([sys.executable, '-m', 'insect_sim.cli.smoke', '--echo',
                              '--lifetime', str(lifetime)])
    try:
        summary = _exchange(args, child)
    except RuntimeError as error:
        summary = {'sent': 0, 'echoed': 0, 'errors': [str(error)]}
    finally:
        if child.poll() is None:
            child.terminate()
        try:
            child.wait(timeout=10)
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()
    summary['echo_exit_code'] = child.returncode
    ok = not summary['errors'] and summary['echoed'] == args.count
    summary['ok'] = ok
    if args.json:
        print(json.dumps(summary))
    else:
        for error in summary['errors'][:10]:
            print(f'smoke: error: {error}', file=sys.stderr)
        line = f"smoke: {summary['echoed']}/{args.count} BodyState messages echoed intact"
        if 'round_trip_ms' in summary:
            rt = summary['round_trip_ms']
            line += (f" over {summary['rmw']} (domain {summary['domain_id']}); discovery "
                     f"{summary['discovery_s']:.2f} s; round trip mean {rt['mean']:.2f} ms, "
                     f"p99 {rt['p99']:.2f} ms, max {rt['max']:.2f} ms")
        print(line)
        print('smoke: OK' if ok else 'smoke: FAILED')
    return 0 if ok else 1


def _main() -> int:
    parser = argparse.ArgumentParser(description='echo side of insect-hover smoke')
    parser.add_argument('--echo', action='store_true', required=True)
    parser.add_argument('--lifetime', type=float, default=600.0,
                        help='exit after this many seconds even if not told to')
    return _echo(parser.parse_args().lifetime)


if __name__ == '__main__':
    sys.exit(_main())
