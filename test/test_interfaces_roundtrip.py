"""Every insect_msgs interface survives a round trip between two processes over Fast DDS.

A second process (this file run as a script with ``--serve``) echoes each message type from
``/roundtrip/in/<Type>`` to ``/roundtrip/out/<Type>`` and serves InjectDisturbance, answering
with the request it received as JSON. The test fills every field of every message (nested
messages, fixed arrays and sequences included) with a distinct non-default value, sends it, and
compares the echo field by field, recursively, from the types' own introspection
(``get_fields_and_field_types`` / ``SLOT_TYPES``), so a field added later is covered too.
"""
import argparse
import importlib
import json
import math
import sys
import time

import pytest

PACKAGE = 'insect_msgs'
EXPECTED_MESSAGES = {
    'AeroLoads', 'BodyState', 'DisturbanceEvent', 'Eigenmode', 'LoadComponents',
    'ClosedLoopReport', 'FlightControl', 'StabilityReport', 'WingKinematics', 'WingLoads', 'WingState',
}
SERVICE = '/roundtrip/inject_disturbance'
TIMEOUT_S = 600.0     # a hang guard, never a speed requirement


def interface_names(kind: str) -> list[str]:
    """Names of the package's interfaces of a kind ('msg' or 'srv'), from the ament index."""
    from ament_index_python.packages import get_resource
    content, _ = get_resource('rosidl_interfaces', PACKAGE)
    names = {line.split('/')[1].rsplit('.', 1)[0]
             for line in content.splitlines() if line.startswith(kind + '/')}
    return sorted(names)


def message_class(name: str, kind: str = 'msg'):
    return getattr(importlib.import_module(f'{PACKAGE}.{kind}'), name)


def reliable_qos():
    """Reliable and transient-local: each message is published once, as soon as the writer has
    matched the reader; the reader may match the writer a moment later, and a volatile reader
    then never gets what was written before (Fast DDS sends a GAP for it: eProsima/Fast-DDS
    PR 532, issue 2641). This failed the test under load; the writer's history closes the gap."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


# --- Generic filling and comparison -------------------------------------------------------------

class Counter:
    def __init__(self):
        self.n = 0

    def __call__(self) -> int:
        self.n += 1
        return self.n


def _type_class(namespaced):
    module = importlib.import_module('.'.join(namespaced.namespaces))
    return getattr(module, namespaced.name)


def _basic_value(typename: str, n: int):
    if typename in ('float', 'double', 'long double'):
        return n + 0.25  # exact in binary, distinct for every field
    if typename == 'boolean':
        return True  # the default is False
    if typename in ('int8', 'uint8', 'char', 'byte', 'octet'):
        return 1 + n % 100
    if typename in ('int16', 'uint16'):
        return 1000 + n
    if typename in ('int32', 'uint32'):
        return 100_000 + n
    if typename in ('int64', 'uint64'):
        return 2**40 + n  # needs all 64 bits' width to survive
    raise TypeError(f'no test value for basic type {typename}')


def _value(slot_type, counter: Counter):
    from rosidl_parser import definition as d
    if isinstance(slot_type, d.NamespacedType):
        msg = _type_class(slot_type)()
        fill(msg, counter)
        return msg
    if isinstance(slot_type, d.AbstractGenericString):
        return f'value-{counter()}-µ'
    if isinstance(slot_type, d.BasicType):
        return _basic_value(slot_type.typename, counter())
    if isinstance(slot_type, d.Array):
        return [_value(slot_type.value_type, counter) for _ in range(slot_type.size)]
    if isinstance(slot_type, d.AbstractSequence):
        size = 3
        if isinstance(slot_type, d.BoundedSequence):
            size = min(size, slot_type.maximum_size)
        return [_value(slot_type.value_type, counter) for _ in range(size)]
    raise TypeError(f'no test value for {slot_type!r}')


def fill(msg, counter: Counter | None = None):
    """Set every field of msg (recursively) to a distinct non-default value; returns msg."""
    counter = counter or Counter()
    for name, slot_type in zip(msg.get_fields_and_field_types(), msg.SLOT_TYPES):
        setattr(msg, name, _value(slot_type, counter))
    return msg


def _is_message(value) -> bool:
    return hasattr(value, 'get_fields_and_field_types')


def _same_leaf(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


def differences(a, b, path: str = '') -> list[str]:
    """Every field path at which messages a and b differ (NaN equals NaN)."""
    if _is_message(a) or _is_message(b):
        if type(a) is not type(b):
            return [f'{path or "."}: {type(a).__name__} != {type(b).__name__}']
        found = []
        for name in a.get_fields_and_field_types():
            found += differences(getattr(a, name), getattr(b, name), f'{path}.{name}')
        return found
    if not isinstance(a, (str, bytes)) and hasattr(a, '__len__'):
        a, b = list(a), list(b)
        if len(a) != len(b):
            return [f'{path}: length {len(a)} != {len(b)}']
        found = []
        for i, (x, y) in enumerate(zip(a, b)):
            found += differences(_plain(x), _plain(y), f'{path}[{i}]')
        return found
    return [] if _same_leaf(_plain(a), _plain(b)) else [f'{path}: {a!r} != {b!r}']


def _plain(value):
    """numpy scalars from fixed arrays as Python numbers."""
    return value.item() if hasattr(value, 'item') and not _is_message(value) else value


def leaves(msg, path: str = '') -> list[tuple[str, object]]:
    """(path, value) of every leaf field of msg; array elements count one by one."""
    if _is_message(msg):
        return [leaf for name in msg.get_fields_and_field_types()
                for leaf in leaves(getattr(msg, name), f'{path}.{name}')]
    if not isinstance(msg, (str, bytes)) and hasattr(msg, '__len__'):
        return [leaf for i, x in enumerate(msg) for leaf in leaves(x, f'{path}[{i}]')]
    return [(path, _plain(msg))]


# --- The second process -----------------------------------------------------------------------

def serve() -> int:
    """Echo every insect_msgs message type and serve InjectDisturbance until terminated."""
    import rclpy
    from rclpy.executors import ExternalShutdownException

    def answer(request, response):
        response.accepted = True
        response.message = json.dumps({
            'names': list(request.names), 'values': list(request.values),
            'at_step': request.at_step, 'description': request.description})
        response.event_id = 1000 + len(request.names)
        response.effective_step = request.at_step + 1
        return response

    try:
        with rclpy.init():
            node = rclpy.create_node('insect_msgs_roundtrip_echo')
            for name in interface_names('msg'):
                cls = message_class(name)
                pub = node.create_publisher(cls, f'/roundtrip/out/{name}', reliable_qos())
                node.create_subscription(cls, f'/roundtrip/in/{name}', pub.publish,
                                         reliable_qos())
            node.create_service(message_class('InjectDisturbance', 'srv'), SERVICE, answer)
            print(f'READY rmw={rclpy.get_rmw_implementation_identifier()}', flush=True)
            rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    return 0


# --- Tests ------------------------------------------------------------------------------------

def test_interfaces_are_the_agreed_set():
    assert set(interface_names('msg')) == EXPECTED_MESSAGES
    assert interface_names('srv') == ['InjectDisturbance']


def test_filler_sets_every_leaf_to_a_non_default_value():
    # Guards the round trip below: a field that came back as its default would go unnoticed.
    for name in interface_names('msg'):
        # Our interfaces declare no default values, so a default leaf is 0, 0.0, '' or False.
        unset = [path for path, value in leaves(fill(message_class(name)())) if not value]
        assert unset == [], name


def test_constants():
    msg = importlib.import_module(f'{PACKAGE}.msg')
    assert msg.Eigenmode.KIND_UNSTABLE_OSCILLATORY == 'unstable_oscillatory'
    assert {msg.Eigenmode.KIND_STABLE_OSCILLATORY, msg.Eigenmode.KIND_FAST_SUBSIDENCE,
            msg.Eigenmode.KIND_SLOW_SUBSIDENCE, msg.Eigenmode.KIND_DIVERGENCE} == {
        'stable_oscillatory', 'fast_subsidence', 'slow_subsidence', 'divergence'}
    assert (msg.StabilityReport.SOURCE_DERIVATIVES, msg.StabilityReport.SOURCE_IDENTIFIED,
            msg.StabilityReport.SOURCE_PAPER) == (0, 1, 2)
    assert len(msg.StabilityReport().a_matrix_nd) == 16
    assert len(msg.Eigenmode().eigenvector_phase_deg) == 4


@pytest.fixture
def echo_server(child_process):
    child = child_process(__file__, '--serve')
    rmw = child.wait_for_line(r'READY rmw=(\S+)', timeout_s=TIMEOUT_S).group(1)
    assert rmw == 'rmw_fastrtps_cpp'
    yield child
    assert child.stop() == 0, child.output()


def test_every_message_and_the_service_round_trip(ros_context, echo_server, wait_until):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    assert rclpy.get_rmw_implementation_identifier() == 'rmw_fastrtps_cpp'
    node = rclpy.create_node('insect_msgs_roundtrip_test', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    spin = lambda: executor.spin_once(timeout_sec=0.05)  # noqa: E731

    names = interface_names('msg')
    publishers, received = {}, {name: [] for name in names}
    for name in names:
        cls = message_class(name)
        publishers[name] = node.create_publisher(cls, f'/roundtrip/in/{name}', reliable_qos())
        node.create_subscription(cls, f'/roundtrip/out/{name}', received[name].append,
                                 reliable_qos())
    wait_until(lambda: all(publishers[n].get_subscription_count() >= 1
                           and node.count_publishers(f'/roundtrip/out/{n}') >= 1
                           for n in names),
               TIMEOUT_S, 'the echo process to match every topic', poll=spin)

    sent = {name: fill(message_class(name)()) for name in names}
    # Not-a-number and infinities must survive too (Eigenmode.period_s is NaN for real roots).
    sent['Eigenmode'].period_s = math.nan
    sent['StabilityReport'].modes[1].time_to_double_or_half_s = math.inf
    sent['StabilityReport'].fit_quality = -math.inf
    for name in names:
        publishers[name].publish(sent[name])
    wait_until(lambda: all(received.values()), TIMEOUT_S,
               'an echo of every message type', poll=spin)

    for name in names:
        assert len(received[name]) == 1, name
        assert differences(sent[name], received[name][0]) == [], name
    # The nested layouts really were exercised.
    assert len(received['StabilityReport'][0].modes) == 3
    assert received['AeroLoads'][0].left.added_mass.moment_nm.y == \
        sent['AeroLoads'].left.added_mass.moment_nm.y

    srv = message_class('InjectDisturbance', 'srv')
    client = node.create_client(srv, SERVICE)
    deadline = time.monotonic() + TIMEOUT_S
    while not client.wait_for_service(timeout_sec=0.1):
        assert time.monotonic() < deadline, f'{SERVICE} not available within {TIMEOUT_S} s'
    request = fill(srv.Request())
    request.names = ['du_nd', 'dq_nd', 'impulse_m_n_m_s']
    request.values = [0.125, -2.5e-3, 1.0e-9]
    future = client.call_async(request)
    wait_until(future.done, TIMEOUT_S, 'the InjectDisturbance response', poll=spin)
    response = future.result()
    assert response.accepted is True
    assert json.loads(response.message) == {
        'names': request.names, 'values': list(request.values),
        'at_step': request.at_step, 'description': request.description}
    assert response.event_id == 1000 + 3
    assert response.effective_step == request.at_step + 1
    executor.shutdown()
    node.destroy_node()


if __name__ == '__main__':
    parser = argparse.ArgumentParser(description='echo side of the round-trip test')
    parser.add_argument('--serve', action='store_true', required=True)
    parser.parse_args()
    sys.exit(serve())
