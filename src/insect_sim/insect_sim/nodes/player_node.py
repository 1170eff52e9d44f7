"""The player node: replays an MCAP bag on the bus, with ``/clock``.

Run as ``player FILE.mcap`` (``ros2 run insect_sim player FILE.mcap``) or
``insect-hover play FILE.mcap``.

- The whole file is validated first (:func:`insect_sim.recording.bag_io.open_bag`); a corrupt,
  truncated or non-ROS file, or a ``--topics`` name the bag does not have, is an error (exit 2)
  and nothing is published. Then each played topic's schema is compared with the installed
  definition of its type (comments and spacing aside), and every message is decoded with the
  installed type (:func:`check_playable`): a changed schema (a renamed or retyped field) or a
  message that does not decode is an error naming the topic (and the message), before the
  first publish. ``--recover`` plays the complete chunks of an unfinalised file.
- Messages are published raw (the recorded CDR bytes), in file order (the order the recorder
  received them), each topic on one publisher: reliable, KEEP_ALL history, transient-local if
  the recorded publishers offered it (``offered_qos_profiles``). A KEEP_ALL reliable write
  blocks while a subscriber has not acknowledged the history, and the player retries a write
  that timed out, so it never outruns a subscription: nothing is dropped on the way.
- ``/clock``: replayed if the bag has it (and it is played); otherwise published from the log
  times, before the first message of each new log time.
- Timing: the recorded log times scaled by ``--rate`` (default 1.0), or ``--fast``: as fast as
  the subscribers accept. ``--wait-for-subscribers N`` waits (``--wait-timeout``) until each
  played topic (or each of ``--wait-topics``) has N matched subscriptions before the first
  message. At the end, the player waits until every message is acknowledged, then exits 0.
"""
from __future__ import annotations

import argparse
import signal
import sys
import time

from insect_sim.cli.arguments import int_range, positive_float
from insect_sim.graph.contract import TOPIC_CLOCK
from insect_sim.graph.process import publish_retrying, wait_acked
from insect_sim.recording import bag_io
from insect_sim.recording.qos import playback_qos, profiles_from_yaml

NODE_NAME = 'insect_hover_player'
PUBLISHER_DEPTH = 1000


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('bag', metavar='FILE.mcap', help='the MCAP file to play')
    timing = parser.add_mutually_exclusive_group()
    timing.add_argument('--rate', type=positive_float, default=1.0,
                        help='play at this multiple of the recorded timing (default: 1.0)')
    timing.add_argument('--fast', action='store_true',
                        help='as fast as the subscribers accept (order and content kept)')
    parser.add_argument('--topics', nargs='+', metavar='TOPIC', default=None,
                        help='play only these topics (default: all)')
    parser.add_argument('--wait-for-subscribers', type=int_range(0), default=0, metavar='N',
                        help='before the first message, wait until each played topic (or each '
                             'of --wait-topics) has N matched subscriptions (default: 0)')
    parser.add_argument('--wait-topics', nargs='+', metavar='TOPIC', default=None,
                        help='the topics --wait-for-subscribers applies to (default: all played)')
    parser.add_argument('--wait-timeout', type=positive_float, default=30.0, metavar='SECONDS',
                        help='give up waiting for subscribers after this long (default: 30)')
    parser.add_argument('--no-clock', action='store_true',
                        help='do not publish /clock from the log times')
    parser.add_argument('--loop', action='store_true', help='play again and again until stopped')
    parser.add_argument('--recover', action='store_true',
                        help='play the complete chunks of a file that was not finalised '
                             '(a recorder that was killed)')
    parser.add_argument('--quiet', action='store_true', help='print only errors and the summary')


def publish_blocking(publisher, message, deadline: float) -> None:
    """Publish on a KEEP_ALL reliable publisher, retrying while its history is full (rmw
    fails a write that stayed blocked for the max blocking time); TimeoutError at deadline."""
    error = publish_retrying(publisher, message, lambda: time.monotonic() <= deadline)
    if error is not None:
        raise TimeoutError(f'{publisher.topic_name}: {error}')


def _normalised(definition: str) -> list[str]:
    """The lines of a ``ros2msg`` definition without comments, blank lines and spacing."""
    lines = (' '.join(raw.split('#', 1)[0].split()) for raw in definition.splitlines())
    return [line for line in lines if line]


def check_playable(bag, played: list[str], classes: dict) -> None:
    """Raise :class:`bag_io.BagError` unless every played topic's schema is the installed
    definition of its type and every message decodes with the installed type."""
    from rclpy.serialization import deserialize_message

    from insect_sim.recording.schemas import SchemaError, full_definition
    for topic in played:
        info = bag.topics[topic]
        try:
            installed = full_definition(info.type_name)
        except SchemaError as error:
            raise bag_io.BagError(f'{bag.path}: topic {topic}: cannot play: {error}') from None
        if _normalised(info.definition) != _normalised(installed):
            raise bag_io.BagError(
                f"{bag.path}: topic {topic}: the bag's {info.type_name} schema differs from the "
                'installed one (a field renamed, added or retyped): cannot publish it as that type')
    wanted = set(played)
    for order, message in enumerate(bag.messages(wanted)):
        try:
            deserialize_message(message.data, classes[message.topic])
        except RuntimeError as error:   # rclpy's RMWError: the CDR bytes do not fit the type
            raise bag_io.BagError(
                f'{bag.path}: message {order} on {message.topic} does not decode as '
                f'{bag.topics[message.topic].type_name}: {str(error).split(",")[0]}') from None


def _error(text: str) -> int:
    print(f'player: error: {text}', file=sys.stderr, flush=True)
    return 2


def open_playable(path: str, topics: list[str] | None, wait_topics: list[str] | None,
                  recover: bool, log) -> tuple:
    """(bag, played topics, message classes, QoS profiles) of a bag that can be played in full;
    :class:`bag_io.BagError` naming the file (and topic, message) otherwise. Nothing is published."""
    bag = bag_io.open_bag(path, allow_unfinalised=recover)
    if topics:
        bag.check_topics(topics)
    if wait_topics:
        bag.check_topics(wait_topics)
    if bag.note:
        log(f'player: {path}: {bag.note}')
    played = sorted(set(topics) if topics else set(bag.topics))
    from insect_sim.nodes.recorder_node import message_class, rclpy_qos
    try:
        classes = {t: message_class(bag.topics[t].type_name) for t in played}
        qos = {t: rclpy_qos(playback_qos(profiles_from_yaml(bag.topics[t].qos_yaml)))
               for t in played}
    except (ImportError, AttributeError, ValueError) as error:
        raise bag_io.BagError(f'{path}: cannot play: {error}') from None
    check_playable(bag, played, classes)
    return bag, played, classes, qos


def create_publishers(node, played: list[str], classes: dict, qos: dict, make_clock: bool):
    """({topic: publisher}, the /clock publisher or None)."""
    pubs = {t: node.create_publisher(classes[t], t, qos[t]) for t in played}
    clock_pub = None
    if make_clock:
        from rosgraph_msgs.msg import Clock

        from insect_sim.nodes.recorder_node import rclpy_qos
        from insect_sim.recording.qos import QosValues
        clock_pub = node.create_publisher(
            Clock, TOPIC_CLOCK, rclpy_qos(QosValues(history='keep_all', depth=PUBLISHER_DEPTH)))
    return pubs, clock_pub


def wait_for_subscriptions(pubs: dict, waited: list[str], count: int, timeout_s: float,
                           stopped: list) -> int | None:
    """Wait until each topic of ``waited`` has ``count`` matched subscriptions: None when they
    have, 130 when stopped, 1 (with the error printed) after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while True:
        missing = [t for t in waited if pubs[t].get_subscription_count() < count]
        if not missing:
            return None
        if stopped:
            return 130
        if time.monotonic() > deadline:
            print(f'player: error: after {timeout_s} s, fewer than '
                  f'{count} subscriber(s) on {", ".join(missing)}',
                  file=sys.stderr, flush=True)
            return 1
        time.sleep(0.01)


class LogTimeClock:
    """``/clock`` from the log times: one Clock message before the first message of each new
    log time (of one pass over the file)."""

    def __init__(self, publisher):
        from rosgraph_msgs.msg import Clock
        self.message_type = Clock
        self.publisher = publisher
        self.count = 0
        self.last_ns = None

    def new_pass(self) -> None:
        self.last_ns = None

    def before(self, log_time_ns: int, deadline: float) -> None:
        if self.last_ns is not None and log_time_ns <= self.last_ns:
            return
        c = self.message_type()
        c.clock.sec, c.clock.nanosec = divmod(log_time_ns, 1_000_000_000)
        publish_blocking(self.publisher, c, deadline)
        self.last_ns = log_time_ns
        self.count += 1


def sleep_until(target: float, stopped: list) -> None:
    """Sleep (in short naps, to see a stop) until ``time.monotonic()`` reaches ``target``."""
    while not stopped and (wait := target - time.monotonic()) > 0:
        time.sleep(min(wait, 0.05))


def play_once(bag, selected: set, pubs: dict, clock: LogTimeClock | None, published: dict, *,
              fast: bool, rate: float, timeout_s: float, stopped: list) -> None:
    """One pass over the file: each message in file order, timed by its log time scaled by
    ``rate`` (none if ``fast``), after its /clock; counts into ``published``."""
    t0_wall = None
    if clock is not None:
        clock.new_pass()
    for message in bag.messages(selected):
        if stopped:
            break
        if not fast:
            if t0_wall is None:
                t0_wall, t0_bag = time.monotonic(), message.log_time_ns
            sleep_until(t0_wall + (message.log_time_ns - t0_bag) / 1e9 / rate, stopped)
            if stopped:
                break
        deadline = time.monotonic() + timeout_s
        if clock is not None:
            clock.before(message.log_time_ns, deadline)
        publish_blocking(pubs[message.topic], message.data, deadline)
        published[message.topic] += 1


def summary(published: dict, played: list[str], clock: LogTimeClock | None, elapsed_s: float,
            stopped: bool) -> str:
    return (f'player: published {sum(published.values())} messages on {len(played)} topics'
            + (f' (+{clock.count} /clock)' if clock is not None else '')
            + f' in {elapsed_s:.3f} s' + (' (stopped)' if stopped else ''))


def play(path: str, *, rate: float = 1.0, fast: bool = False, topics: list[str] | None = None,
         wait_for_subscribers: int = 0, wait_topics: list[str] | None = None,
         wait_timeout_s: float = 30.0, clock: bool = True, loop: bool = False,
         recover: bool = False, quiet: bool = False, ros_args: list[str] | None = None) -> int:
    """Play a bag; returns the exit code (0 done, 1 runtime failure, 2 bad input, 130 stopped)."""
    def log(text: str) -> None:
        if not quiet:
            print(text, flush=True)

    if not fast and not rate > 0:
        return _error(f'--rate must be positive, not {rate}')
    try:
        bag, played, classes, qos = open_playable(path, topics, wait_topics, recover, log)
    except bag_io.BagError as error:
        return _error(str(error))
    make_clock = clock and TOPIC_CLOCK not in played

    import rclpy

    from insect_sim.graph.process import NodeSession

    stopped: list[int] = []

    def on_signal(signum, frame):
        stopped.append(signum)
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)

    session = NodeSession(lambda context: rclpy.create_node(NODE_NAME, context=context), ros_args,
                          spin=False)
    published = {t: 0 for t in played}
    try:
        pubs, clock_pub = create_publishers(session.node, played, classes, qos, make_clock)
        log_clock = LogTimeClock(clock_pub) if clock_pub is not None else None
        if wait_for_subscribers > 0:
            code = wait_for_subscriptions(pubs, wait_topics or played, wait_for_subscribers,
                                          wait_timeout_s, stopped)
            if code is not None:
                return code
        log(f'player: playing {path}: {sum(bag.topics[t].message_count for t in played)} '
            f'messages on {len(played)} topics, ' + ('as fast as accepted' if fast
                                                     else f'rate {rate:g}'))
        start = time.perf_counter()
        while True:
            play_once(bag, set(played), pubs, log_clock, published, fast=fast, rate=rate,
                      timeout_s=wait_timeout_s, stopped=stopped)
            if stopped or not loop:
                break
        everyone = list(pubs.values()) + ([clock_pub] if clock_pub else [])
        if not stopped and not wait_acked(everyone, wait_timeout_s):
            print('player: warning: not every message was acknowledged by the subscribers '
                  f'within {wait_timeout_s} s', file=sys.stderr, flush=True)
        elapsed = time.perf_counter() - start
    except TimeoutError as error:
        print(f'player: error: a subscriber stopped accepting messages: {error}',
              file=sys.stderr, flush=True)
        return 1
    finally:
        session.close()
    print(summary(published, played, log_clock, elapsed, bool(stopped)), flush=True)
    return 130 if stopped else 0


def run(args: argparse.Namespace, ros_args: list[str] | None = None) -> int:
    return play(args.bag, rate=args.rate, fast=args.fast, topics=args.topics,
                wait_for_subscribers=args.wait_for_subscribers, wait_topics=args.wait_topics,
                wait_timeout_s=args.wait_timeout, clock=not args.no_clock, loop=args.loop,
                recover=args.recover, quiet=args.quiet, ros_args=ros_args)


def main(argv: list[str] | None = None) -> int:
    from insect_sim.graph.process import command_main
    return command_main('player', sys.modules[__name__], argv)


if __name__ == '__main__':
    sys.exit(main())
