"""Byte-identical messages: the CDR of a message with its alignment padding set to zero.

Why: the serializer of the ROS middleware (Fast CDR under rmw_fastrtps) skips the alignment
gaps without writing them (CDR aligns each primitive to its size, up to 8 bytes, counted from
the end of the 4-byte encapsulation header): the gaps keep whatever the buffer held before. A
DataWriter serializes into payloads of a pool that it reuses, and which payload it reuses
depends on timing (which ones the readers have acknowledged), so two identical runs put
different stale bytes into the gaps of a message whose layout varies (e.g. after a
``StabilityReport``'s ``Eigenmode.kind`` strings, or its ``bool`` fields). Publishing the
bytes of :func:`serialize_canonical` instead (``publisher.publish(bytes)`` sends them as they
are) makes the bytes on the bus, and so in a bag, a function of the message alone.

No rclpy import here: :func:`canonical_cdr` walks the message's rosidl type description
(``SLOT_TYPES``); :func:`serialize_canonical` takes the serializer as an argument.
"""

from __future__ import annotations

import importlib
import struct

from rosidl_parser.definition import (AbstractNestedType, AbstractString,
                                      AbstractWString, Array, BasicType, NamespacedType)

#: encapsulation identifiers of plain CDR (XCDR1), big and little endian: 8-byte alignment
PLAIN_CDR = {b"\x00\x00": ">", b"\x00\x01": "<"}
_SIZES = {"boolean": 1, "octet": 1, "char": 1, "uint8": 1, "int8": 1, "int16": 2, "uint16": 2,
          "wchar": 2, "int32": 4, "uint32": 4, "float": 4, "int64": 8, "uint64": 8, "double": 8,
          "long double": 16}


class CdrLayoutError(ValueError):
    """The bytes do not follow the message type's CDR layout."""


def _message_class(t: NamespacedType):
    return getattr(importlib.import_module(".".join(t.namespaces)), t.name)


class _Walker:
    def __init__(self, data: bytearray, endian: str):
        self.data = data
        self.endian = endian
        self.pos = 4                       # after the encapsulation header

    def align(self, size: int) -> None:
        gap = (-(self.pos - 4)) % min(size, 8)
        end = self.pos + gap
        if end > len(self.data):
            raise CdrLayoutError(f"the data end inside an alignment gap at byte {self.pos}")
        self.data[self.pos:end] = bytes(gap)
        self.pos = end

    def skip(self, n: int) -> None:
        if self.pos + n > len(self.data):
            raise CdrLayoutError(f"the data end at byte {len(self.data)}, {n} bytes needed at {self.pos}")
        self.pos += n

    def uint32(self) -> int:
        self.align(4)
        self.skip(4)
        return struct.unpack_from(self.endian + "I", self.data, self.pos - 4)[0]

    def value(self, t) -> None:
        if isinstance(t, BasicType):
            size = _SIZES[t.typename]
            self.align(size)
            self.skip(size)
        elif isinstance(t, AbstractWString):
            raise CdrLayoutError("wstring fields are not supported")
        elif isinstance(t, AbstractString):
            self.skip(self.uint32())       # length includes the terminating NUL
        elif isinstance(t, NamespacedType):
            self.struct(_message_class(t))
        elif isinstance(t, AbstractNestedType):
            count = t.size if isinstance(t, Array) else self.uint32()
            if isinstance(t.value_type, BasicType):
                # a primitive array is one aligned block (aligned even when empty)
                size = _SIZES[t.value_type.typename]
                self.align(size)
                self.skip(size * count)
            else:
                for _ in range(count):
                    self.value(t.value_type)
        else:
            raise CdrLayoutError(f"unsupported field type {t!r}")

    def struct(self, cls) -> None:
        for t in cls.SLOT_TYPES:
            self.value(t)


def canonical_cdr(data: bytes, msg_class) -> bytes:
    """``data`` (the CDR of one ``msg_class`` message) with every alignment gap and the bytes
    after the last field zeroed; the values are unchanged."""
    header = bytes(data[:2])
    if header not in PLAIN_CDR:
        raise CdrLayoutError(f"encapsulation {header.hex()} is not plain CDR")
    out = bytearray(data)
    walker = _Walker(out, PLAIN_CDR[header])
    walker.struct(msg_class)
    if len(out) - walker.pos > 7:
        raise CdrLayoutError(f"{len(out) - walker.pos} bytes after the last field of {msg_class.__name__}")
    out[walker.pos:] = bytes(len(out) - walker.pos)
    return bytes(out)


def serialize_canonical(msg, serialize) -> bytes:
    """``serialize(msg)`` (rclpy.serialization.serialize_message) with zeroed padding."""
    return canonical_cdr(serialize(msg), type(msg))
