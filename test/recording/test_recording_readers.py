"""A real graph's recording, read by three readers that are not ours: rosbags, mcap-ros2-support, rclpy.

A short lockstep run (axis, planner, monitor over DDS) makes a monitor bag. Meanwhile the test
subscribes to the servo topics itself (raw), so it holds the bytes that went over DDS, and publishes
a JointState of its own with a plain rclpy publisher. Every message of the bag must then

- deserialize with rosbags, and re-serialize with rosbags to exactly the recorded bytes (exact CDR
  size, zero padding). What flexaxis writes itself (the servo streams, the move reports) is exactly
  that. What other processes publish as message objects is recorded as Fast DDS delivers it between
  processes (as rosbag2 records a C++ publisher): padded to a multiple of 4 bytes, and with whatever
  the publisher's buffer held in the alignment gaps, so there the length and the values must agree;
- decode with mcap-ros2-support (from the bag's own ros2msg schemas) and with rclpy's
  deserialize_message, to the same values as rosbags;
- for the servo topics, be byte for byte what the test received over DDS for the same stamp; for the
  test's own JointState, carry the values it published and equal ``message_cdr.serialize`` of it.
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from sensor_msgs.msg import JointState

from flexaxis_msgs_py import qos
from flexaxis_msgs_py.cdr import decode_joint_state, decode_setpoint
from flexaxis_msgs_py.message_cdr import serialize
from flexaxis_sim.bag.messages import deserialize
from flexaxis_sim.bag.reader import open_bag
from flexaxis_sim.graph.client import GraphClient
from flexaxis_sim.graph.launcher import Graph, default_params_file

pytestmark = pytest.mark.graph

SERVO = {"/flexaxis/setpoint": decode_setpoint, "/flexaxis/joint_states": decode_joint_state,
         "/flexaxis/load_states": decode_joint_state}
OURS = {*SERVO, "/flexaxis/move_report"}
PROBE_TOPIC = "/probe/joint_states"


def over_dds(size: int) -> int:
    """The size of a payload as Fast DDS delivers it to another process: padded to a multiple of 4."""
    return size + -size % 4


def probe_message(k: int) -> JointState:
    msg = JointState(name=["probe", "q2"], position=[0.1 * k, -1.5], velocity=[2.0**-k, 3.0], effort=[])
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1000 + k, 7 * k
    msg.header.frame_id = "frame é"
    return msg


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """(bag directory, {topic: {stamp_ns: bytes}} received over DDS, [probe messages published])."""
    tmp = tmp_path_factory.mktemp("readers")
    params = yaml.safe_load(default_params_file().read_text())
    params.setdefault("/**", {"ros__parameters": {}})["ros__parameters"]["pacing"] = "lockstep"
    params["planner"]["ros__parameters"]["law"] = "zvd"
    params["monitor"]["ros__parameters"].update(output_dir=str(tmp / "runs"), bag_name="bag", settle_s=0.5)
    (tmp / "params.yaml").write_text(yaml.safe_dump(params))
    received: dict[str, dict[int, bytes]] = {topic: {} for topic in SERVO}
    published: list[JointState] = []
    with Graph(params_file=tmp / "params.yaml", log_dir=tmp / "logs") as graph:
        with GraphClient("readers_test") as client:
            subscriptions = []
            for topic, decode in SERVO.items():
                def keep(data: bytes, topic=topic, decode=decode) -> None:
                    received[topic][decode(data).stamp_ns] = bytes(data)

                kind = JointState if "states" in topic else _trajectory()
                subscriptions.append(client.node.create_subscription(kind, topic, keep, qos.monitoring_qos("lockstep"),
                                                                     raw=True))
            probe = client.node.create_publisher(JointState, PROBE_TOPIC, 10)
            client.wait_for_nodes(timeout_s=30.0)
            # the nodes' streams reach each other; the test's own subscriptions must have matched too
            assert client.spin_until(lambda: all(s.get_publisher_count() for s in subscriptions), timeout_s=30.0)
            move = client.send_goal(["x"], [0.3])
            deadline = time.monotonic() + 3.0  # the monitor subscribes to new topics once a second
            while time.monotonic() < deadline or len(published) < 5:
                published.append(probe_message(len(published)))
                probe.publish(published[-1])
                client.spin_until(lambda: False, timeout_s=0.2)
            client.wait_report(move, timeout_s=60)
        graph.stop()
    return tmp / "runs" / "bag", received, published


def _trajectory() -> type:
    from trajectory_msgs.msg import JointTrajectory

    return JointTrajectory


def plain(value):
    """A decoded message (any of the three readers) as nested plain Python values."""
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray) or type(value).__name__ == "array":
        return [plain(v) for v in value.tolist()]
    if isinstance(value, (bytes, bytearray)):  # rclpy's byte field (a 1-byte bytes) or a uint8[] as bytes
        return value[0] if len(value) == 1 else list(value)
    if isinstance(value, float):
        return None if math.isnan(value) else value
    if isinstance(value, (bool, int, str)) or value is None:
        return value
    if isinstance(value, np.generic):
        return plain(value.item())
    if hasattr(value, "get_fields_and_field_types"):  # rclpy
        return {k: plain(getattr(value, k)) for k in value.get_fields_and_field_types()}
    if hasattr(value, "__dataclass_fields__"):  # rosbags: fields, plus the type's constants in upper case
        names = [f.name for f in dataclasses.fields(value) if f.name != "__msgtype__" and not f.name.isupper()]
        return {name: plain(getattr(value, name)) for name in names}
    return {k: plain(getattr(value, k)) for k in value.__slots__}  # mcap-ros2-support


def test_every_message_decodes_with_rosbags_mcap_ros2_and_rclpy(recorded):
    bag, _, _ = recorded
    ours = [(m.topic, m.type_name, bytes(m.data)) for m in open_bag(bag)]
    with AnyReader([bag]) as reader:
        theirs = [(c.topic, c.msgtype, bytes(data)) for c, _, data in reader.messages()]
        by_rosbags = [reader.deserialize(data, c.msgtype) for c, _, data in reader.messages()]
        typestore = reader.typestore
    assert sorted(theirs) == sorted(ours) and len(ours) > 1000
    by_mcap = []
    for path in sorted(bag.glob("*.mcap")):
        with path.open("rb") as stream:
            for _, channel, message, decoded in make_reader(stream, decoder_factories=[DecoderFactory()]) \
                    .iter_decoded_messages():
                by_mcap.append((channel.topic, bytes(message.data), decoded))
    assert sorted((t, d) for t, d, _ in by_mcap) == sorted((t, d) for t, _, d in theirs)
    mcap_values = {(t, d): plain(m) for t, d, m in by_mcap}
    for (topic, type_name, data), msg in zip(theirs, by_rosbags, strict=True):
        exact = bytes(typestore.serialize_cdr(msg, type_name))
        if topic in OURS:
            assert data == exact, (topic, len(data), len(exact))
        else:
            assert len(data) == over_dds(len(exact)), (topic, len(data), len(exact))
        expected = plain(msg)
        assert plain(deserialize(data, type_name)) == expected, topic
        assert mcap_values[(topic, data)] == expected, topic
    counts = {}
    for topic, _, _ in ours:
        counts[topic] = counts.get(topic, 0) + 1
    assert {"/flexaxis/setpoint", "/flexaxis/joint_states", "/flexaxis/goal", "/flexaxis/move_report",
            PROBE_TOPIC} <= set(counts)


def test_recorded_bytes_are_what_went_over_dds(recorded):
    bag, received, published = recorded
    messages = list(open_bag(bag))
    for topic, decode in SERVO.items():
        first, last = min(received[topic]), max(received[topic])  # the test's subscription matched late
        stamps = {stamp: data for stamp, data in ((decode(bytes(m.data)).stamp_ns, bytes(m.data))
                                                  for m in messages if m.topic == topic) if first <= stamp <= last}
        common = stamps.keys() & received[topic].keys()
        assert len(common) > 0.9 * len(stamps) > 500, (topic, len(common), len(stamps))
        for stamp in common:
            assert stamps[stamp] == received[topic][stamp]
    probes = [bytes(m.data) for m in messages if m.topic == PROBE_TOPIC]
    assert probes, "the monitor recorded none of the probe messages"
    sent = {(msg.header.stamp.sec, msg.header.stamp.nanosec): msg for msg in published}
    for data in probes:
        msg = deserialize(data, "sensor_msgs/msg/JointState")
        assert msg == sent[msg.header.stamp.sec, msg.header.stamp.nanosec]  # the values the test published
        assert len(data) == over_dds(len(serialize(msg)))


def test_servo_messages_have_the_exact_cdr_size(recorded):
    """No trailing bytes: the size rosbags' writer gives for the decoded message, for every servo message."""
    bag, _, _ = recorded
    with AnyReader([Path(bag)]) as reader:
        for connection, _, data in reader.messages():
            if connection.topic in SERVO:
                msg = reader.deserialize(data, connection.msgtype)
                assert len(reader.typestore.serialize_cdr(msg, connection.msgtype)) == len(data)
