"""The recorder node: writes every topic of the bus to an MCAP file, as ROS 2 tools do.

Run as ``recorder FILE.mcap`` (``ros2 run insect_sim recorder FILE.mcap`` on a full install),
``insect-hover record FILE.mcap``, or by the launcher with ``--record FILE.mcap``.

- Topics are discovered while running (``get_topic_names_and_types`` polled on a timer), also
  those that appear later; each is subscribed as soon as it has a publisher, with raw
  (serialized) messages, a QoS derived from what the publishers offer (reliable if all are,
  transient-local if all are, KEEP_ALL history), and its ``offered_qos_profiles`` written in the
  channel metadata.
- ``log_time`` (and ``publish_time``) is simulated time in integer ns: the header stamp of a
  message that starts with a ``std_msgs/Header`` (read from the CDR bytes; ``/clock``: its
  value, zero included: step 0 is stamped 0; a ``tf2_msgs/TFMessage``: its first transform's),
  else (no header) the latest ``/clock`` received, 0 before the first.
  The stamp, not the arrival, makes the times deterministic: a subscription that lags behind
  ``/clock`` would otherwise log a later simulated time than the message's own.
- SIGINT/SIGTERM: stop discovering, take everything the subscriptions hold (every message
  received before the signal, however long that takes), then what arrives within 0.25 s (at
  most: a graph that is still running never goes quiet), finalise the file (summary and indexes), print a summary,
  exit 0. Started by the launcher, it gets SIGTERM when the launcher dies (PR_SET_PDEATHSIG). After SIGKILL the completed chunks are in the file (flushed
  after each chunk); see docs/recording.md, "Recovery".

``--namespace NS`` records one graph: the topics under NS, its clock (``/clock`` for the
default namespace ``/insect``, ``NS/clock`` for another) and the global ``/tf``, ``/tf_static``
(each graph's frames carry its own prefix); without it, every namespace.

Messages are taken in batches: every ``BATCH_PERIOD_S`` the process takes everything each
subscription holds (:func:`insect_sim.graph.process.take_queued`) and writes it; no executor
wakes it per message. Nothing is lost by waiting: the subscriptions are KEEP_ALL, the middleware
acknowledges a sample once it is in the subscription's queue, and a batch is a few dozen messages
(docs/recording.md, "Recorder").

It prints ``recorder: recording FILE`` once it is ready, and ``recorder: subscribed TOPIC
(TYPE)`` for each topic, so a launcher can wait for it before starting a lock-step run.
"""
from __future__ import annotations

import argparse
import importlib
import struct
import sys
import time
from dataclasses import dataclass

from insect_sim.cli.arguments import int_range, namespace, positive_float
from insect_sim.graph.contract import TOPIC_CLOCK, TOPIC_TF, TOPIC_TF_STATIC, clock_topic
from insect_sim.graph.process import NodeSession, StopFlag, take_queued
from insect_sim.recording import bag_io, schemas
from insect_sim.recording.qos import QosValues, profiles_to_yaml, recording_qos

NODE_NAME = 'insect_hover_recorder'
#: Topics every node has; left out unless asked for with --topics.
DEFAULT_EXCLUDE = ('/rosout', '/parameter_events')
DEFAULT_DISCOVERY_PERIOD_S = 0.1
#: how often the subscriptions are emptied: a wake-up per batch instead of one per message (at
#: 2000 lock-step steps/s about 7 messages a step arrive, ~140 a batch)
BATCH_PERIOD_S = 0.01


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('output', metavar='FILE.mcap', help='the MCAP file to write')
    parser.add_argument('--force', '--overwrite', dest='overwrite', action='store_true',
                        help='replace FILE.mcap if it exists (default: refuse)')
    parser.add_argument('--topics', nargs='+', metavar='TOPIC', default=None,
                        help='record only these topics (default: every topic, also those '
                             'that appear later)')
    parser.add_argument('--namespace', type=namespace, default=None, metavar='NS',
                        help='record only the graph in this namespace (its topics, its clock, '
                             '/tf and /tf_static; default: every namespace)')
    parser.add_argument('--exclude', nargs='+', metavar='TOPIC', default=[],
                        help=f'topics not to record (always left out: '
                             f'{", ".join(DEFAULT_EXCLUDE)}, unless given in --topics)')
    parser.add_argument('--chunk-size', type=int_range(1024), default=bag_io.DEFAULT_CHUNK_SIZE,
                        metavar='BYTES',
                        help='uncompressed chunk size; a crash loses at most one chunk '
                             '(default: %(default)s)')
    parser.add_argument('--compression', choices=('zstd', 'lz4', 'none'), default=None,
                        help='chunk compression (default: zstd if available, else lz4)')
    parser.add_argument('--discovery-period', type=positive_float, default=DEFAULT_DISCOVERY_PERIOD_S,
                        metavar='SECONDS',
                        help='how often to look for new topics (default: %(default)s)')
    parser.add_argument('--quiet', action='store_true', help='print only errors and the summary')


@dataclass
class _Topic:
    name: str
    type_name: str
    stamp_at_start: bool
    #: a leading sequence of stamped elements (tf2_msgs/TFMessage): the first element's stamp
    stamp_in_first_element: bool = False
    count: int = 0


def qos_values(profile) -> QosValues:
    """rclpy QoSProfile -> QosValues (policy names as rosbag2 writes them)."""
    def name(policy) -> str:
        return policy.name.lower()
    return QosValues(
        history=name(profile.history), depth=int(profile.depth),
        reliability=name(profile.reliability), durability=name(profile.durability),
        deadline_ns=int(profile.deadline.nanoseconds),
        lifespan_ns=int(profile.lifespan.nanoseconds),
        liveliness=name(profile.liveliness),
        liveliness_lease_duration_ns=int(profile.liveliness_lease_duration.nanoseconds),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions))


def rclpy_qos(values: QosValues):
    """QosValues -> rclpy QoSProfile (for subscriptions and publishers)."""
    from rclpy.duration import Duration
    from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                           ReliabilityPolicy)

    def policy(enum, value: str):
        try:
            return enum[value.upper()]
        except KeyError:
            return enum.SYSTEM_DEFAULT
    kwargs = dict(
        history=policy(HistoryPolicy, values.history), depth=max(1, values.depth),
        reliability=policy(ReliabilityPolicy, values.reliability),
        durability=policy(DurabilityPolicy, values.durability),
        liveliness=policy(LivelinessPolicy, values.liveliness),
        avoid_ros_namespace_conventions=values.avoid_ros_namespace_conventions)
    for key in ('deadline', 'lifespan', 'liveliness_lease_duration'):
        ns = getattr(values, f'{key}_ns')
        if ns > 0:
            kwargs[key] = Duration(nanoseconds=ns)
    return QoSProfile(**kwargs)


def message_class(type_name: str):
    """The Python class of ``pkg/msg/Type`` (imported from the generated ``pkg.msg``)."""
    t = schemas.TypeName.parse(type_name)
    module = importlib.import_module(f'{t.package}.msg')
    return getattr(module, t.name)


def cdr_stamp_ns(data: bytes, in_first_element: bool = False) -> int | None:
    """The builtin_interfaces/Time at the start of a CDR payload (a Header's stamp, a Clock), or
    with ``in_first_element`` that of the first element of a leading sequence (a TFMessage's first
    transform); None if there is none."""
    offset = 8 if in_first_element else 4
    if len(data) < offset + 8:
        return None
    order = '<' if data[1] & 1 else '>'
    if in_first_element and _UNPACK_COUNT[order](data, 4)[0] == 0:
        return None
    sec, nanosec = _UNPACK_STAMP[order](data, offset)
    return sec * 1_000_000_000 + nanosec


_UNPACK_STAMP = {'<': struct.Struct('<iI').unpack_from, '>': struct.Struct('>iI').unpack_from}
_UNPACK_COUNT = {'<': struct.Struct('<I').unpack_from, '>': struct.Struct('>I').unpack_from}


def in_graph(topic: str, graph_namespace: str | None) -> bool:
    """Whether ``topic`` belongs to the graph in ``graph_namespace`` (None: every graph)."""
    if graph_namespace is None:
        return True
    return (topic.startswith(graph_namespace + '/') or topic == clock_topic(graph_namespace)
            or topic in (TOPIC_TF, TOPIC_TF_STATIC))


def _make_node(writer: bag_io.BagWriter, *, context, only_topics, exclude, log, graph_namespace=None):
    from rclpy.node import Node

    class RecorderNode(Node):
        """Discovers topics (:meth:`discover`), subscribes raw; :func:`record` takes and writes
        what the subscriptions hold in batches (the node is spun by no executor: it has no
        parameter services to serve)."""

        def __init__(self):
            super().__init__(NODE_NAME, context=context, start_parameter_services=False)
            self.writer = writer
            self.topics: dict[str, _Topic] = {}
            self.skipped: set[str] = set()
            self.clock_ns: int | None = None
            #: the clock whose latest value stamps messages without a header
            self.clock_topic = TOPIC_CLOCK if graph_namespace is None else clock_topic(graph_namespace)
            self._only = set(only_topics) if only_topics else None
            self._exclude = set(exclude) | (set(DEFAULT_EXCLUDE) - (self._only or set()))
            self.discover()

        def wanted(self, topic: str) -> bool:
            if not in_graph(topic, graph_namespace):
                return False
            if self._only is not None:
                return topic in self._only and topic not in set(exclude)
            return topic not in self._exclude

        def discover(self) -> None:
            for topic, types in self.get_topic_names_and_types():
                if topic in self.topics or topic in self.skipped or not self.wanted(topic):
                    continue
                publishers = self.get_publishers_info_by_topic(topic)
                if not publishers:
                    continue  # only subscribers so far: wait for a publisher to know its QoS
                self.subscribe(topic, types, publishers)

        def subscribe(self, topic: str, types: list[str], publishers) -> None:
            type_name = types[0]
            if len(types) > 1:
                log(f'recorder: warning: {topic} has several types {types}; recording '
                    f'{type_name}')
            try:
                cls = message_class(type_name)
                definition = schemas.full_definition(type_name)
                stamp_at_start = schemas.stamp_at_start(type_name)
                stamp_in_element = schemas.stamp_in_first_element(type_name)
            except (ImportError, AttributeError, schemas.SchemaError) as error:
                log(f'recorder: warning: not recording {topic} ({type_name}): {error}')
                self.skipped.add(topic)
                return
            offered = [qos_values(info.qos_profile) for info in publishers]
            extra = {}
            type_hash = str(getattr(publishers[0], 'topic_type_hash', '') or '')
            if type_hash:
                extra[bag_io.TYPE_HASH_METADATA_KEY] = type_hash
            writer.add_topic(topic, type_name, definition, profiles_to_yaml(offered), extra)
            entry = _Topic(topic, type_name, stamp_at_start, stamp_in_element)
            self.topics[topic] = entry
            callback = self.on_clock if topic == self.clock_topic else self._on_message(entry)
            self.create_subscription(cls, topic, callback, rclpy_qos(recording_qos(offered)),
                                     raw=True)
            log(f'recorder: subscribed {topic} ({type_name})')

        def _on_message(self, entry: _Topic):
            write = self.writer.write
            name = entry.name

            def on_message(data: bytes) -> None:
                stamp = (cdr_stamp_ns(data) if entry.stamp_at_start else
                         cdr_stamp_ns(data, in_first_element=True) if entry.stamp_in_first_element
                         else None)
                if stamp is None:  # no header: the latest /clock (a zero stamp is step 0's
                    stamp = self.clock_ns or 0   # time; which /clock came first is a race)
                write(name, data, stamp, stamp)
                entry.count += 1
            return on_message

        def on_clock(self, data: bytes) -> None:
            now = cdr_stamp_ns(data)
            if now is not None:
                self.clock_ns = now
            log_time = self.clock_ns or 0
            self.writer.write(self.clock_topic, data, log_time, log_time)
            self.topics[self.clock_topic].count += 1

    return RecorderNode()


def record(output: str, *, overwrite: bool = False, only_topics=None, exclude=(),
           chunk_size: int = bag_io.DEFAULT_CHUNK_SIZE, compression: str | None = None,
           discovery_period_s: float = DEFAULT_DISCOVERY_PERIOD_S, quiet: bool = False,
           ros_args: list[str] | None = None, stop=None, drain_s: float = 0.25,
           max_drain_s: float = 0.25, max_take_s: float = 60.0, graph_namespace: str | None = None) -> int:
    """Record until SIGINT/SIGTERM (or until ``stop(writer)`` returns true, checked after each
    batch); returns the exit code.

    The file is created (exclusively unless ``overwrite``) before ROS is initialised, so an
    existing file is refused before anything else happens.
    """
    from mcap.writer import CompressionType

    def log(text: str) -> None:
        if not quiet:
            print(text, flush=True)

    codec = {None: None, 'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
             'none': CompressionType.NONE}[compression]
    try:
        writer = bag_io.BagWriter(output, overwrite=overwrite, chunk_size=chunk_size,
                                  compression=codec)
    except FileExistsError:
        print(f'recorder: error: {output}: exists (use --force to replace it)',
              file=sys.stderr)
        return 2
    except (OSError, bag_io.BagError) as error:
        print(f'recorder: error: {output}: cannot create: {error.strerror or error}', file=sys.stderr)
        return 2

    flag = StopFlag().install()
    session = node = None
    try:
        session = NodeSession(lambda context: _make_node(
            writer, context=context, only_topics=only_topics, exclude=exclude,
            log=log, graph_namespace=graph_namespace), ros_args, spin=False)
        node, context = session.node, session.context
        log(f'recorder: recording {output} (compression {writer.compression.name.lower()}, '
            f'chunks of {chunk_size} bytes)')
        next_discovery = time.monotonic() + discovery_period_s
        while flag.signal is None and context.ok() and not (stop and stop(writer)):
            started = time.monotonic()
            take_queued(node, max_s=BATCH_PERIOD_S * 10)
            if started >= next_discovery:
                node.discover()
                next_discovery = started + discovery_period_s
            time.sleep(max(0.0, BATCH_PERIOD_S - (time.monotonic() - started)))
        taken, complete = take_queued(node, max_s=max_take_s)
        if not complete:
            log(f'recorder: warning: still taking messages after {max_take_s:g} s (a publisher '
                f'outpaces the recorder); stopped with {taken} taken since the signal')
        # Then what was in flight at the signal: take batches until nothing came for drain_s,
        # but no longer than max_drain_s (a graph that goes on publishing never goes quiet).
        last_message = drain_started = time.monotonic()
        while (context.ok() and time.monotonic() - last_message < drain_s
               and time.monotonic() - drain_started < max_drain_s):
            time.sleep(BATCH_PERIOD_S)
            if take_queued(node, max_s=max_take_s)[0]:
                last_message = time.monotonic()
    finally:
        writer.finish()
        if session is not None:
            session.close()
    topics = node.topics if node is not None else {}
    print(f'recorder: wrote {writer.message_count} messages on {len(topics)} topics to {output} '
          f'({writer.bytes_written / 1e6:.3f} MB, finalised)', flush=True)
    for name, entry in sorted(topics.items()):
        log(f'recorder:   {name}: {entry.count} ({entry.type_name})')
    return 0


def run(args: argparse.Namespace, ros_args: list[str] | None = None) -> int:
    return record(args.output, overwrite=args.overwrite, only_topics=args.topics,
                  exclude=args.exclude, chunk_size=args.chunk_size,
                  compression=args.compression, discovery_period_s=args.discovery_period,
                  quiet=args.quiet, ros_args=ros_args, graph_namespace=args.namespace)


def main(argv: list[str] | None = None) -> int:
    from insect_sim.graph.process import command_main
    return command_main('recorder', sys.modules[__name__], argv)


if __name__ == '__main__':
    sys.exit(main())
