"""Bad input: corrupt, truncated and non-ROS MCAP files get a clear error naming the file and
the reason, and nothing is written or published; an unknown topic lists the bag's topics."""
import subprocess
import sys

import pytest
from mcap.writer import Writer

from insect_sim.recording import bag_io
from insect_sim.recording.bag_io import BagError, BagWriter, open_bag, recover_bag
from insect_sim.recording.qos import QosValues, profiles_to_yaml
from insect_sim.recording.schemas import full_definition
from support.processes import HANG_GUARD_S, REPO

TYPE = 'geometry_msgs/msg/WrenchStamped'


def _payload(k: int) -> bytes:
    from geometry_msgs.msg import WrenchStamped
    from rclpy.serialization import serialize_message
    msg = WrenchStamped()
    msg.header.frame_id = f'frame {k}'
    msg.wrench.force.x = float(k)
    return serialize_message(msg)


def _good_bag(path, count=3000, chunk_size=4096):
    with BagWriter(path, chunk_size=chunk_size) as writer:
        for topic in ('/a', '/b'):
            writer.add_topic(topic, TYPE, full_definition(TYPE), profiles_to_yaml([QosValues()]))
        for k in range(count):
            writer.write('/a' if k % 2 else '/b', _payload(k), k * 1000, k * 1000)
    return path


def _player(bag, env, *extra):
    return subprocess.run([sys.executable, '-m', 'insect_sim.nodes.player_node', str(bag),
                           '--fast', *extra], env=env, cwd=REPO,
                          capture_output=True, text=True, timeout=HANG_GUARD_S)


def test_not_an_mcap_file(tmp_path):
    path = tmp_path / 'notes.mcap'
    path.write_text('this is not a bag\n')
    with pytest.raises(BagError, match=rf'{path}: not an MCAP file \(bad magic'):
        open_bag(path)
    empty = tmp_path / 'empty.mcap'
    empty.write_bytes(b'')
    with pytest.raises(BagError, match=rf'{empty}: not an MCAP file \(empty file\)'):
        open_bag(empty)
    with pytest.raises(BagError, match='no such file'):
        open_bag(tmp_path / 'missing.mcap')


def test_truncated_file_is_refused_unless_recovering(tmp_path):
    good = _good_bag(tmp_path / 'good.mcap')
    data = good.read_bytes()
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(BagError, match=rf'{cut}: truncated MCAP file: .*--recover'):
        open_bag(cut)
    bag = open_bag(cut, allow_unfinalised=True)
    assert not bag.finalised and 0 < bag.message_count < 3000
    assert f'{bag.message_count} messages in {bag.complete_chunks} complete chunks recovered' \
        in bag.note
    # The recovered messages are the first ones, in order.
    frames = [m.log_time_ns for m in bag.messages()]
    assert frames == [k * 1000 for k in range(bag.message_count)]


def test_corrupt_chunk_is_a_crc_error(tmp_path):
    data = bytearray(_good_bag(tmp_path / 'good.mcap').read_bytes())
    data[len(data) // 3] ^= 0xFF
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(bytes(data))
    with pytest.raises(BagError, match=rf'{bad}: corrupt MCAP file: .*(CRC|crc|decode)'):
        open_bag(bad)


def test_corrupt_summary_is_detected(tmp_path):
    data = bytearray(_good_bag(tmp_path / 'good.mcap', count=10).read_bytes())
    data[-40] ^= 0xFF  # inside the summary section, just before the footer
    bad = tmp_path / 'bad_summary.mcap'
    bad.write_bytes(bytes(data))
    with pytest.raises(BagError, match=rf'{bad}: corrupt MCAP file'):
        open_bag(bad)


@pytest.mark.parametrize('profile, schema_encoding, message_encoding, reason', [
    ('', 'jsonschema', 'json', "profile ''"),
    ('ros2', 'jsonschema', 'json', "encoding 'jsonschema'"),
    ('ros2', 'ros2msg', 'json', "message encoding 'json'"),
])
def test_non_ros_mcap_is_refused(tmp_path, profile, schema_encoding, message_encoding, reason):
    path = tmp_path / 'foreign.mcap'
    with open(path, 'wb') as stream:
        writer = Writer(stream)
        writer.start(profile=profile, library='test')
        sid = writer.register_schema('Thing', schema_encoding, b'{}')
        cid = writer.register_channel('/thing', message_encoding, sid)
        writer.add_message(cid, 1, b'{"a": 1}', 1)
        writer.finish()
    with pytest.raises(BagError, match=rf'{path}: not a ROS 2 bag: .*{reason}'):
        open_bag(path)


def test_player_rejects_bad_files_before_publishing(tmp_path, ros_env):
    good = _good_bag(tmp_path / 'good.mcap')
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(good.read_bytes()[:-5000])
    result = _player(bad, ros_env)
    assert result.returncode == 2
    assert f'player: error: {bad}: truncated MCAP file' in result.stderr
    assert 'playing' not in result.stdout and 'published' not in result.stdout


def test_player_unknown_topic_lists_the_topics(tmp_path, ros_env):
    good = _good_bag(tmp_path / 'good.mcap', count=10)
    result = _player(good, ros_env, '--topics', '/a', '/nope')
    assert result.returncode == 2
    assert "no topic '/nope' in the bag" in result.stderr
    assert f'/a ({TYPE}, 5 messages); /b ({TYPE}, 5 messages)' in result.stderr
    assert 'playing' not in result.stdout


def test_recover_writes_nothing_from_a_corrupt_file(tmp_path, ros_env):
    data = bytearray(_good_bag(tmp_path / 'good.mcap').read_bytes())
    data[len(data) // 3] ^= 0xFF
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(bytes(data))
    out = tmp_path / 'fixed.mcap'
    with pytest.raises(BagError, match='corrupt'):
        recover_bag(bad, out)
    assert not out.exists()
    result = subprocess.run([sys.executable, '-m', 'insect_sim.cli.main', 'recover-bag', str(bad),
                             str(out)], env=ros_env, cwd=REPO, capture_output=True,
                            text=True, timeout=HANG_GUARD_S)
    assert result.returncode == 2 and f'{bad}: corrupt MCAP file' in result.stderr
    assert not out.exists()


def test_recover_a_cut_file(tmp_path):
    good = _good_bag(tmp_path / 'good.mcap')
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(good.read_bytes()[:20000])
    fixed = tmp_path / 'fixed.mcap'
    bag = recover_bag(cut, fixed)
    copy = open_bag(fixed)
    assert copy.finalised and copy.message_count == bag.message_count > 0
    assert [m.data for m in copy.messages()] == [m.data for m in bag.messages()]
    with pytest.raises(FileExistsError):
        recover_bag(cut, fixed)


def test_writer_refuses_to_overwrite(tmp_path):
    path = tmp_path / 'exists.mcap'
    path.write_bytes(b'keep me')
    with pytest.raises(FileExistsError):
        BagWriter(path)
    assert path.read_bytes() == b'keep me'
    with BagWriter(path, overwrite=True):
        pass
    assert open_bag(path).message_count == 0
    assert bag_io.best_compression().name in ('ZSTD', 'LZ4', 'NONE')
