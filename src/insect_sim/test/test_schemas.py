"""Complete ros2msg definitions: dependency expansion in the rosbag2 format, checked with
mcap_ros2's own parser and decoder (the reader a user without ROS would have)."""
import pytest
from mcap.records import Schema
from mcap_ros2._dynamic import generate_dynamic
from mcap_ros2.decoder import DecoderFactory

from insect_sim.recording import schemas
from insect_sim.recording.qos import (QosValues, playback_qos, profiles_from_yaml,
                                      profiles_to_yaml, recording_qos)


def _decode(type_name: str, data: bytes):
    schema = Schema(id=1, name=type_name, encoding='ros2msg',
                    data=schemas.full_definition(type_name).encode())
    return DecoderFactory().decoder_for('cdr', schema)(data)


def _insect_msgs():
    """The project's interfaces are part of what is tested: missing is a failure, not a skip."""
    import insect_msgs.msg  # noqa: F401


def test_wrench_stamped_expands_every_dependency_once_in_rosbag2_format():
    text = schemas.full_definition('geometry_msgs/msg/WrenchStamped')
    assert schemas.definition_names(text) == [
        'geometry_msgs/Wrench', 'geometry_msgs/Vector3', 'std_msgs/Header',
        'builtin_interfaces/Time']
    blocks = text.split('\n' + '=' * 80 + '\n')
    assert blocks[0] == schemas.msg_text(schemas.TypeName('geometry_msgs', 'WrenchStamped'))
    assert [b.splitlines()[0] for b in blocks[1:]] == [
        f'MSG: {n}' for n in schemas.definition_names(text)]
    # mcap_ros2's parser accepts it and finds a definition for every name.
    parsers = generate_dynamic('geometry_msgs/msg/WrenchStamped', text)
    assert {'geometry_msgs/Wrench', 'geometry_msgs/Vector3', 'std_msgs/Header'} <= set(parsers)


def test_wrench_stamped_decodes_with_the_schema_alone():
    from geometry_msgs.msg import WrenchStamped
    from rclpy.serialization import serialize_message
    msg = WrenchStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 345
    msg.header.frame_id = 'body'
    msg.wrench.force.x, msg.wrench.torque.z = 1.5, -2.25
    decoded = _decode('geometry_msgs/msg/WrenchStamped', serialize_message(msg))
    assert (decoded.header.stamp.sec, decoded.header.stamp.nanosec) == (12, 345)
    assert decoded.header.frame_id == 'body'
    assert (decoded.wrench.force.x, decoded.wrench.torque.z) == (1.5, -2.25)


def test_aero_loads_nested_project_types_decode():
    _insect_msgs()
    from insect_msgs.msg import AeroLoads
    from rclpy.serialization import serialize_message
    text = schemas.full_definition('insect_msgs/msg/AeroLoads')
    names = schemas.definition_names(text)
    assert names == ['insect_msgs/WingLoads', 'insect_msgs/LoadComponents',
                     'geometry_msgs/Vector3', 'std_msgs/Header', 'builtin_interfaces/Time']
    msg = AeroLoads()
    msg.header.stamp.sec = 3
    msg.step_index = 77
    msg.left.rotational.moment_nm.y = 4.5
    msg.total.added_mass.force_n.z = -1.0
    msg.moment_y_nd = 0.125
    decoded = _decode('insect_msgs/msg/AeroLoads', serialize_message(msg))
    assert decoded.step_index == 77 and decoded.header.stamp.sec == 3
    assert decoded.left.rotational.moment_nm.y == 4.5
    assert decoded.total.added_mass.force_n.z == -1.0
    assert decoded.moment_y_nd == 0.125


def test_every_project_message_expands_and_parses():
    _insect_msgs()
    from pathlib import Path
    share = schemas.msg_file(schemas.TypeName('insect_msgs', 'BodyState')).parent
    for path in sorted(Path(share).glob('*.msg')):
        type_name = f'insect_msgs/msg/{path.stem}'
        text = schemas.full_definition(type_name)
        names = schemas.definition_names(text)
        assert len(names) == len(set(names)), type_name
        generate_dynamic(type_name, text)  # raises on anything it cannot parse


def test_header_first_and_clock_have_a_stamp_at_the_start():
    assert schemas.stamp_at_start('geometry_msgs/msg/WrenchStamped')
    assert schemas.stamp_at_start('rosgraph_msgs/msg/Clock')
    assert not schemas.stamp_at_start('std_msgs/msg/String')


def test_unknown_types_are_clear_errors():
    with pytest.raises(schemas.SchemaError, match='no_such_pkg'):
        schemas.full_definition('no_such_pkg/msg/Thing')
    with pytest.raises(schemas.SchemaError, match='NoSuchType'):
        schemas.full_definition('std_msgs/msg/NoSuchType')
    with pytest.raises(schemas.SchemaError, match='not a message type name'):
        schemas.full_definition('justaname')


def test_qos_metadata_round_trip_and_policies():
    offered = [QosValues(history='keep_last', depth=7, durability='transient_local',
                         deadline_ns=1_500_000_000)]
    text = profiles_to_yaml(offered)
    assert 'reliability: reliable' in text and 'sec: 2147483647' in text  # infinite lifespan
    assert profiles_from_yaml(text) == offered
    # Humble-era integer policies are read too.
    old = profiles_from_yaml('- {history: 1, depth: 5, reliability: 2, durability: 2, '
                             'liveliness: 1}')
    assert (old[0].history, old[0].reliability, old[0].durability) == (
        'keep_last', 'best_effort', 'volatile')
    sub = recording_qos(offered + [QosValues(reliability='best_effort')])
    assert (sub.history, sub.reliability, sub.durability) == ('keep_all', 'best_effort',
                                                              'volatile')
    assert recording_qos(offered).durability == 'transient_local'
    pub = playback_qos(offered)
    assert (pub.history, pub.reliability, pub.durability) == ('keep_all', 'reliable',
                                                              'transient_local')
    with pytest.raises(ValueError, match='reliability'):
        profiles_from_yaml('- {reliability: sometimes}')


def test_stamp_of_a_tf_message_is_its_first_transforms():
    """tf2_msgs/TFMessage has no header of its own: the recorder logs it at its first transform's
    stamp (deterministic), not at the latest /clock it happened to have received."""
    from geometry_msgs.msg import TransformStamped
    from rclpy.serialization import serialize_message
    from tf2_msgs.msg import TFMessage

    from insect_sim.nodes.recorder_node import cdr_stamp_ns
    assert schemas.stamp_in_first_element('tf2_msgs/msg/TFMessage')
    assert not schemas.stamp_at_start('tf2_msgs/msg/TFMessage')
    assert not schemas.stamp_in_first_element('geometry_msgs/msg/WrenchStamped')
    assert not schemas.stamp_in_first_element('std_msgs/msg/Float64MultiArray')
    first, second = TransformStamped(), TransformStamped()
    first.header.stamp.sec, first.header.stamp.nanosec = 3, 250_000_000
    first.header.frame_id, first.child_frame_id = 'base_link', 'right_wing_root'
    second.header.stamp.sec = 9
    data = serialize_message(TFMessage(transforms=[first, second]))
    assert cdr_stamp_ns(data, in_first_element=True) == 3_250_000_000
    assert cdr_stamp_ns(serialize_message(TFMessage()), in_first_element=True) is None
