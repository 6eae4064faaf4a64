"""Real serialized messages through BagWriter, read back by mcap, rosbags and bag_reader."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from rclpy.qos import QoSProfile, ReliabilityPolicy
from recording_helpers import (
    ENCODER_TOPIC,
    ENCODER_TYPE,
    REPORT_TOPIC,
    REPORT_TYPE,
    SETPOINT_TOPIC,
    SETPOINT_TYPE,
    as_tuples,
    encoder,
    message_stream,
    record,
)
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader as Rosbag2Reader

from flexaxis_msgs_py.message_cdr import serialize
from flexaxis_sim.bag import msgdefs
from flexaxis_sim.bag.messages import deserialize
from flexaxis_sim.bag.qos_yaml import QOS_KEYS
from flexaxis_sim.bag.reader import open_bag
from flexaxis_sim.bag.writer import BagWriter

QOS = QoSProfile(depth=20, reliability=ReliabilityPolicy.BEST_EFFORT)
TYPES = {SETPOINT_TOPIC: SETPOINT_TYPE, ENCODER_TOPIC: ENCODER_TYPE, REPORT_TOPIC: REPORT_TYPE}


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    written = message_stream(3000)
    path = tmp_path_factory.mktemp("roundtrip") / "bag"
    writer = record(path, written, qos=QOS, chunk_size=16 * 1024)
    return path, written, writer


def test_mcap_reader_sees_a_rosbag2_file(recorded):
    path, written, _ = recorded
    (file,) = sorted(path.glob("*.mcap"))
    assert file.name == "bag_0.mcap"
    with open(file, "rb") as handle:
        reader = make_reader(handle)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert summary.statistics.message_count == len(written)
        assert summary.statistics.chunk_count > 1
        schemas = {s.name: s for s in summary.schemas.values()}
        assert set(schemas) == set(TYPES.values())
        for name, schema in schemas.items():
            assert schema.encoding == "ros2msg"
            assert schema.data.decode() == msgdefs.message_definition(name)
        channels = {c.topic: c for c in summary.channels.values()}
        assert set(channels) == set(TYPES)
        for topic, channel in channels.items():
            assert channel.message_encoding == "cdr"
            assert summary.schemas[channel.schema_id].name == TYPES[topic]
            assert set(channel.metadata) == {"offered_qos_profiles", "topic_type_hash"}
            (profile,) = yaml.safe_load(channel.metadata["offered_qos_profiles"])
            assert list(profile) == list(QOS_KEYS)
            assert (profile["reliability"], profile["depth"]) == ("best_effort", 20)
            assert channel.metadata["topic_type_hash"] == msgdefs.type_description_hash(TYPES[topic])

        got = [(c.topic, s.name, m.data, m.log_time, m.publish_time) for s, c, m in reader.iter_messages(log_time_order=False)]
        assert got == [(*t, t[3]) for t in as_tuples(written)]
        sequences: dict[str, list[int]] = {}
        for _, channel, message in reader.iter_messages(log_time_order=False):
            sequences.setdefault(channel.topic, []).append(message.sequence)
        assert all(seq == list(range(len(seq))) for seq in sequences.values())

        (record_,) = [m for m in reader.iter_metadata() if m.name == "rosbag2"]
        assert record_.metadata["ROS_DISTRO"] == "jazzy"
        info = yaml.safe_load(record_.metadata["serialized_metadata"])
        assert info["version"] == 9 and info["storage_identifier"] == "mcap"
        assert info["message_count"] == len(written)
        assert info["relative_file_paths"] == ["bag_0.mcap"]


def test_metadata_yaml_is_rosbag2_v9(recorded):
    path, written, _ = recorded
    info = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9
    assert info["message_count"] == len(written)
    assert info["starting_time"]["nanoseconds_since_epoch"] == min(w.log_time_ns for w in written)
    assert info["duration"]["nanoseconds"] == max(w.log_time_ns for w in written) - min(w.log_time_ns for w in written)
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]}
    assert counts == {topic: sum(w.topic == topic for w in written) for topic in TYPES}
    for entry in info["topics_with_message_count"]:
        meta = entry["topic_metadata"]
        assert meta["type"] == TYPES[meta["name"]] and meta["serialization_format"] == "cdr"
        assert [list(p) for p in meta["offered_qos_profiles"]] == [list(QOS_KEYS)]
        assert meta["type_description_hash"].startswith("RIHS01_")
    assert info["files"] == [{
        "path": "bag_0.mcap",
        "starting_time": info["starting_time"],
        "duration": info["duration"],
        "message_count": len(written),
    }]
    assert not (path / "metadata.yaml.tmp").exists()


def test_rosbags_reads_the_directory_and_decodes_with_our_schemas(recorded):
    path, written, _ = recorded
    with Rosbag2Reader(path) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == TYPES
        assert {c.topic: c.msgcount for c in reader.connections} == {
            topic: sum(w.topic == topic for w in written) for topic in TYPES
        }
        raw = [(c.topic, bytes(data), t) for c, t, data in reader.messages()]
    assert raw == [(w.topic, w.data, w.log_time_ns) for w in written]

    # AnyReader builds its type store from the bag's schema text only (and checks the
    # RIHS01 hash in metadata.yaml against it), then decodes the CDR bytes.
    with AnyReader([path]) as reader:
        decoded = [(c.topic, reader.deserialize(data, c.msgtype)) for c, _, data in reader.messages()]
    assert len(decoded) == len(written)
    for (topic, got), want in zip(decoded, written, strict=True):
        assert topic == want.topic
        _assert_decoded_equal(got, want.msg)


def _assert_decoded_equal(got, want) -> None:
    """A rosbags-decoded message against the rclpy original, field by field."""
    if hasattr(want, "get_fields_and_field_types"):
        for name in want.get_fields_and_field_types():
            _assert_decoded_equal(getattr(got, name), getattr(want, name))
    elif isinstance(want, (list, tuple)) or hasattr(want, "typecode"):
        assert len(got) == len(want)
        for g, w in zip(got, want, strict=True):
            _assert_decoded_equal(g, w)
    elif isinstance(want, (bytes, bytearray)):
        assert bytes(np.atleast_1d(got).astype(np.uint8)) == bytes(want)
    else:
        assert got == want


def test_our_reader_returns_exactly_what_was_written(recorded):
    path, written, writer = recorded
    bag = open_bag(path)
    assert [tuple(m) for m in bag] == as_tuples(written)
    assert bag.problems == [] and bag.complete
    assert {t: info.type_name for t, info in bag.topics.items()} == TYPES
    assert bag.topics[ENCODER_TOPIC].schema_encoding == "ros2msg"
    assert writer.message_counts == {topic: sum(w.topic == topic for w in written) for topic in TYPES}
    assert writer.message_count == len(written)
    for message, want in zip(open_bag(path), written[:50], strict=False):
        assert deserialize(message.data, message.type_name) == want.msg
    only = list(open_bag(path).messages(topics=[REPORT_TOPIC]))
    assert [m.data for m in only] == [w.data for w in written if w.topic == REPORT_TOPIC]


def test_single_file_open_and_publish_time(tmp_path):
    data = serialize(encoder(1))
    with BagWriter(tmp_path / "b", compression="lz4") as bag:
        bag.add_topic(ENCODER_TOPIC, ENCODER_TYPE)
        bag.add_topic(ENCODER_TOPIC, ENCODER_TYPE)  # same type again: no-op
        bag.write(ENCODER_TOPIC, data, 10, publish_time_ns=7)
        bag.write(ENCODER_TOPIC, bytearray(data), 20)
    file = tmp_path / "b" / "b_0.mcap"
    assert [tuple(m) for m in open_bag(file)] == [(ENCODER_TOPIC, ENCODER_TYPE, data, 10), (ENCODER_TOPIC, ENCODER_TYPE, data, 20)]
    with open(file, "rb") as handle:
        assert [m.publish_time for _, _, m in make_reader(handle).iter_messages()] == [7, 20]


@pytest.mark.parametrize("compression", ["none", "zstd", "lz4"])
def test_every_compression_round_trips(tmp_path, compression):
    written = message_stream(400)
    record(tmp_path / "b", written, chunk_size=2048, compression=compression)
    assert [tuple(m) for m in open_bag(tmp_path / "b")] == as_tuples(written)
    with Rosbag2Reader(tmp_path / "b") as reader:
        assert [bytes(d) for _, _, d in reader.messages()] == [w.data for w in written]


def test_custom_data_reaches_metadata_yaml(tmp_path):
    with BagWriter(tmp_path / "b", custom_data={"flexaxis.law": "zvd"}) as bag:
        bag.set_custom_data("flexaxis.dropped./flexaxis/encoder", "3")
    info = yaml.safe_load((tmp_path / "b" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["custom_data"] == {"flexaxis.law": "zvd", "flexaxis.dropped./flexaxis/encoder": "3"}
    with Rosbag2Reader(tmp_path / "b") as reader:
        assert reader.ros_distro == "jazzy"


def test_empty_bag_is_valid(tmp_path):
    with BagWriter(tmp_path / "b") as bag:
        bag.add_topic(ENCODER_TOPIC, ENCODER_TYPE)
    assert list(open_bag(tmp_path / "b")) == []
    with Rosbag2Reader(tmp_path / "b") as reader:
        assert [c.topic for c in reader.connections] == [ENCODER_TOPIC]
        assert list(reader.messages()) == []


def test_writer_rejects_bad_use(tmp_path):
    data = serialize(encoder(0))
    bag = BagWriter(tmp_path / "b")
    with pytest.raises(ValueError, match="topic '/nope' was not added"):
        bag.write("/nope", data, 1)
    bag.add_topic(ENCODER_TOPIC, ENCODER_TYPE)
    with pytest.raises(ValueError, match="was added with type"):
        bag.add_topic(ENCODER_TOPIC, SETPOINT_TYPE)
    with pytest.raises(ValueError, match="type_name must look like"):
        bag.add_topic("/other", "JointState")
    with pytest.raises(ValueError, match="topic must be a non-empty name"):
        bag.add_topic("", ENCODER_TYPE)
    with pytest.raises(ValueError, match="data must be serialized CDR bytes"):
        bag.write(ENCODER_TOPIC, encoder(0), 1)
    for stamp in (-1, 2**64, 1.5, None):
        with pytest.raises(ValueError, match=r"log_time_ns must be an integer number of ns in \[0, 2\*\*64\)"):
            bag.write(ENCODER_TOPIC, data, stamp)
    bag.close()
    bag.close()  # idempotent
    assert bag.closed
    with pytest.raises(ValueError, match="is closed"):
        bag.write(ENCODER_TOPIC, data, 1)
    with pytest.raises(FileExistsError):
        BagWriter(tmp_path / "b")


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"max_bytes": 100}, r"max_bytes must be an integer in \[1024, inf\]"),
        ({"max_bytes": 4096.0}, "max_bytes must be an integer, got 4096.0"),
        ({"max_duration_s": 0.0}, "max_duration_s must be finite and > 0"),
        ({"max_duration_s": float("inf")}, "max_duration_s must be finite and > 0"),
        ({"max_duration_s": float("nan")}, "max_duration_s must be finite and > 0"),
        ({"chunk_size": 0}, r"chunk_size must be an integer in \[1, inf\]"),
        ({"chunk_interval_s": -1.0}, "chunk_interval_s must be finite and > 0"),
        ({"chunk_interval_s": None}, "chunk_size and chunk_interval_s must be numbers > 0"),
        ({"compression": "gzip"}, "compression must be one of"),
        ({"custom_data": {"k": 1}}, "custom_data needs a non-empty str key and a str value"),
    ],
)
def test_writer_arguments_are_validated(tmp_path, kwargs, match):
    with pytest.raises(ValueError, match=match):
        BagWriter(tmp_path / "b", **kwargs)
    assert not (tmp_path / "b").exists()


def test_concurrent_writers_lose_nothing(tmp_path):
    import threading

    written = message_stream(4000, report_every=0)
    by_topic = {SETPOINT_TOPIC: [w for w in written if w.topic == SETPOINT_TOPIC],
                ENCODER_TOPIC: [w for w in written if w.topic == ENCODER_TOPIC]}
    with BagWriter(tmp_path / "b", chunk_size=4096, max_bytes=50_000, background_flush=True,
                   chunk_interval_s=0.01) as bag:
        for topic in by_topic:
            bag.add_topic(topic, TYPES[topic])

        def feed(items):
            for item in items:
                bag.write(item.topic, item.data, item.log_time_ns)

        threads = [threading.Thread(target=feed, args=(items,)) for items in by_topic.values()]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
    got = list(open_bag(tmp_path / "b"))
    assert len(bag.files) > 1
    for topic, items in by_topic.items():
        assert [(m.data, m.log_time_ns) for m in got if m.topic == topic] == [(w.data, w.log_time_ns) for w in items]
    with Rosbag2Reader(tmp_path / "b") as reader:
        assert sum(1 for _ in reader.messages()) == len(written)


def test_recording_and_reading_modules_do_not_import_rclpy():
    import subprocess
    import sys

    code = (
        "import sys; import flexaxis_sim.bag.writer, flexaxis_sim.bag.reader, flexaxis_sim.bag.msgdefs; "
        "flexaxis_sim.bag.msgdefs.message_definition('sensor_msgs/msg/JointState'); "
        "assert 'rclpy' not in sys.modules, 'rclpy imported'"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)
