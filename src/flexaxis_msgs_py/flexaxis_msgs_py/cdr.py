"""CDR codec for the two servo-rate messages: setpoints (JointTrajectory) and encoder samples (JointState).

At 1 kHz, building rclpy message objects and converting them to C costs most of the CPU; nodes publish
and receive these two shapes as serialized bytes instead (``publisher.publish(bytes)``, subscriptions
with ``raw=True``). The bytes are what a Fast DDS publisher sends for the message:

- a 4-byte encapsulation header ``00 01 00 00`` (CDR, little endian; ``00 00`` is big endian, which
  the decoder also reads), then plain CDR (XCDR1) with alignment counted from the end of that header;
- every primitive is aligned to its own size (int32/uint32 to 4, float64 to 8);
- a string is a uint32 length that includes the terminating NUL, then the UTF-8 bytes and the NUL;
- a sequence is a uint32 count, then its elements; an empty float64 sequence adds no padding.

The encoder writes the exact serialized size, with zeros in the alignment gaps: the bytes a Fast DDS
publisher sends for the message and rosbag2 records (``serialize_message`` returns a buffer of Fast
DDS's *estimated* size instead, 4-8 bytes longer, with the gaps and that tail left unwritten; readers
such as rosbags refuse that length). The decoder ignores trailing bytes.

Decoded fields go through :mod:`flexaxis_msgs_py.checks` exactly as :mod:`flexaxis_msgs_py.convert`
does, so a decoded sample equals ``convert.*_from_msg`` of the deserialized message, and bad content
raises the same :class:`ContractError` text. Truncated or malformed bytes raise :class:`ContractError`
naming the field the data ended in.
"""

from __future__ import annotations

import functools
import struct
from collections.abc import Sequence

import numpy as np

from flexaxis_msgs_py.checks import ContractError, finite_vector, joint_names
from flexaxis_msgs_py.convert import EncoderSample, Setpoint
from flexaxis_msgs_py.stamps import MAX_NS, NS_PER_S, from_ns

__all__ = [
    "JointStateEncoder",
    "SetpointEncoder",
    "decode_joint_state",
    "decode_setpoint",
    "encode_joint_state",
    "encode_setpoint",
]

_CDR_LE = b"\x00\x01\x00\x00"
_HEADER_SIZE = 4
_STAMP_LE = struct.Struct("<iI")
_F64_LE = np.dtype("<f8")
_EMPTY = np.zeros(0)


def _pad(offset: int, size: int) -> int:
    """Padding that aligns payload ``offset`` to ``size`` (CDR aligns each primitive to its own size)."""
    return -offset % size


def _stamp_fields(stamp_ns: int) -> tuple[int, int]:
    """(sec, nanosec) of a stamp; out-of-range stamps raise the ValueError of :func:`stamps.from_ns`."""
    if not 0 <= stamp_ns <= MAX_NS:
        from_ns(stamp_ns)
    return divmod(int(stamp_ns), NS_PER_S)


def _cdr_string(text: str) -> bytes:
    """UTF-8 bytes as rclpy stores a string: cut at the first NUL (a C string), then NUL-terminated."""
    return str(text).encode("utf-8").split(b"\0", 1)[0] + b"\0"


class _Layout:
    """The constant bytes of one message shape, between its variable slots (the stamp, float64 arrays).

    Built field by field in message order. ``offset`` is the CDR payload offset of the bytes laid out.
    """

    def __init__(self) -> None:
        self.chunks: list[bytes] = []
        self._chunk = bytearray(_CDR_LE)
        self.offset = 0

    def _align(self, size: int) -> None:
        gap = _pad(self.offset, size)
        self._chunk += bytes(gap)
        self.offset += gap

    def _write(self, data: bytes) -> None:
        self._chunk += data
        self.offset += len(data)

    def _slot(self, size: int) -> None:
        self.chunks.append(bytes(self._chunk))
        self._chunk = bytearray()
        self.offset += size

    def u32(self, value: int) -> None:
        self._align(4)
        self._write(struct.pack("<I", value))

    def string(self, text: str) -> None:
        data = _cdr_string(text)
        self.u32(len(data))
        self._write(data)

    def stamp_slot(self) -> None:
        """builtin_interfaces/Time: int32 sec, uint32 nanosec, filled in per message."""
        self._align(4)
        self._slot(8)

    def duration_zero(self) -> None:
        """builtin_interfaces/Duration of 0 s."""
        self.u32(0)
        self.u32(0)

    def f64_slot(self, count: int) -> None:
        """A float64 sequence of ``count`` values, filled in per message (an empty slot if 0)."""
        self.u32(count)
        if count:
            self._align(8)
        self._slot(8 * count)

    def empty_f64s(self) -> None:
        """A float64 sequence that is always empty: no slot, no padding."""
        self.u32(0)

    def finish(self) -> tuple[bytes, ...]:
        """Constant chunks around the slots (the last one ends the message: no trailing padding)."""
        return (*self.chunks, bytes(self._chunk))


def _header_and_names(layout: _Layout, names: tuple[str, ...]) -> None:
    """std_msgs/Header (stamp slot, empty frame_id), then the joint-name sequence."""
    layout.stamp_slot()
    layout.string("")
    layout.u32(len(names))
    for name in names:
        layout.string(name)


@functools.lru_cache(maxsize=64)
def _setpoint_chunks(names: tuple[str, ...], counts: tuple[int, int, int]) -> tuple[bytes, ...]:
    """JointTrajectory: header, joint_names, one point (positions, velocities, accelerations, no effort)."""
    layout = _Layout()
    _header_and_names(layout, names)
    layout.u32(1)
    for count in counts:
        layout.f64_slot(count)
    layout.empty_f64s()  # effort
    layout.duration_zero()  # time_from_start
    return layout.finish()


@functools.lru_cache(maxsize=64)
def _joint_state_chunks(names: tuple[str, ...], counts: tuple[int, int]) -> tuple[bytes, ...]:
    """JointState: header, name, position, velocity, effort (empty)."""
    layout = _Layout()
    _header_and_names(layout, names)
    for count in counts:
        layout.f64_slot(count)
    layout.empty_f64s()  # effort
    return layout.finish()


def _f64(field: str, values: Sequence[float] | np.ndarray) -> np.ndarray:
    array = np.asarray(values, dtype=_F64_LE)
    if array.ndim != 1:
        raise ValueError(f"{field} must be a 1-D sequence of numbers, got shape {array.shape}")
    return array


class SetpointEncoder:
    """Setpoints for a fixed joint-name list: the exact CDR of ``convert.setpoint_to_msg``'s message.

    The constant bytes (header, names, counts, padding) are laid out once; vectors of other lengths than
    the names are written as given, like setpoint_to_msg does (the decoder refuses them).
    """

    def __init__(self, joint_names: Sequence[str]) -> None:
        self.joint_names = tuple(joint_names)
        self._n = len(self.joint_names)
        self._chunks = _setpoint_chunks(self.joint_names, (self._n,) * 3)

    def encode(
        self,
        stamp_ns: int,
        position: Sequence[float] | np.ndarray,
        velocity: Sequence[float] | np.ndarray,
        acceleration: Sequence[float] | np.ndarray,
    ) -> bytes:
        """JointTrajectory CDR: header.stamp = stamp, one point, empty effort, time_from_start 0."""
        sec, nanosec = _stamp_fields(stamp_ns)
        p, v, a = _f64("position", position), _f64("velocity", velocity), _f64("acceleration", acceleration)
        c = self._chunks
        if not p.size == v.size == a.size == self._n:
            c = _setpoint_chunks(self.joint_names, (p.size, v.size, a.size))
        stamp = _STAMP_LE.pack(sec, nanosec)
        return b"".join((c[0], stamp, c[1], p.tobytes(), c[2], v.tobytes(), c[3], a.tobytes(), c[4]))


class JointStateEncoder:
    """Encoder samples for a fixed joint-name list: the exact CDR of ``convert.encoder_to_msg``'s message."""

    def __init__(self, names: Sequence[str]) -> None:
        self.joint_names = tuple(names)
        n = len(self.joint_names)
        self._chunks = {counts: _joint_state_chunks(self.joint_names, counts) for counts in ((n, n), (n, 0))}

    def encode(
        self,
        stamp_ns: int,
        position: Sequence[float] | np.ndarray,
        velocity: Sequence[float] | np.ndarray | None = None,
    ) -> bytes:
        """JointState CDR: header.stamp = stamp, empty effort, empty velocity when None."""
        sec, nanosec = _stamp_fields(stamp_ns)
        p = _f64("position", position)
        v = _EMPTY if velocity is None else _f64("velocity", velocity)
        counts = (p.size, v.size)
        c = self._chunks.get(counts) or _joint_state_chunks(self.joint_names, counts)
        return b"".join((c[0], _STAMP_LE.pack(sec, nanosec), c[1], p.tobytes(), c[2], v.tobytes(), c[3]))


_setpoint_encoder = functools.lru_cache(maxsize=64)(SetpointEncoder)
_joint_state_encoder = functools.lru_cache(maxsize=64)(JointStateEncoder)


def encode_setpoint(
    stamp_ns: int,
    joint_names: Sequence[str],
    position: Sequence[float] | np.ndarray,
    velocity: Sequence[float] | np.ndarray,
    acceleration: Sequence[float] | np.ndarray,
) -> bytes:
    """CDR of ``setpoint_to_msg(Setpoint(...))``; see :meth:`SetpointEncoder.encode`."""
    return _setpoint_encoder(tuple(joint_names)).encode(stamp_ns, position, velocity, acceleration)


def encode_joint_state(
    stamp_ns: int,
    names: Sequence[str],
    position: Sequence[float] | np.ndarray,
    velocity: Sequence[float] | np.ndarray | None = None,
) -> bytes:
    """CDR of ``encoder_to_msg(EncoderSample(...))``; see :meth:`JointStateEncoder.encode`."""
    return _joint_state_encoder(tuple(names)).encode(stamp_ns, position, velocity)


class _Reader:
    """Bounds-checked CDR reader over a private copy of the data.

    ``pos`` is absolute; the payload starts after the 4-byte header, so 4-alignment is the same in both
    frames and 8-alignment is taken relative to the payload. float64 sequences are slices of one float64
    view of the payload, so they are writable and independent of the caller's buffer.
    """

    __slots__ = ("data", "pos", "size", "_u32", "_stamp", "_doubles")

    def __init__(self, data: bytes | bytearray | memoryview) -> None:
        self.data = bytearray(data)
        self.size = size = len(self.data)
        if size < _HEADER_SIZE:
            raise ContractError(f"CDR data has {size} bytes, fewer than the {_HEADER_SIZE}-byte encapsulation header")
        if self.data[0] or self.data[1] > 1:
            raise ContractError(
                "CDR encapsulation must be 00 01 (little endian) or 00 00 (big endian), "
                f"got {self.data[:2].hex(' ')}"
            )
        self._u32, self._stamp, f64 = _BYTE_ORDERS[self.data[1]]
        self._doubles = np.frombuffer(self.data, f64, (size - _HEADER_SIZE) // 8, _HEADER_SIZE)
        self.pos = _HEADER_SIZE

    def _truncated(self, pos: int, size: int, field: str, index: int | None = None) -> ContractError:
        where = field if index is None else f"{field}[{index}]"
        return ContractError(f"CDR data ends inside {where}: {size} bytes needed at offset {pos}, {self.size} present")

    def u32(self, field: str, index: int | None = None) -> int:
        pos = self.pos + (-self.pos % 4)
        if pos + 4 > self.size:
            raise self._truncated(pos, 4, field, index)
        self.pos = pos + 4
        return self._u32(self.data, pos)[0]

    def stamp_ns(self, field: str) -> int:
        """builtin_interfaces/Time (int32 sec, uint32 nanosec) in integer nanoseconds, as stamps.to_ns."""
        pos = self.pos + (-self.pos % 4)
        if pos + 8 > self.size:
            raise self._truncated(pos, 8, field)
        self.pos = pos + 8
        sec, nanosec = self._stamp(self.data, pos)
        return sec * NS_PER_S + nanosec

    def skip_duration(self, field: str) -> None:
        """builtin_interfaces/Duration (int32 sec, uint32 nanosec)."""
        pos = self.pos + (-self.pos % 4)
        if pos + 8 > self.size:
            raise self._truncated(pos, 8, field)
        self.pos = pos + 8

    def string(self, field: str, index: int | None = None) -> str:
        """A string as rclpy reads it: without its NUL, cut at an embedded NUL, invalid UTF-8 replaced."""
        length = self.u32(field, index)
        pos = self.pos
        if pos + length > self.size:
            raise self._truncated(pos, length, field, index)
        self.pos = pos + length
        raw = self.data[pos : pos + length]
        end = raw.find(0)
        return (raw if end < 0 else raw[:end]).decode("utf-8", "replace")

    def strings(self, field: str) -> list[str]:
        return [self.string(field, i) for i in range(self.u32(field))]

    def f64s(self, field: str) -> np.ndarray:
        """A float64 sequence (a writable view of the private copy)."""
        count = self.u32(field)
        if not count:
            return _EMPTY
        pos = self.pos + (_HEADER_SIZE - self.pos) % 8
        if pos + 8 * count > self.size:
            raise self._truncated(pos, 8 * count, field)
        self.pos = pos + 8 * count
        start = (pos - _HEADER_SIZE) >> 3
        return self._doubles[start : start + count]

    def frame_and_names(self, memo: list[tuple[bytes, list[str]] | None], names_field: str) -> list[str]:
        """header.frame_id (skipped), then a joint-name list.

        ``memo`` holds the bytes and names of the last such block parsed; a stream repeats them in every
        message, and identical bytes at the same (4-aligned) position parse to the same names.
        """
        start = self.pos  # just after the stamp: 4-aligned
        last = memo[0]
        if last is not None and self.data.startswith(last[0], start):
            self.pos = start + len(last[0])
            return last[1]
        self.string("header.frame_id")
        names = self.strings(names_field)
        memo[0] = (bytes(self.data[start : self.pos]), names)
        return names


_BYTE_ORDERS = {
    kind: (struct.Struct(order + "I").unpack_from, struct.Struct(order + "iI").unpack_from, np.dtype(order + "f8"))
    for kind, order in ((0, ">"), (1, "<"))
}
"""Second encapsulation byte (00 00 CDR_BE, 00 01 CDR_LE; the two option bytes are ignored) -> readers."""


@functools.lru_cache(maxsize=32)
def _point_fields(index: int) -> tuple[str, str, str, str, str]:
    prefix = f"points[{index}]."
    return tuple(prefix + name for name in ("positions", "velocities", "accelerations", "effort", "time_from_start"))


@functools.lru_cache(maxsize=64)
def _checked_names(field: str, names: tuple[str, ...], expected: tuple[str, ...] | None) -> tuple[str, ...]:
    """validation.joint_names, remembered for the few name lists a node sees (errors are not cached)."""
    return joint_names(field, names, expected)


def _names(field: str, names: list[str], expected: Sequence[str] | None) -> tuple[str, ...]:
    if expected is None or isinstance(expected, tuple):
        return _checked_names(field, tuple(names), expected)
    if isinstance(expected, list):
        return _checked_names(field, tuple(names), tuple(expected))
    return joint_names(field, names, expected)


_SETPOINT_NAMES: list[tuple[bytes, list[str]] | None] = [None]
_JOINT_STATE_NAMES: list[tuple[bytes, list[str]] | None] = [None]


def decode_setpoint(data: bytes | bytearray | memoryview, expected_joints: Sequence[str] | None = None) -> Setpoint:
    """Parse the CDR of any JointTrajectory as ``convert.setpoint_from_msg`` parses the message."""
    reader = _Reader(data)
    stamp_ns = reader.stamp_ns("header.stamp")
    names = reader.frame_and_names(_SETPOINT_NAMES, "joint_names")
    count = reader.u32("points")
    point = (_EMPTY, _EMPTY, _EMPTY)
    for i in range(count):
        positions, velocities, accelerations, effort, time_from_start = _point_fields(i)
        arrays = (reader.f64s(positions), reader.f64s(velocities), reader.f64s(accelerations))
        reader.f64s(effort)
        reader.skip_duration(time_from_start)
        if i == 0:
            point = arrays
    checked = _names("joint_names", names, expected_joints)
    if count != 1:
        raise ContractError(f"points has {count} entries; a setpoint carries exactly one")
    n = len(checked)
    position, velocity, acceleration = point
    position = finite_vector("points[0].positions", position, n)
    velocity = finite_vector("points[0].velocities", velocity, n) if len(velocity) else np.zeros(n)
    acceleration = finite_vector("points[0].accelerations", acceleration, n) if len(acceleration) else np.zeros(n)
    return Setpoint(stamp_ns, checked, position, velocity, acceleration)


def decode_joint_state(
    data: bytes | bytearray | memoryview, expected_joints: Sequence[str] | None = None
) -> EncoderSample:
    """Parse the CDR of any JointState as ``convert.encoder_from_msg`` parses the message."""
    reader = _Reader(data)
    stamp_ns = reader.stamp_ns("header.stamp")
    names = reader.frame_and_names(_JOINT_STATE_NAMES, "name")
    position = reader.f64s("position")
    velocity = reader.f64s("velocity")
    reader.f64s("effort")
    checked = _names("name", names, expected_joints)
    position = finite_vector("position", position, len(checked))
    velocity = finite_vector("velocity", velocity, len(checked)) if len(velocity) else None
    return EncoderSample(stamp_ns, checked, position, velocity)


def header_stamp_ns(data: bytes | bytearray | memoryview) -> int:
    """``header.stamp`` of a JointTrajectory or JointState in CDR, read without decoding the rest.

    For the servo loop's acknowledgements, where only the stamp matters.
    """
    return _Reader(data[:12]).stamp_ns("header.stamp")
