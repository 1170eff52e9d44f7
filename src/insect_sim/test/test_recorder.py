"""The recorder node against a real publisher process on Fast DDS; the files are read back with
the mcap reader and mcap_ros2's decoder (which needs complete schemas)."""
import json
import signal
import time

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from insect_sim.bench.recorder import CLOCK_DT_NS, default_kind, payload_type
from insect_sim.recording.bag_io import BagError, open_bag, recover_bag
from insect_sim.recording.qos import profiles_from_yaml
from support.processes import HANG_GUARD_S, Children

RECORDER = ('-m', 'insect_sim.nodes.recorder_node')


def _publisher(children, count, topics, clock_every=0):
    return children.start('-m', 'insect_sim.bench.recorder', 'publish', '--count', count,
                          '--topics', topics, '--kind', default_kind(),
                          '--clock-every', clock_every, '--timeout', HANG_GUARD_S)


def _done(publisher) -> dict:
    return json.loads(publisher.wait_for_line(r'publisher: DONE (.*)').group(1))


def _index(kind_message) -> int:
    """The unique k of a benchmark payload (see make_payloads)."""
    if hasattr(kind_message, 'step_index'):
        return kind_message.step_index
    return int(kind_message.wrench.force.x)


#: another node subscribing /clock on the domain (as every use_sim_time node does): the
#: publisher must still wait for the recorder itself, or its first /clock messages are lost
STRAY_CLOCK_SUBSCRIBER = '''
import rclpy
from rosgraph_msgs.msg import Clock
rclpy.init()
node = rclpy.create_node('stray_clock_subscriber')
node.create_subscription(Clock, '/clock', lambda message: None, 10)
print('stray: subscribed', flush=True)
rclpy.spin(node)
'''


@pytest.mark.parametrize('stray', [False, True], ids=['alone', 'stray-clock-subscriber'])
def test_records_every_message_with_sim_time_and_complete_schemas(tmp_path, ros_env, stray):
    bag = tmp_path / 'run.mcap'
    count, topics, clock_every = 3000, 3, 10
    with Children(ros_env) as children:
        if stray:
            children.start('-c', STRAY_CLOCK_SUBSCRIBER).wait_for_line('stray: subscribed')
            time.sleep(1.0)  # let the stray subscription be discovered before the recorder runs
        recorder = children.start(*RECORDER, bag)
        recorder.wait_for_line('recorder: recording')
        publisher = _publisher(children, count, topics, clock_every)
        done = _done(publisher)
        assert publisher.wait() == 0
        recorder.send(signal.SIGINT)
        assert recorder.wait() == 0, recorder.output()
    assert f'wrote {count + done["clock"]} messages on {topics + 1} topics' in recorder.output()

    with open(bag, 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        header, summary = reader.get_header(), reader.get_summary()
        decoded = list(reader.iter_decoded_messages(log_time_order=False))
    assert header.profile == 'ros2'
    assert summary is not None and summary.chunk_indexes and summary.statistics
    assert summary.statistics.message_count == count + done['clock']
    assert {c.compression for c in summary.chunk_indexes} <= {'zstd', 'lz4', ''}
    for channel in summary.channels.values():
        schema = summary.schemas[channel.schema_id]
        assert (channel.message_encoding, schema.encoding) == ('cdr', 'ros2msg')
        offered = profiles_from_yaml(channel.metadata['offered_qos_profiles'])
        assert offered and all(q.reliability == 'reliable' for q in offered)
        expected_type = ('rosgraph_msgs/msg/Clock' if channel.topic == '/clock'
                         else payload_type(default_kind()))
        assert schema.name == expected_type

    clock_values = []
    per_topic: dict[str, list[int]] = {}
    sequences: dict[str, int] = {}
    for schema, channel, message, ros in decoded:
        sequences[channel.topic] = sequences.get(channel.topic, 0) + 1
        assert message.sequence == sequences[channel.topic]
        if channel.topic == '/clock':
            value = ros.clock.sec * 10**9 + ros.clock.nanosec
            assert message.log_time == value == message.publish_time
            clock_values.append(value)
            continue
        k = _index(ros)
        per_topic.setdefault(channel.topic, []).append(k)
        stamp = ros.header.stamp.sec * 10**9 + ros.header.stamp.nanosec
        assert stamp == (k + 1) * CLOCK_DT_NS
        # log time = publish time = the simulated time the message is stamped with
        assert message.log_time == message.publish_time == stamp
    assert clock_values == [(k + 1) * CLOCK_DT_NS for k in range(0, count, clock_every)]
    assert {t: len(ks) for t, ks in per_topic.items()} == done['published']
    for i in range(topics):
        assert per_topic[f'/bench/topic{i}'] == list(range(i, count, topics))  # order kept


def test_sigterm_finalises_the_file(tmp_path, ros_env):
    bag = tmp_path / 'term.mcap'
    with Children(ros_env) as children:
        recorder = children.start(*RECORDER, bag)
        recorder.wait_for_line('recorder: recording')
        publisher = _publisher(children, 500, 2)
        _done(publisher)
        recorder.send(signal.SIGTERM)
        assert recorder.wait() == 0, recorder.output()
    reader = open_bag(bag)
    assert reader.finalised and reader.message_count == 500
    with open(bag, 'rb') as stream:
        assert make_reader(stream).get_summary().statistics.message_count == 500


def test_sigkill_leaves_complete_chunks_readable(tmp_path, ros_env):
    bag = tmp_path / 'killed.mcap'
    with Children(ros_env) as children:
        recorder = children.start(*RECORDER, bag, '--chunk-size', 4096)
        recorder.wait_for_line('recorder: recording')
        publisher = _publisher(children, 2000, 1)
        _done(publisher)
        deadline = time.monotonic() + HANG_GUARD_S
        while True:  # until the recorder has flushed a few complete chunks
            try:
                if open_bag(bag, allow_unfinalised=True).complete_chunks >= 3:
                    break
            except BagError:
                pass
            assert time.monotonic() < deadline, 'no complete chunk written'
            time.sleep(0.05)
        recorder.send(signal.SIGKILL)
        assert recorder.wait() == -signal.SIGKILL
    with pytest.raises(BagError, match=rf'{bag}: truncated MCAP file'):
        open_bag(bag)
    partial = open_bag(bag, allow_unfinalised=True)
    assert 'recovered' in partial.note and partial.message_count > 0
    fixed = tmp_path / 'fixed.mcap'
    recover_bag(bag, fixed)
    with open(fixed, 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        ks = [_index(ros) for _, _, _, ros in reader.iter_decoded_messages()]
    assert ks == list(range(partial.message_count))  # a prefix of what was published


def test_refuses_an_existing_file_before_anything(tmp_path, ros_env):
    bag = tmp_path / 'exists.mcap'
    bag.write_bytes(b'previous run')
    with Children(ros_env) as children:
        recorder = children.start(*RECORDER, bag)
        assert recorder.wait() == 2
        assert f'{bag}: exists (use --force' in recorder.output()
        assert 'recording' not in recorder.output()
    assert bag.read_bytes() == b'previous run'
