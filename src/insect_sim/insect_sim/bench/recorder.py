"""`insect-hover bench recorder`: throughput of the recorder beside the raw mcap writer.

Prints, for the same serialized payloads:

(a) the raw ``mcap.writer.Writer`` writing them in this process (the library's writer, no bus);
(a') the recorder's own writer (``recording.bag_io.BagWriter``, the same bytes as (a)) writing
    them in this process (the recorder's ceiling: no bus);
(b) the recorder node (in this process) receiving them from a real publisher process over Fast
    DDS and writing them with the same chunk size and compression;

in messages/s and MB/s (payload bytes), with the ratios (b)/(a) and (b)/(a'). Figures, never assertions.
:func:`measure_lockstep_overhead` times a lock-step run of the real node graph with and without
the recorder (:func:`launcher_run_graph`: the launcher's hover graph for ``--overhead-wingbeats``
wingbeats with the scripted disturbances; the lock-step time is from the first to the last
stroboscopic state seen by a watcher in this process, so process start-up is not counted) and prints the
overhead beside the throughput figures.

The publisher process is this module too (``python -m insect_sim.bench.recorder publish``),
also used by the recorder's tests: it publishes ``--count`` unique messages round-robin on
``--topics`` topics, stamped with a simulated clock it publishes on ``/clock``, after its
publishers matched the recorder, on KEEP_ALL reliable publishers (a write blocks while the
subscriber has not acknowledged the history) so that nothing is dropped, and waits for every
message to be acknowledged before it exits.
"""
from __future__ import annotations

import argparse

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from insect_sim.bench.clock_watch import ClockWatch, with_extra_clock_subscriber
from insect_sim.cli.arguments import int_range
from insect_sim.nodes.recorder_node import NODE_NAME as RECORDER_NODE

CLOCK_DT_NS = 1_000_000  # the publisher's simulated time step: 1 ms per message
TOPIC_PREFIX = '/bench/topic'


# ------------------------------------------------------------------------ publisher process

def make_payloads(count: int, topics: int, kind: str) -> list[tuple[str, int, bytes]]:
    """(topic, clock_ns, serialized message) for message k = 0..count-1: topic k % topics,
    simulated time (k + 1) ms, every payload unique (step index / data = k)."""
    from rclpy.serialization import serialize_message
    out = []
    for k in range(count):
        topic = f'{TOPIC_PREFIX}{k % topics}'
        stamp_ns = (k + 1) * CLOCK_DT_NS
        sec, nanosec = divmod(stamp_ns, 1_000_000_000)
        if kind == 'body_state':
            from insect_msgs.msg import BodyState
            msg = BodyState()
            msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
            msg.header.frame_id = 'body'
            msg.step_index = k
            msg.u_nd = float(k)
            msg.status = BodyState.STATUS_OK
        elif kind == 'wrench':
            from geometry_msgs.msg import WrenchStamped
            msg = WrenchStamped()
            msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
            msg.header.frame_id = f'k{k}'
            msg.wrench.force.x = float(k)
        else:
            raise ValueError(f'unknown payload kind {kind!r}')
        out.append((topic, stamp_ns, serialize_message(msg)))
    return out


def payload_type(kind: str) -> str:
    return {'body_state': 'insect_msgs/msg/BodyState',
            'wrench': 'geometry_msgs/msg/WrenchStamped'}[kind]


def default_kind() -> str:
    try:
        import insect_msgs.msg  # noqa: F401
        return 'body_state'
    except ImportError:
        return 'wrench'


def _unmatched(node, publishers, args: argparse.Namespace) -> str | None:
    """Why the publishers may not start yet: a count of matched subscribers is not enough when
    another node on the domain subscribes too (a /clock subscriber would let the first /clock
    messages go out before the recorder subscribed), so the named nodes are waited for."""
    from insect_sim.graph.endpoints import unmatched_endpoints
    for publisher in publishers:
        if publisher.get_subscription_count() < args.subscribers:
            return f'{publisher.topic_name}: fewer than {args.subscribers} subscriber(s)'
        if args.subscriber_node:
            why = unmatched_endpoints(node, publisher.topic_name, publisher,
                                      [args.subscriber_node], 'subscribers')
            if why:
                return why
    return None


def _publish_main(args: argparse.Namespace) -> int:
    import rclpy
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    from insect_sim.nodes.player_node import publish_blocking, wait_acked
    from insect_sim.nodes.recorder_node import message_class

    payloads = make_payloads(args.count, args.topics, args.kind)
    # KEEP_ALL + reliable: publish() blocks while the writer's history is full of samples a
    # subscriber has not acknowledged, so the publisher cannot outrun the recorder.
    qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1000,
                     reliability=ReliabilityPolicy.RELIABLE)
    with rclpy.init():
        node = rclpy.create_node('insect_hover_bench_publisher')
        cls = message_class(payload_type(args.kind))
        pubs = {f'{TOPIC_PREFIX}{i}': node.create_publisher(cls, f'{TOPIC_PREFIX}{i}', qos)
                for i in range(args.topics)}
        clock = node.create_publisher(Clock, '/clock', qos) if args.clock_every else None
        everyone = list(pubs.values()) + ([clock] if clock else [])
        deadline = time.monotonic() + args.timeout
        while waiting := _unmatched(node, everyone, args):
            if time.monotonic() > deadline:
                print(f'publisher: error: within {args.timeout} s: {waiting}', flush=True)
                return 1
            time.sleep(0.01)
        print('publisher: START', flush=True)
        start = time.perf_counter()
        published = {topic: 0 for topic in pubs}
        clock_published = 0
        for k, (topic, stamp_ns, data) in enumerate(payloads):
            if clock is not None and k % args.clock_every == 0:
                c = Clock()
                c.clock.sec, c.clock.nanosec = divmod(stamp_ns, 1_000_000_000)
                publish_blocking(clock, c, deadline=time.monotonic() + args.timeout)
                clock_published += 1
            publish_blocking(pubs[topic], data, deadline=time.monotonic() + args.timeout)
            published[topic] += 1
        if not wait_acked(everyone, args.timeout):
            print(f'publisher: error: not acknowledged within {args.timeout} s', flush=True)
            return 1
        elapsed = time.perf_counter() - start
        print('publisher: DONE ' + json.dumps({
            'published': published, 'clock': clock_published, 'elapsed_s': elapsed,
            'bytes': sum(len(d) for _, _, d in payloads)}), flush=True)
        node.destroy_node()
    return 0


def publisher_command(count: int, topics: int, *, kind: str, clock_every: int = 0,
                      subscribers: int = 1, timeout_s: float = 15.0) -> list[str]:
    """argv (after the interpreter) of a publisher process."""
    return ['-m', 'insect_sim.bench.recorder', 'publish', '--count', str(count),
            '--topics', str(topics), '--kind', kind, '--clock-every', str(clock_every),
            '--subscribers', str(subscribers), '--timeout', str(timeout_s)]


# ------------------------------------------------------------------------------ benchmark

@dataclass(frozen=True)
class Throughput:
    messages: int
    payload_bytes: int
    seconds: float

    @property
    def messages_per_s(self) -> float:
        return self.messages / self.seconds if self.seconds > 0 else float('nan')

    @property
    def mb_per_s(self) -> float:
        return self.payload_bytes / 1e6 / self.seconds if self.seconds > 0 else float('nan')


def bench_raw_writer(payloads, kind: str, path: Path, chunk_size: int, compression) -> Throughput:
    """(a): the mcap Writer alone, same schemas/channels/payloads, same chunking."""
    from mcap.writer import Writer

    from insect_sim.recording import bag_io, schemas
    start = time.perf_counter()
    with open(path, 'wb') as stream:
        writer = Writer(stream, chunk_size=chunk_size, compression=compression)
        writer.start(profile=bag_io.PROFILE, library='bench raw')
        channels = {}
        for topic, _, _ in payloads:
            if topic not in channels:
                type_name = payload_type(kind)
                sid = writer.register_schema(type_name, bag_io.SCHEMA_ENCODING,
                                             schemas.full_definition(type_name).encode())
                channels[topic] = writer.register_channel(topic, bag_io.MESSAGE_ENCODING, sid)
        for seq, (topic, stamp, data) in enumerate(payloads, start=1):
            writer.add_message(channels[topic], stamp, data, stamp, seq)
        writer.finish()
    seconds = time.perf_counter() - start
    return Throughput(len(payloads), sum(len(d) for _, _, d in payloads), seconds)



def bench_bag_writer(payloads, kind: str, path: Path, chunk_size: int, compression) -> Throughput:
    """(a'): the recorder's BagWriter alone, same schemas/channels/payloads, same chunking."""
    from insect_sim.recording import bag_io, schemas
    type_name = payload_type(kind)
    definition = schemas.full_definition(type_name)
    start = time.perf_counter()
    with bag_io.BagWriter(path, overwrite=True, chunk_size=chunk_size,
                          compression=compression) as writer:
        for topic in dict.fromkeys(topic for topic, _, _ in payloads):
            writer.add_topic(topic, type_name, definition, '')
        for topic, stamp, data in payloads:
            writer.write(topic, data, stamp, stamp)
    seconds = time.perf_counter() - start
    return Throughput(len(payloads), sum(len(d) for _, _, d in payloads), seconds)


def bench_recorder_node(count: int, topics: int, kind: str, path: Path, chunk_size: int,
                        compression: str, timeout_s: float = 60.0) -> Throughput:
    """(b): the recorder node in this process, fed by a real publisher process."""
    from insect_sim.nodes.recorder_node import record
    env = dict(os.environ)
    publisher = subprocess.Popen([sys.executable, *publisher_command(
        count, topics, kind=kind, timeout_s=timeout_s)],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    marks: dict[str, float] = {}
    deadline = time.monotonic() + timeout_s

    def stop(writer) -> bool:
        n = writer.message_count
        if n and 'first' not in marks:
            marks['first'] = time.perf_counter()
        if n >= count:
            marks['last'] = time.perf_counter()
            return True
        return time.monotonic() > deadline or publisher.poll() not in (None, 0)

    try:
        code = record(str(path), overwrite=True, chunk_size=chunk_size, compression=compression,
                      quiet=True, stop=stop, drain_s=0.05, discovery_period_s=0.05)
    finally:
        try:
            out, _ = publisher.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            publisher.kill()
            out, _ = publisher.communicate()
    if code != 0 or 'last' not in marks:
        raise RuntimeError(f'recorder bench failed (recorder exit {code}, '
                           f'{"complete" if "last" in marks else "incomplete"}); publisher '
                           f'output:\n{out}')
    from insect_sim.recording.bag_io import open_bag
    bag = open_bag(path)
    payload_bytes = sum(len(m.data) for m in bag.messages() if m.topic != '/clock')
    # first->last message spans count-1 intervals: scale to count messages.
    seconds = (marks['last'] - marks['first']) * count / max(count - 1, 1)
    return Throughput(bag.message_count, payload_bytes, seconds)


def bench_recorder(args: argparse.Namespace) -> int:
    """Run both measurements and print them side by side (text, or JSON with --json)."""
    from mcap.writer import CompressionType

    from insect_sim.recording import bag_io
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    from insect_sim.recording.schemas import ensure_ament_prefix
    ensure_ament_prefix()
    kind = args.kind or default_kind()
    codec = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
             'none': CompressionType.NONE}.get(args.compression) or bag_io.best_compression()
    compression = codec.name.lower()
    payloads = make_payloads(args.count, args.topics, kind)
    results = {'raw_writer': [], 'bag_writer': [], 'recorder': []}
    with tempfile.TemporaryDirectory(prefix='bench_recorder_') as tmp:
        for rep in range(args.repeat):
            results['raw_writer'].append(bench_raw_writer(
                payloads, kind, Path(tmp) / f'raw{rep}.mcap', args.chunk_size, codec))
            results['bag_writer'].append(bench_bag_writer(
                payloads, kind, Path(tmp) / f'bag{rep}.mcap', args.chunk_size, codec))
            results['recorder'].append(bench_recorder_node(
                args.count, args.topics, kind, Path(tmp) / f'rec{rep}.mcap', args.chunk_size,
                compression))
    best = {name: max(runs, key=lambda r: r.messages_per_s) for name, runs in results.items()}
    ratio = best['recorder'].messages_per_s / best['raw_writer'].messages_per_s
    ratio_bag = best['recorder'].messages_per_s / best['bag_writer'].messages_per_s
    summary = {
        'payload': payload_type(kind), 'messages': args.count, 'topics': args.topics,
        'payload_bytes_per_message': round(best['raw_writer'].payload_bytes / args.count, 1),
        'compression': compression, 'chunk_size': args.chunk_size,
        'repeat': args.repeat, 'rmw': os.environ.get('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp'),
        'raw_writer': {'messages_per_s': best['raw_writer'].messages_per_s,
                       'mb_per_s': best['raw_writer'].mb_per_s,
                       'all_messages_per_s': [r.messages_per_s for r in results['raw_writer']]},
        'bag_writer': {'messages_per_s': best['bag_writer'].messages_per_s,
                       'mb_per_s': best['bag_writer'].mb_per_s,
                       'all_messages_per_s': [r.messages_per_s for r in results['bag_writer']]},
        'recorder': {'messages_per_s': best['recorder'].messages_per_s,
                     'mb_per_s': best['recorder'].mb_per_s,
                     'all_messages_per_s': [r.messages_per_s for r in results['recorder']]},
        'recorder_over_raw': ratio,
        'recorder_over_bag_writer': ratio_bag,
    }
    overhead = None
    if getattr(args, 'overhead_wingbeats', 0) > 0:
        if not args.json:
            print(f'lock-step overhead: {args.overhead_repeat} x 2 runs of the node graph '
                  f'({args.overhead_insect}, {args.overhead_wingbeats} wingbeats) ...', file=sys.stderr, flush=True)
        overhead = measure_lockstep_overhead(
            launcher_run_graph(args.overhead_insect, args.overhead_wingbeats), repeat=args.overhead_repeat)
        summary['lockstep_overhead'] = {
            'insect': args.overhead_insect, 'wingbeats': args.overhead_wingbeats,
            'steps': args.overhead_wingbeats * 64,
            'baseline_lockstep_s': overhead.baseline_lockstep_s, 'recorded_lockstep_s': overhead.recorded_lockstep_s,
            'baseline_wall_s': overhead.baseline_s, 'recorded_wall_s': overhead.recorded_s,
            'overhead_fraction': overhead.overhead_fraction,
            'wall_overhead_fraction': overhead.wall_overhead_fraction,
            'pair_overhead_fractions': overhead.pair_fractions,
        }
    if args.json:
        print(json.dumps(summary))
        return 0
    print(f'recorder benchmark: {args.count} x {summary["payload"]} '
          f'({summary["payload_bytes_per_message"]} B) on {args.topics} topics, '
          f'compression {compression}, chunks {args.chunk_size} B, best of {args.repeat}')
    print(f'{"":28s} {"messages/s":>12s} {"MB/s":>8s}')
    print(f'{"(a) raw mcap Writer":28s} {best["raw_writer"].messages_per_s:12.0f} '
          f'{best["raw_writer"].mb_per_s:8.2f}')
    label = "(a') recorder's BagWriter"
    print(f'{label:28s} {best["bag_writer"].messages_per_s:12.0f} '
          f'{best["bag_writer"].mb_per_s:8.2f}')
    print(f'{"(b) recorder node over DDS":28s} {best["recorder"].messages_per_s:12.0f} '
          f'{best["recorder"].mb_per_s:8.2f}')
    print(f"(b)/(a) = {ratio:.3f}   (b)/(a') = {ratio_bag:.3f}   " '(b) includes the DDS transport from a publisher process '
          '(KEEP_ALL reliable: it never outruns the recorder)')
    if overhead is not None:
        med = statistics.median
        steps = args.overhead_wingbeats * 64
        print(f'lock-step run of the node graph ({args.overhead_insect}, {steps} steps, median of '
              f'{args.overhead_repeat}):')
        print(f'{"":28s} {"lock-step s":>12s} {"steps/s":>8s} {"wall s":>8s}')
        for label, ls, wall in (('without the recorder', overhead.baseline_lockstep_s, overhead.baseline_s),
                                ('with the recorder', overhead.recorded_lockstep_s, overhead.recorded_s)):
            print(f'{label:28s} {med(ls):12.2f} {steps / med(ls):8.0f} {med(wall):8.2f}')
        print(f'recording overhead: {100 * overhead.overhead_fraction:+.1f} % of the lock-step time '
              f'(aim < 10 %); {100 * overhead.wall_overhead_fraction:+.1f} % of the wall time '
              '(includes the recorder\'s start-up and finalisation)')
        pairs = overhead.pair_fractions
        print(f'each pair (without, then with): {", ".join(f"{100 * f:+.1f}" for f in pairs)} % '
              f'(range {100 * (max(pairs) - min(pairs)):.1f} points: one run of this machine scatters that much)')
    return 0


@dataclass(frozen=True)
class OverheadResult:
    baseline_s: list[float]          # wall time of each call
    recorded_s: list[float]
    baseline_lockstep_s: list[float] | None = None   # what the callable returned, if a number
    recorded_lockstep_s: list[float] | None = None

    @property
    def wall_overhead_fraction(self) -> float:
        """median(recorded) / median(baseline) - 1 of the calls' wall times."""
        return statistics.median(self.recorded_s) / statistics.median(self.baseline_s) - 1.0

    def _compared_s(self) -> tuple[list[float], list[float]]:
        """(baseline, recorded) times the figures compare: the lock-step times the callable
        returned, if every call returned one, else the wall times."""
        if self.baseline_lockstep_s and self.recorded_lockstep_s:
            return self.baseline_lockstep_s, self.recorded_lockstep_s
        return self.baseline_s, self.recorded_s

    @property
    def pair_fractions(self) -> list[float]:
        """recorded / baseline - 1 of each alternating pair: the scatter behind the medians."""
        return [recorded / baseline - 1.0 for baseline, recorded in zip(*self._compared_s())]

    @property
    def overhead_fraction(self) -> float:
        """Lock-step overhead of recording: from the lock-step times the callable returned (if
        it did), else from the wall times; median(recorded) / median(baseline) - 1; the aim is
        < 0.10."""
        baseline, recorded = self._compared_s()
        return statistics.median(recorded) / statistics.median(baseline) - 1.0


def measure_lockstep_overhead(run_graph_callable, repeat: int = 3,
                              directory: str | os.PathLike | None = None) -> OverheadResult:
    """Time a lock-step run without and with the recorder, alternately, ``repeat`` times each.

    ``run_graph_callable(record_path)`` runs the node graph to completion; ``record_path`` is
    None (no recorder) or the path of an MCAP file that does not exist yet, to be recorded by
    the recorder (e.g. the launcher's ``--record FILE``). The wall time of each call is
    measured; if the callable returns a number, it is taken as the run's lock-step time
    (seconds) and ``overhead_fraction`` uses it. Print ``overhead_fraction`` (aim: below 0.10).
    """
    baseline, recorded, base_ls, rec_ls = [], [], [], []
    with tempfile.TemporaryDirectory(prefix='overhead_', dir=directory) as tmp:
        for rep in range(repeat):
            start = time.perf_counter()
            value = run_graph_callable(None)
            baseline.append(time.perf_counter() - start)
            if isinstance(value, (int, float)):
                base_ls.append(float(value))
            path = Path(tmp) / f'run{rep}.mcap'
            start = time.perf_counter()
            value = run_graph_callable(str(path))
            recorded.append(time.perf_counter() - start)
            if isinstance(value, (int, float)):
                rec_ls.append(float(value))
    complete = len(base_ls) == len(rec_ls) == repeat
    return OverheadResult(baseline, recorded, base_ls if complete else None, rec_ls if complete else None)


def launcher_run_graph(insect: str = 'hoverfly', wingbeats: int = 21, steps_per_wingbeat: int = 64,
                       timeout_s: float = 300.0):
    """A ``run_graph_callable`` for :func:`measure_lockstep_overhead`: the launcher's hover graph
    (kinematics, aero, dynamics, estimator; plus the recorder when given a path) for
    ``wingbeats`` wingbeats with the scripted identification disturbances; returns the
    lock-step time (seconds, from the first to the last stroboscopic state seen). Raises RuntimeError if the run fails."""
    from insect_sim.graph.launcher import Launcher, hover_graph, identification_script

    segment = max(3, (wingbeats - 1) // 4)
    script = identification_script(steps_per_wingbeat, segment, 0.005)

    def run_graph(record_path):
        specs = with_extra_clock_subscriber(hover_graph(
            insect, steps_per_wingbeat, wingbeats * steps_per_wingbeat, script, record=record_path))
        tail = []
        watch = ClockWatch().start()
        try:
            result = Launcher(specs, echo=tail.append).run(timeout_s=timeout_s)
        finally:
            watch.stop()
        if result.exit_code != 0:
            raise RuntimeError(f'lock-step run failed ({result.message}); last output:\n' + '\n'.join(tail[-10:]))
        if watch.seconds is None or watch.steps < (wingbeats - 1) * steps_per_wingbeat:
            raise RuntimeError(f'lock-step run: the watcher saw {watch.count} stroboscopic states of '
                               f'{wingbeats + 1}')
        # the lock-step time of the whole run, from the rate between the states seen
        return watch.seconds * wingbeats * steps_per_wingbeat / watch.steps

    return run_graph


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--count', type=int_range(1), default=20000,
                        help='messages per measurement (default: %(default)s)')
    parser.add_argument('--topics', type=int_range(1), default=4, help='topics (default: %(default)s)')
    parser.add_argument('--kind', choices=('body_state', 'wrench'), default=None,
                        help='payload type (default: insect_msgs/BodyState if built, '
                             'else geometry_msgs/WrenchStamped)')
    parser.add_argument('--compression', choices=('zstd', 'lz4', 'none'), default=None,
                        help='chunk compression (default: the recorder\'s)')
    parser.add_argument('--chunk-size', type=int_range(1024), default=256 * 1024, metavar='BYTES')
    parser.add_argument('--repeat', type=int_range(1), default=3,
                        help='repetitions; the best is shown (default: %(default)s)')
    parser.add_argument('--overhead-wingbeats', type=int_range(0), default=21, metavar='N',
                        help='wingbeats of each lock-step run of the node graph for the recording '
                             'overhead (0: skip it; default: %(default)s)')
    parser.add_argument('--overhead-repeat', type=int_range(1), default=3,
                        help='lock-step runs with and without the recorder (default: %(default)s)')
    parser.add_argument('--overhead-insect', default='hoverfly', help='insect of the lock-step runs')
    parser.add_argument('--json', action='store_true', help='print one JSON object')


def _node_name(text: str) -> str:
    """argparse type: a ROS node name, or '' (a bad one would be waited for until the timeout)."""
    if text:
        from rclpy.validate_node_name import validate_node_name
        try:
            validate_node_name(text)
        except Exception as error:   # rclpy's InvalidNodeNameException
            raise argparse.ArgumentTypeError(f"not a node name: {' '.join(str(error).split())}") from None
    return text


def _publisher_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--count', type=int, required=True)
    parser.add_argument('--topics', type=int, default=1)
    parser.add_argument('--kind', choices=('body_state', 'wrench'), default='wrench')
    parser.add_argument('--clock-every', type=int, default=0,
                        help='publish /clock before every N-th message (0: no /clock)')
    parser.add_argument('--subscribers', type=int, default=1)
    parser.add_argument('--subscriber-node', type=_node_name, default=RECORDER_NODE,
                        help='start once this node subscribes every topic (default: %(default)s; '
                             "'' for counts only)")
    parser.add_argument('--timeout', type=float, default=15.0)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ['publish']:
        from insect_sim.cli.main import Parser     # its errors are one line (exit status 2)
        parser = Parser(prog='insect_sim.bench.recorder publish')
        _publisher_arguments(parser)
        return _publish_main(parser.parse_args(argv[1:]))
    parser = argparse.ArgumentParser(prog='insect_sim.bench.recorder', description=__doc__)
    add_arguments(parser)
    return bench_recorder(parser.parse_args(argv))


if __name__ == '__main__':
    sys.exit(main())
