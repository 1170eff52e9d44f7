"""Decoding a bag's messages from the bag's own ``ros2msg`` schemas (``mcap_ros2``'s dynamic
decoder: no rclpy, no ROS install), with the errors of bad input as :class:`BagError` naming the
file, the topic and the reason."""
from __future__ import annotations

import contextlib
import io
import struct

from insect_sim.recording.bag_io import BagError, BagReader


def topic_decoder(bag: BagReader, topic: str, expected_type: str | None = None):
    """A function ``bytes -> message`` for ``topic``; BagError if the topic has another type than
    ``expected_type`` or its schema does not parse."""
    from mcap_ros2._dynamic import generate_dynamic
    from mcap_ros2._vendor.rosidl_adapter.parser import InvalidSpecification

    info = bag.topics[topic]
    if expected_type is not None and info.type_name != expected_type:
        raise BagError(f"{bag.path}: topic {topic} has type {info.type_name}, expected {expected_type}")
    try:
        # the schema parser prints its own complaint to stderr; the BagError says it
        with contextlib.redirect_stderr(io.StringIO()):
            return generate_dynamic(info.type_name, info.definition)[info.type_name]
    except (InvalidSpecification, ValueError, KeyError) as exc:   # the rosidl parser's errors
        reason = " ".join(str(exc).split())
        raise BagError(f"{bag.path}: cannot parse the schema of {topic} ({info.type_name}): {reason}") from exc


def decode(bag: BagReader, decoder, data: bytes, order: int, topic: str, type_name: str):
    """``decoder(data)``; BagError naming the message (its position ``order`` in the file) if the
    bytes do not fit the schema."""
    try:
        return decoder(data)
    except (struct.error, ValueError, IndexError) as exc:
        raise BagError(f"{bag.path}: message {order} on {topic} does not decode as "
                       f"{type_name}: {type(exc).__name__}: {' '.join(str(exc).split())}") from exc


def topics_of_type(bag: BagReader, type_name: str) -> list[str]:
    """The bag's topics of one message type, sorted."""
    return sorted(t for t, info in bag.topics.items() if info.type_name == type_name)
