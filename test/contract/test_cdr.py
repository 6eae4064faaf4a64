"""The CDR codec against rclpy.serialization and rosbags (the references) and against convert's parsers.

Byte identity: serialize_message returns a buffer of Fast DDS's estimated size and leaves alignment gaps
and the tail past the data unwritten, so in-process its output holds allocator garbage there. The
reference bytes therefore come from two helper processes with glibc's malloc perturbation (fresh
allocations filled with 0xAA in one, 0x55 in the other; the per-thread cache, which skips the fill, is
off). Bytes on which the two agree are the ones Fast DDS writes. Ours are exactly as long as the data
(what a publisher sends over DDS and rosbag2 records): every written byte inside that length equal, the
unwritten ones zero, and everything past it unwritten. rosbags' writer, which writes that exact length
with zero padding, must give our bytes too.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from builtin_interfaces.msg import Duration, Time
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from flexaxis_msgs_py.cdr import (
    JointStateEncoder,
    SetpointEncoder,
    decode_joint_state,
    decode_setpoint,
    encode_joint_state,
    encode_setpoint,
)
from flexaxis_msgs_py.checks import ContractError
from flexaxis_msgs_py.convert import (
    EncoderSample,
    Setpoint,
    encoder_from_msg,
    encoder_to_msg,
    setpoint_from_msg,
    setpoint_to_msg,
)
from flexaxis_msgs_py.stamps import MAX_NS

REFERENCE_SERVER = r"""
import json, sys
import numpy as np
from rclpy.serialization import serialize_message
from flexaxis_msgs_py.convert import EncoderSample, Setpoint, encoder_to_msg, setpoint_to_msg

for line in sys.stdin:
    kind, stamp_ns, names, vectors = json.loads(line)
    arrays = [None if v is None else np.array(v, dtype=float) for v in vectors]
    if kind == "setpoint":
        msg = setpoint_to_msg(Setpoint(stamp_ns, tuple(names), *arrays))
    else:
        msg = encoder_to_msg(EncoderSample(stamp_ns, tuple(names), *arrays))
    sys.stdout.write(serialize_message(msg).hex() + "\n")
    sys.stdout.flush()
"""
FILLS = {0x55: 0xAA, 0xAA: 0x55}
"""MALLOC_PERTURB_ value -> the byte glibc fills fresh allocations with (value ^ 0xFF)."""


class ReferenceServer:
    def __init__(self, perturb: int) -> None:
        env = dict(os.environ, MALLOC_PERTURB_=str(perturb), GLIBC_TUNABLES="glibc.malloc.tcache_count=0")
        self.fill = FILLS[perturb]
        self.process = subprocess.Popen(
            [sys.executable, "-c", REFERENCE_SERVER],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env=env,
        )

    def serialize(self, case: list) -> bytes:
        self.process.stdin.write(json.dumps(case) + "\n")
        self.process.stdin.flush()
        line = self.process.stdout.readline()
        if not line:
            raise RuntimeError(f"the rclpy reference process exited with {self.process.wait(timeout=10)}")
        return bytes.fromhex(line)

    def close(self) -> None:
        self.process.stdin.close()
        self.process.wait(timeout=10)


@pytest.fixture(scope="module")
def reference():
    servers = [ReferenceServer(0x55), ReferenceServer(0xAA)]
    yield servers
    for server in servers:
        server.close()


def assert_matches_reference(ours: bytes, servers: list[ReferenceServer], case: list) -> None:
    first, second = (np.frombuffer(s.serialize(case), np.uint8) for s in servers)
    mine = np.frombuffer(ours, np.uint8)
    assert first.size == second.size >= mine.size
    written = first == second
    assert np.all(first[~written] == servers[0].fill) and np.all(second[~written] == servers[1].fill)
    assert not written[mine.size :].any()  # nothing past our length is data
    n = mine.size
    np.testing.assert_array_equal(mine[written[:n]], first[:n][written[:n]])
    assert not mine[~written[:n]].any()
    kind, stamp_ns, names, vectors = case
    arrays = [None if v is None else np.array(v, dtype=float) for v in vectors]
    if kind == "setpoint":
        msg, typename = setpoint_to_msg(Setpoint(stamp_ns, tuple(names), *arrays)), "trajectory_msgs/msg/JointTrajectory"
    else:
        msg, typename = encoder_to_msg(EncoderSample(stamp_ns, tuple(names), *arrays)), "sensor_msgs/msg/JointState"
    if "\0" not in "".join(names):  # rosbags keeps an embedded NUL, rclpy cuts the name there
        assert rosbags_cdr(msg, typename, little_endian=True) == ours


finite = st.floats(allow_nan=False, allow_infinity=False)
stamps = st.one_of(st.integers(0, MAX_NS), st.sampled_from([0, MAX_NS, 10**9 - 1, 10**9]))
identifier = st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,18}", fullmatch=True)
name_lists = st.lists(identifier, min_size=1, max_size=4, unique=True)
fast = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def vectors(n: int) -> st.SearchStrategy[list[float]]:
    return st.lists(finite, min_size=n, max_size=n)


@fast
@given(stamps, name_lists, st.data())
def test_setpoint_bytes_equal_serialize_message(reference, stamp_ns, names, data):
    n = len(names)
    p, v, a = (data.draw(vectors(n)) for _ in range(3))
    ours = encode_setpoint(stamp_ns, names, np.array(p), v, tuple(a))
    assert_matches_reference(ours, reference, ["setpoint", stamp_ns, names, [p, v, a]])
    assert SetpointEncoder(names).encode(stamp_ns, p, v, a) == ours


@fast
@given(stamps, name_lists, st.data(), st.booleans())
def test_joint_state_bytes_equal_serialize_message(reference, stamp_ns, names, data, with_velocity):
    p = data.draw(vectors(len(names)))
    v = data.draw(vectors(len(names))) if with_velocity else None
    ours = encode_joint_state(stamp_ns, names, p, v)
    assert_matches_reference(ours, reference, ["encoder", stamp_ns, names, [p, v]])
    assert JointStateEncoder(names).encode(stamp_ns, np.array(p), v) == ours


@pytest.mark.parametrize(
    "names",
    [("x",), ("a\u00e9\u4e2d", "b"), ("cut\x00here", "y")],
    ids=["single", "utf8", "embedded-nul"],
)
def test_name_encoding_equals_serialize_message(reference, names):
    ours = encode_joint_state(7, names, [1.0] * len(names), [2.0] * len(names))
    assert_matches_reference(ours, reference, ["encoder", 7, list(names), [[1.0] * len(names), [2.0] * len(names)]])
    ours = encode_setpoint(7, names, [1.0] * len(names), [0.0] * len(names), [3.0] * len(names))
    vectors_ = [[1.0] * len(names), [0.0] * len(names), [3.0] * len(names)]
    assert_matches_reference(ours, reference, ["setpoint", 7, list(names), vectors_])


@pytest.mark.parametrize(
    "lengths", [(2, 0, 0), (2, 2, 0), (1, 3, 2), (0, 0, 0)], ids=["p-only", "no-acc", "ragged", "empty"]
)
def test_vector_lengths_other_than_names_equal_serialize_message(reference, lengths):
    """setpoint_to_msg writes whatever lengths it is given, and so does the encoder (the decoder rejects them)."""
    p, v, a = ([0.5 * (i + 1)] * k for i, k in enumerate(lengths))
    ours = encode_setpoint(123, ["j0", "j1"], p, v, a)
    assert_matches_reference(ours, reference, ["setpoint", 123, ["j0", "j1"], [p, v, a]])
    assert SetpointEncoder(["j0", "j1"]).encode(123, p, v, a) == ours


def test_deserialize_message_reads_our_bytes():
    names = ("shoulder", "x")
    data = encode_setpoint(3 * 10**9 + 5, names, [1.0, -2.0], [0.5, 0.25], [9.0, -9.0])
    msg = deserialize_message(data, JointTrajectory)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id) == (3, 5, "")
    assert msg.joint_names == list(names) and len(msg.points) == 1
    point = msg.points[0]
    assert list(point.positions) == [1.0, -2.0] and list(point.velocities) == [0.5, 0.25]
    assert list(point.accelerations) == [9.0, -9.0] and len(point.effort) == 0
    assert (point.time_from_start.sec, point.time_from_start.nanosec) == (0, 0)
    state = deserialize_message(encode_joint_state(11, names, [0.1, 0.2]), JointState)
    assert state.name == list(names) and list(state.position) == [0.1, 0.2]
    assert len(state.velocity) == 0 and len(state.effort) == 0 and state.header.stamp.nanosec == 11


def outcome(parse, *args):
    try:
        return parse(*args)
    except ContractError as error:
        return str(error)


def assert_same_sample(ours, theirs) -> None:
    if isinstance(theirs, str):
        assert ours == theirs
        return
    assert not isinstance(ours, str), ours
    assert type(ours) is type(theirs)
    assert ours.stamp_ns == theirs.stamp_ns and ours.joint_names == theirs.joint_names
    for name in ("position", "velocity", "acceleration"):
        mine, ref = getattr(ours, name, None), getattr(theirs, name, None)
        if ref is None:
            assert mine is None
        else:
            assert mine.dtype == ref.dtype == np.float64
            np.testing.assert_array_equal(mine, ref)


any_float = st.floats(allow_nan=True, allow_infinity=True)
any_names = st.one_of(name_lists, st.lists(st.text(max_size=6), max_size=4))
int32 = st.integers(-(2**31), 2**31 - 1)
uint32 = st.integers(0, 2**32 - 1)


@st.composite
def float_lists(draw, n: int) -> list[float]:
    size = draw(st.sampled_from([n, n, n, 0, n + 1, max(n - 1, 0)]))
    return draw(st.lists(st.one_of(finite, any_float), min_size=size, max_size=size))


@st.composite
def headers(draw):
    return draw(int32), draw(uint32), draw(st.text(max_size=10))


def expected_for(draw, names):
    return draw(st.one_of(st.none(), st.just(list(names) + ["extra"]), st.just(tuple(names)), name_lists))


@st.composite
def trajectories(draw):
    msg = JointTrajectory()
    sec, nanosec, frame_id = draw(headers())
    msg.header.stamp = Time(sec=sec, nanosec=nanosec)
    msg.header.frame_id = frame_id
    msg.joint_names = draw(any_names)
    n = len(msg.joint_names)
    for _ in range(draw(st.sampled_from([1, 1, 1, 0, 2, 3]))):
        point = JointTrajectoryPoint()
        point.positions = draw(float_lists(n))
        point.velocities = draw(float_lists(n))
        point.accelerations = draw(float_lists(n))
        point.effort = draw(float_lists(n))
        point.time_from_start = Duration(sec=draw(int32), nanosec=draw(uint32))
        msg.points.append(point)
    return msg, expected_for(draw, msg.joint_names)


@st.composite
def joint_states(draw):
    msg = JointState()
    sec, nanosec, frame_id = draw(headers())
    msg.header.stamp = Time(sec=sec, nanosec=nanosec)
    msg.header.frame_id = frame_id
    msg.name = draw(any_names)
    n = len(msg.name)
    msg.position = draw(float_lists(n))
    msg.velocity = draw(float_lists(n))
    msg.effort = draw(float_lists(n))
    return msg, expected_for(draw, msg.name)


@settings(max_examples=150, deadline=None)
@given(trajectories())
def test_decode_setpoint_equals_convert_on_any_trajectory(case):
    msg, expected = case
    data = serialize_message(msg)
    assert_same_sample(
        outcome(decode_setpoint, data, expected),
        outcome(setpoint_from_msg, deserialize_message(data, JointTrajectory), expected),
    )


@settings(max_examples=150, deadline=None)
@given(joint_states())
def test_decode_joint_state_equals_convert_on_any_joint_state(case):
    msg, expected = case
    data = serialize_message(msg)
    assert_same_sample(
        outcome(decode_joint_state, data, expected),
        outcome(encoder_from_msg, deserialize_message(data, JointState), expected),
    )


@settings(max_examples=60, deadline=None)
@given(stamps, name_lists, st.data())
def test_round_trip_and_convert_agree(stamp_ns, names, data):
    n = len(names)
    sample = Setpoint(stamp_ns, tuple(names), *(np.array(data.draw(vectors(n))) for _ in range(3)))
    ours = decode_setpoint(encode_setpoint(stamp_ns, names, sample.position, sample.velocity, sample.acceleration))
    assert_same_sample(ours, sample)
    via_rclpy = deserialize_message(serialize_message(setpoint_to_msg(sample)), JointTrajectory)
    assert_same_sample(ours, setpoint_from_msg(via_rclpy))
    velocity = data.draw(st.one_of(st.none(), vectors(n).map(np.array)))
    state = EncoderSample(stamp_ns, tuple(names), np.array(data.draw(vectors(n))), velocity)
    data = encode_joint_state(stamp_ns, names, state.position, state.velocity)
    assert_same_sample(decode_joint_state(data, expected_joints=names), state)


def trajectory(names, points, frame_id="", stamp=(0, 0)):
    msg = JointTrajectory()
    msg.header.stamp = Time(sec=stamp[0], nanosec=stamp[1])
    msg.header.frame_id = frame_id
    msg.joint_names = list(names)
    for p, v, a, e, t in points:
        msg.points.append(
            JointTrajectoryPoint(positions=p, velocities=v, accelerations=a, effort=e, time_from_start=Duration(sec=t))
        )
    return msg


def one_point(names, p, v=(), a=()):
    return trajectory(names, [(p, v, a, [], 0)])


NAN, INF = float("nan"), float("inf")
BAD_SETPOINTS = {
    "nan-position": (one_point("ab", [0.0, NAN]), None, "points[0].positions[1] must be finite, got nan"),
    "inf-velocity": (one_point("a", [0.0], [-INF]), None, "points[0].velocities[0] must be finite, got -inf"),
    "short-acceleration": (one_point("ab", [0.0, 1.0], [], [2.0]), None, "points[0].accelerations has 1 values"),
    "no-points": (trajectory("a", []), None, "points has 0 entries; a setpoint carries exactly one"),
    "two-points": (trajectory("a", [([0.0], [], [], [], 0)] * 2), None, "points has 2 entries"),
    "duplicate-names": (one_point("aa", [0.0, 1.0]), None, "duplicate joint names"),
    "unknown-joint": (one_point("aq", [0.0, 1.0]), ("a", "b"), "unknown joints ['q']"),
    "no-names": (one_point("", []), None, "joint_names is empty"),
}


@pytest.mark.parametrize("case", BAD_SETPOINTS.values(), ids=BAD_SETPOINTS.keys())
def test_bad_setpoints_give_convert_errors(case):
    msg, expected, text = case
    with pytest.raises(ContractError) as theirs:
        setpoint_from_msg(msg, expected)
    with pytest.raises(ContractError) as ours:
        decode_setpoint(serialize_message(msg), expected)
    assert str(ours.value) == str(theirs.value)
    assert text in str(ours.value)


def test_general_trajectory_with_frame_effort_and_time_decodes():
    points = [([0.5, -0.5], [1.0, 2.0], [], [7.0, 8.0], 3)]
    msg = trajectory(["elbow", "z"], points, frame_id="world/base", stamp=(12, 34))
    sample = decode_setpoint(serialize_message(msg), expected_joints=["z", "elbow"])
    assert sample.stamp_ns == 12 * 10**9 + 34 and sample.joint_names == ("elbow", "z")
    np.testing.assert_array_equal(sample.position, [0.5, -0.5])
    np.testing.assert_array_equal(sample.velocity, [1.0, 2.0])
    np.testing.assert_array_equal(sample.acceleration, [0.0, 0.0])


def test_bad_joint_states_give_convert_errors():
    for position, velocity, text in [
        ([1.0, NAN], [], "position[1] must be finite, got nan"),
        ([1.0], [], "position has 1 values, expected 2"),
        ([1.0, 2.0], [INF, 0.0], "velocity[0] must be finite, got inf"),
    ]:
        msg = JointState(name=["a", "b"], position=position, velocity=velocity, effort=[NAN])
        with pytest.raises(ContractError) as theirs:
            encoder_from_msg(msg)
        with pytest.raises(ContractError) as ours:
            decode_joint_state(serialize_message(msg))
        assert str(ours.value) == str(theirs.value) and text in str(ours.value)


def to_rosbags(store, value, field_type: str):
    """An rclpy message (or field) as the rosbags object of the same type."""
    if field_type.startswith("sequence<"):
        item = field_type[len("sequence<") : -1]
        if item == "double":
            return np.array(value, dtype=np.float64)
        return [to_rosbags(store, v, item) for v in value]
    if "/" not in field_type:
        return value
    package, name = field_type.split("/")
    fields = {k: to_rosbags(store, getattr(value, k), t) for k, t in value.get_fields_and_field_types().items()}
    return store.types[f"{package}/msg/{name}"](**fields)


def rosbags_cdr(msg, typename: str, little_endian: bool) -> bytes:
    """CDR from an independent writer (rosbags): exact length, zero padding, either byte order."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    converted = to_rosbags(store, msg, typename.replace("/msg/", "/"))
    return bytes(store.serialize_cdr(converted, typename, little_endian=little_endian))


@pytest.mark.parametrize("little_endian", [True, False], ids=["le", "be"])
def test_other_writers_decode_like_rclpy(little_endian):
    setpoint = trajectory(["a", "bb"], [([0.5, -0.5], [1.0, 2.0], [3.0, 4.0], [9.0], 1)], frame_id="f", stamp=(5, 6))
    data = rosbags_cdr(setpoint, "trajectory_msgs/msg/JointTrajectory", little_endian)
    assert data[:2] == (b"\x00\x01" if little_endian else b"\x00\x00")
    assert_same_sample(decode_setpoint(data), setpoint_from_msg(deserialize_message(data, JointTrajectory)))
    state = JointState(name=["q"], position=[0.125], velocity=[-1.0], effort=[2.0, 3.0])
    data = rosbags_cdr(state, "sensor_msgs/msg/JointState", little_endian)
    assert_same_sample(decode_joint_state(data), encoder_from_msg(deserialize_message(data, JointState)))


def rclpy_reads(data: bytes, msg_type) -> bool:
    try:
        deserialize_message(data, msg_type)
    except Exception:  # rclpy raises RMWError for data it cannot read
        return False
    return True


def ours_reads(decode, data: bytes) -> bool:
    """True if the codec parsed the bytes (a content error after parsing still counts as read)."""
    try:
        decode(data)
    except ContractError as error:
        return not str(error).startswith("CDR ")
    return True


TRUNCATION_CASES = {
    "setpoint": (
        setpoint_to_msg(Setpoint(10**9 + 1, ("ab", "cde", "f"), np.array([1.0, 2.0, 3.0]), np.zeros(3), np.ones(3))),
        "trajectory_msgs/msg/JointTrajectory",
        decode_setpoint,
    ),
    "trajectory": (
        trajectory(["a"], [([1.0], [], [2.0], [], 1), ([3.0], [4.0], [], [5.0], 2)], frame_id="odd"),
        "trajectory_msgs/msg/JointTrajectory",
        decode_setpoint,
    ),
    "joint-state": (
        encoder_to_msg(EncoderSample(3, ("x", "yy"), np.array([1.0, 2.0]), np.array([3.0, 4.0]))),
        "sensor_msgs/msg/JointState",
        decode_joint_state,
    ),
    "joint-state-effort": (
        JointState(name=["x"], position=[1.0], velocity=[], effort=[2.0]),
        "sensor_msgs/msg/JointState",
        decode_joint_state,
    ),
}


@pytest.mark.parametrize("case", TRUNCATION_CASES.values(), ids=TRUNCATION_CASES.keys())
def test_every_truncation_is_a_contract_error(case):
    """Cut anywhere before the data ends (per rosbags' exact-length writer), the bytes are refused.

    rclpy refuses most of those cuts too, but not all: when a float64 sequence count runs past the end
    it prints "sequence size exceeds remaining buffer" and returns the message with that sequence and
    the rest of the point empty. The codec never reads what rclpy refuses, and refuses those too.
    """
    msg, typename, decode = case
    data = serialize_message(msg)
    end = len(rosbags_cdr(msg, typename, little_endian=True))
    assert end < len(data)  # serialize_message's buffer is longer than its data (the estimate)
    for cut in range(len(data) + 1):
        truncated = data[:cut]
        assert ours_reads(decode, truncated) == (cut >= end), cut
        if cut < end:
            with pytest.raises(ContractError, match="^CDR "):
                decode(truncated)
        if not rclpy_reads(truncated, type(msg)):
            assert not ours_reads(decode, truncated), cut


def test_truncation_error_names_the_field():
    data = encode_setpoint(0, ["ab", "cde"], [1.0, 2.0], [0.0, 0.0], [0.0, 0.0])
    # Absolute offsets: header 0-4, stamp 4-12, frame_id length 12-16 and NUL 16 (pad to 20), name count 20-24,
    # "ab" 24-31 (pad to 32), "cde" 32-40, point count 40-44, positions count 44-48, pad to payload offset 48
    # (absolute 52), positions 52-68, velocities count 68-72.
    cuts = [(2, "fewer than the 4-byte"), (10, "header.stamp"), (14, "header.frame_id"), (16, "header.frame_id"),
            (22, "joint_names"), (30, "joint_names[0]"), (38, "joint_names[1]"), (42, "points"),
            (50, "points[0].positions"), (60, "points[0].positions"), (70, "points[0].velocities")]
    for cut, field in cuts:
        with pytest.raises(ContractError, match="CDR") as error:
            decode_setpoint(data[:cut])
        assert field in str(error.value), (cut, str(error.value))


def test_malformed_headers_and_counts_are_contract_errors():
    data = bytearray(encode_joint_state(1, ["a"], [1.0]))
    for kind in (b"\x00\x06", b"\x01\x01", b"\x00\x11"):
        with pytest.raises(ContractError, match="encapsulation"):
            decode_joint_state(bytes(kind) + bytes(data[2:]))
        assert not rclpy_reads(bytes(kind) + bytes(data[2:]), JointState)
    # Parameter-list CDR (00 02 / 00 03): rclpy reads it as plain CDR; a parameter list is not, so refuse it.
    for kind in (b"\x00\x02", b"\x00\x03"):
        with pytest.raises(ContractError, match="encapsulation"):
            decode_joint_state(bytes(kind) + bytes(data[2:]))
    huge = bytearray(data)
    huge[20:24] = (2**32 - 1).to_bytes(4, "little")  # the name count
    with pytest.raises(ContractError, match="CDR data ends inside name"):
        decode_joint_state(bytes(huge))


def test_decoded_arrays_are_writable_and_detached_from_the_input():
    data = bytearray(encode_setpoint(1, ["a", "b"], [1.0, 2.0], [3.0, 4.0], [5.0, 6.0]))
    sample = decode_setpoint(memoryview(data))
    data[:] = bytes(len(data))
    np.testing.assert_array_equal(sample.position, [1.0, 2.0])
    sample.velocity[0] = 0.0
    np.testing.assert_array_equal(sample.acceleration, [5.0, 6.0])


@pytest.mark.parametrize("ns", [-1, MAX_NS + 1])
def test_out_of_range_stamps_are_refused_like_from_ns(ns):
    with pytest.raises(ValueError, match="stamp must be in"):
        encode_setpoint(ns, ["a"], [0.0], [0.0], [0.0])
    with pytest.raises(ValueError, match="stamp must be in"):
        encode_joint_state(ns, ["a"], [0.0])


def test_two_dimensional_vectors_are_refused():
    with pytest.raises(ValueError, match="velocity must be a 1-D sequence"):
        encode_setpoint(0, ["a", "b"], [0.0, 0.0], [[0.0, 0.0]], [0.0, 0.0])


def test_importing_the_codec_does_not_import_rclpy():
    code = "import sys, flexaxis_msgs_py.cdr; print(sorted(m for m in sys.modules if m.startswith('rclpy')))"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]"


def test_alternating_name_lists_and_frames_decode_each_message_on_its_own():
    """The decoder remembers the last header.frame_id + name block; other blocks must not be mistaken for it."""
    a = encode_setpoint(1, ["ab", "c"], [1.0, 2.0], [0.0, 0.0], [0.0, 0.0])
    b = encode_setpoint(2, ["ab", "d"], [3.0, 4.0], [0.0, 0.0], [0.0, 0.0])
    framed = serialize_message(trajectory(["ab", "c"], [([5.0, 6.0], [], [], [], 0)], frame_id="w"))
    single = encode_setpoint(3, ["ab"], [7.0], [0.0], [0.0])
    stream = [
        (a, ("ab", "c"), [1.0, 2.0]),
        (a, ("ab", "c"), [1.0, 2.0]),
        (b, ("ab", "d"), [3.0, 4.0]),
        (framed, ("ab", "c"), [5.0, 6.0]),
        (single, ("ab",), [7.0]),
        (a, ("ab", "c"), [1.0, 2.0]),
    ]
    for data, names, position in stream:
        sample = decode_setpoint(data)
        assert sample.joint_names == names
        np.testing.assert_array_equal(sample.position, position)
    with pytest.raises(ContractError, match="CDR data ends inside points"):
        decode_setpoint(a[:41])  # the remembered name block is complete, the point count is not
