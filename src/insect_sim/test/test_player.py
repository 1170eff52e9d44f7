"""The player node: replays bags on Fast DDS to a real subscriber (in this process) and to a
real recorder process; order, content and /clock are checked exactly, timing never."""
import signal

import pytest

from insect_sim.recording.bag_io import BagWriter, open_bag
from insect_sim.recording.qos import QosValues, profiles_to_yaml
from insect_sim.recording.schemas import full_definition
from support.rclpy_context import close_context, spin_until
from support.processes import HANG_GUARD_S, Children

TYPE = 'geometry_msgs/msg/WrenchStamped'
CLOCK = 'rosgraph_msgs/msg/Clock'
PLAYER = ('-m', 'insect_sim.nodes.player_node')


def _wrench(k: int, stamp_ns: int) -> bytes:
    from geometry_msgs.msg import WrenchStamped
    from rclpy.serialization import serialize_message
    msg = WrenchStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 10**9)
    msg.header.frame_id = f'k{k}'
    msg.wrench.force.x = float(k)
    return serialize_message(msg)


def _clock(ns: int) -> bytes:
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    msg = Clock()
    msg.clock.sec, msg.clock.nanosec = divmod(ns, 10**9)
    return serialize_message(msg)


def _bag(path, count, *, with_clock=False, step_ns=1_000_000):
    """Topics /a and /b alternately, stamped with their log time (two messages share each);
    optionally /clock before each new time."""
    with BagWriter(path) as writer:
        qos = profiles_to_yaml([QosValues()])
        for topic in ('/a', '/b'):
            writer.add_topic(topic, TYPE, full_definition(TYPE), qos)
        if with_clock:
            writer.add_topic('/clock', CLOCK, full_definition(CLOCK), qos)
        for k in range(count):
            t = (k // 2 + 1) * step_ns
            if with_clock and k % 2 == 0:
                writer.write('/clock', _clock(t), t, t)
            writer.write('/a' if k % 2 == 0 else '/b', _wrench(k, t), t, t)
    return path


class _Subscriber:
    """Raw, reliable KEEP_ALL subscriptions in this process (private context)."""

    def __init__(self, domain_id, topics):
        import rclpy
        from geometry_msgs.msg import WrenchStamped
        from rclpy.experimental import EventsExecutor
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node('test_player_subscriber', context=self.context)
        self.executor = EventsExecutor(context=self.context)
        self.executor.add_node(self.node)
        qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE)
        self.received: dict[str, list[bytes]] = {t: [] for t in topics}
        for topic in topics:
            cls = Clock if topic == '/clock' else WrenchStamped
            self.node.create_subscription(cls, topic, self.received[topic].append, qos, raw=True)

    def spin_until(self, predicate, timeout_s, what):
        spin_until(self.executor, predicate, timeout_s, what)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        close_context(self.context)


@pytest.fixture
def subscriber_factory(ros_domain):
    """Subscribers in the test's domain, closed before the domain id is given back."""
    made = []

    def make(topics):
        made.append(_Subscriber(ros_domain, topics))
        return made[-1]
    yield make
    for sub in made:
        sub.close()


def _force_x(data: bytes) -> int:
    from geometry_msgs.msg import WrenchStamped
    from rclpy.serialization import deserialize_message
    return int(deserialize_message(data, WrenchStamped).wrench.force.x)


def _stamp_ns(clock_bytes: bytes) -> int:
    import struct
    sec, nsec = struct.unpack_from('<iI', clock_bytes, 4)
    return sec * 10**9 + nsec


def test_fast_replay_keeps_every_message_in_order_with_generated_clock(tmp_path, ros_env,
                                                                         subscriber_factory):
    bag = _bag(tmp_path / 'in.mcap', 4000)
    sub = subscriber_factory(['/a', '/b', '/clock'])
    with Children(ros_env) as children:
        player = children.start(*PLAYER, bag, '--fast', '--wait-for-subscribers', 1)
        sub.spin_until(lambda: player.popen.poll() is not None, HANG_GUARD_S, 'the player to finish')
        assert player.wait() == 0, player.output()
        sub.spin_until(lambda: len(sub.received['/b']) >= 2000, HANG_GUARD_S, 'the last messages')
    # byte for byte what the bag holds (CDR padding bytes included), in the bag's order
    recorded = open_bag(bag)
    assert sub.received['/a'] == [m.data for m in recorded.messages({'/a'})]
    assert sub.received['/b'] == [m.data for m in recorded.messages({'/b'})]
    assert [_force_x(d) for d in sub.received['/a']] == list(range(0, 4000, 2))
    # one /clock per new log time, before the messages of that time
    assert [_stamp_ns(c) for c in sub.received['/clock']] == [
        (i + 1) * 1_000_000 for i in range(2000)]
    assert 'published 4000 messages on 2 topics (+2000 /clock)' in player.output()


def test_timed_replay_with_recorded_clock_and_topic_filter(tmp_path, ros_env, subscriber_factory):
    bag = _bag(tmp_path / 'in.mcap', 200, with_clock=True)  # 0.1 s of simulated time
    sub = subscriber_factory(['/a', '/b', '/clock'])
    with Children(ros_env) as children:
        player = children.start(*PLAYER, bag, '--rate', 4, '--topics', '/a', '/clock',
                                '--wait-for-subscribers', 1)
        sub.spin_until(lambda: player.popen.poll() is not None, HANG_GUARD_S, 'the player to finish')
        assert player.wait() == 0, player.output()
        sub.spin_until(lambda: len(sub.received['/a']) >= 100, HANG_GUARD_S, 'the last messages')
    recorded = open_bag(bag)
    assert sub.received['/a'] == [m.data for m in recorded.messages({'/a'})]
    assert [_force_x(d) for d in sub.received['/a']] == list(range(0, 200, 2))
    assert sub.received['/b'] == []
    # the bag's own /clock is replayed, nothing generated beside it
    assert sub.received['/clock'] == [m.data for m in recorded.messages({'/clock'})]
    assert [_stamp_ns(c) for c in sub.received['/clock']] == [
        (i + 1) * 1_000_000 for i in range(100)]


def test_record_of_a_replay_equals_the_bag(tmp_path, ros_env):
    """play -> recorder process -> the same messages, order and log times (sim time)."""
    source = _bag(tmp_path / 'in.mcap', 1000, with_clock=True)
    copy = tmp_path / 'copy.mcap'
    with Children(ros_env) as children:
        recorder = children.start('-m', 'insect_sim.nodes.recorder_node', copy)
        recorder.wait_for_line('recorder: recording')
        player = children.start(*PLAYER, source, '--fast', '--wait-for-subscribers', 1)
        assert player.wait() == 0, player.output()
        recorder.send(signal.SIGINT)
        assert recorder.wait() == 0, recorder.output()
    original, recorded = open_bag(source), open_bag(copy)
    assert recorded.finalised
    key = lambda m: (m.topic, m.data, m.log_time_ns, m.publish_time_ns)  # noqa: E731
    assert {t: i.message_count for t, i in recorded.topics.items()} == {
        t: i.message_count for t, i in original.topics.items()}
    for topic in original.topics:
        assert [key(m) for m in recorded.messages({topic})] == [
            key(m) for m in original.messages({topic})]
