"""Exact CDR bytes of any ROS 2 message object: what a publisher sends and rosbag2 records.

``rclpy.serialization.serialize_message`` returns a buffer of Fast DDS's *estimated* size, with the
alignment gaps and the tail unwritten (allocator garbage); a bag must hold the bytes a subscriber
receives instead. :func:`serialize` walks the message's ``SLOT_TYPES`` (its rosidl definition) and
writes plain little-endian CDR (XCDR1) after the ``00 01 00 00`` encapsulation header:

- every primitive aligned to its own size (at most 8), counted from the end of the header, gaps zero;
- a string: uint32 length including the NUL, the UTF-8 bytes, the NUL;
- a sequence: uint32 count, then its elements; a fixed array: its elements only;
- nothing after the last field (no trailing padding); an empty message is one zero byte.

No rclpy import: the message object carries its own definition. Wide strings are not supported.
"""

from __future__ import annotations

import struct
from typing import Any

__all__ = ["serialize"]

_HEADER = b"\x00\x01\x00\x00"
_PRIMITIVES = {
    "boolean": "?", "octet": "B", "byte": "B", "char": "B", "uint8": "B", "int8": "b",
    "uint16": "H", "int16": "h", "uint32": "I", "int32": "i", "uint64": "Q", "int64": "q",
    "float": "f", "double": "d", "float32": "f", "float64": "d", "long double": "d",
}


class _Buffer:
    def __init__(self) -> None:
        self.data = bytearray(_HEADER)

    def align(self, size: int) -> None:
        self.data += bytes(-(len(self.data) - len(_HEADER)) % size)

    def primitives(self, code: str, values: Any) -> None:
        count = len(values)
        if not count:
            return
        size = struct.calcsize(code)
        self.align(size)
        if code == "B" and isinstance(values, (bytes, bytearray)):
            self.data += values
            return
        self.data += struct.pack(f"<{count}{code}", *(_plain(code, v) for v in values))

    def string(self, text: str) -> None:
        data = str(text).encode("utf-8").split(b"\0", 1)[0] + b"\0"  # rclpy keeps a C string
        self.align(4)
        self.data += struct.pack("<I", len(data)) + data


def _plain(code: str, value: Any) -> Any:
    """A byte/char value as rclpy holds it (bytes of length 1, or a 1-character str) as an integer."""
    if code == "B" and isinstance(value, (bytes, bytearray)):
        return value[0]
    if code == "B" and isinstance(value, str):
        return ord(value)
    return value


def _write(buf: _Buffer, slot_type: Any, value: Any) -> None:
    kind = type(slot_type).__name__
    if kind == "BasicType":
        buf.primitives(_PRIMITIVES[slot_type.typename], (value,))
    elif kind in ("UnboundedString", "BoundedString"):
        buf.string(value)
    elif kind == "NamespacedType":
        _write_message(buf, value)
    elif kind in ("UnboundedSequence", "BoundedSequence", "Array"):
        if kind != "Array":
            buf.align(4)
            buf.data += struct.pack("<I", len(value))
        element = slot_type.value_type
        if type(element).__name__ == "BasicType":
            buf.primitives(_PRIMITIVES[element.typename], value)
        else:
            for item in value:
                _write(buf, element, item)
    else:
        raise TypeError(f"cannot serialize a field of type {kind} (wide strings are not supported)")


def _write_message(buf: _Buffer, msg: Any) -> None:
    slots = [s for s in type(msg).__slots__ if s != "_check_fields"]
    if not slots:  # an empty message holds rosidl's placeholder uint8 'structure_needs_at_least_one_member'
        buf.data += b"\0"
        return
    for slot_type, slot in zip(type(msg).SLOT_TYPES, slots, strict=True):
        _write(buf, slot_type, getattr(msg, slot))


def serialize(msg: Any) -> bytes:
    """CDR of a ROS 2 message object at its exact size (module docstring)."""
    buf = _Buffer()
    _write_message(buf, msg)
    return bytes(buf.data)
