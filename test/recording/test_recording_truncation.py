"""Unfinished, cut and corrupt files: a prefix of the messages plus a reported problem."""

from __future__ import annotations

import os
import shutil
import time

import pytest
import yaml
from mcap.reader import make_reader
from recording_helpers import ENCODER_TOPIC, ENCODER_TYPE, as_tuples, message_stream, record

from flexaxis_sim.bag.reader import BagError, open_bag
from flexaxis_sim.bag.summary import bag_summary
from flexaxis_sim.bag.writer import BagWriter


@pytest.fixture(scope="module")
def small_bag(tmp_path_factory):
    """A finished single-file bag with many small chunks."""
    written = message_stream(300, report_every=100)
    path = tmp_path_factory.mktemp("cut") / "bag"
    record(path, written, chunk_size=1500, compression="zstd")
    return path / "bag_0.mcap", written


def test_cut_at_every_offset_gives_the_complete_chunks_before_the_cut(small_bag, tmp_path):
    file, written = small_bag
    data = file.read_bytes()
    expected = as_tuples(written)
    with open(file, "rb") as handle:
        summary = make_reader(handle).get_summary()
    chunks = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    # Messages available once a chunk record is complete (independent of bag_reader).
    available: list[tuple[int, int]] = []
    total = 0
    for chunk in chunks:
        with open(file, "rb") as handle:
            n = sum(
                1
                for _, _, m in make_reader(handle).iter_messages(log_time_order=False)
                if chunk.message_start_time <= m.log_time <= chunk.message_end_time
            )
        total += n
        available.append((chunk.chunk_start_offset + chunk.chunk_length, total))
    assert total == len(written) and len(chunks) > 5

    cut_file = tmp_path / "cut.mcap"
    previous = 0
    for cut in range(1, len(data), 37):
        cut_file.write_bytes(data[:cut])
        bag = open_bag(cut_file)
        got = [tuple(m) for m in bag]
        assert got == expected[: len(got)], f"cut at {cut}: not a prefix"
        want = max((n for end, n in available if end <= cut), default=0)
        assert len(got) == want, f"cut at {cut}: {len(got)} messages, {want} in complete chunks"
        assert len(got) >= previous
        previous = len(got)
        assert bag.problems and not bag.complete, f"cut at {cut}: no problem reported"
    bag = open_bag(file)
    assert len(list(bag)) == len(written) and bag.complete


def test_copy_of_an_open_bag_reads_up_to_the_last_flushed_chunk(tmp_path):
    written = message_stream(1000, report_every=0)
    bag = BagWriter(tmp_path / "live", chunk_size=1 << 20, chunk_interval_s=60.0)
    bag.add_topic("/flexaxis/setpoint", "trajectory_msgs/msg/JointTrajectory")
    bag.add_topic(ENCODER_TOPIC, ENCODER_TYPE)
    for item in written[:700]:
        bag.write(item.topic, item.data, item.log_time_ns)
    bag.flush()
    for item in written[700:750]:  # stays in the open chunk, not on disk yet
        bag.write(item.topic, item.data, item.log_time_ns)
    shutil.copytree(tmp_path / "live", tmp_path / "copy")
    bag.close()

    copy = open_bag(tmp_path / "copy")
    got = [tuple(m) for m in copy]
    assert got == as_tuples(written[:700])
    assert any("without summary and footer" in p for p in copy.problems)
    info = yaml.safe_load((tmp_path / "copy" / "metadata.yaml").read_text())
    assert info["rosbag2_bagfile_information"]["relative_file_paths"] == ["live_0.mcap"]
    summary = bag_summary(tmp_path / "copy")
    assert summary.message_count == 700 and not summary.complete
    assert summary.topics[ENCODER_TOPIC].message_count == 350
    assert "problem:" in summary.format()
    assert [tuple(m) for m in open_bag(tmp_path / "live")] == as_tuples(written[:750])


def test_a_chunk_is_closed_when_chunk_interval_s_has_passed(tmp_path):
    written = message_stream(10, report_every=0)
    bag = BagWriter(tmp_path / "b", chunk_size=1 << 20, chunk_interval_s=0.2)
    bag.add_topic("/flexaxis/setpoint", "trajectory_msgs/msg/JointTrajectory")
    bag.add_topic(ENCODER_TOPIC, ENCODER_TYPE)
    for item in written[:4]:
        bag.write(item.topic, item.data, item.log_time_ns)
    assert list(open_bag(tmp_path / "b")) == []  # still in the open chunk
    time.sleep(0.25)
    assert bag.flush_if_due()
    assert [tuple(m) for m in open_bag(tmp_path / "b")] == as_tuples(written[:4])
    assert not bag.flush_if_due()  # nothing pending
    for item in written[4:8]:
        bag.write(item.topic, item.data, item.log_time_ns)
    time.sleep(0.25)
    bag.write(written[8].topic, written[8].data, written[8].log_time_ns)  # this write closes the chunk
    assert [tuple(m) for m in open_bag(tmp_path / "b")] == as_tuples(written[:9])
    bag.close()


def test_background_flush_closes_chunks_of_an_idle_writer(tmp_path):
    written = message_stream(6, report_every=0)
    with BagWriter(tmp_path / "b", chunk_interval_s=0.1, background_flush=True) as bag:
        bag.add_topic("/flexaxis/setpoint", "trajectory_msgs/msg/JointTrajectory")
        bag.add_topic(ENCODER_TOPIC, ENCODER_TYPE)
        for item in written:
            bag.write(item.topic, item.data, item.log_time_ns)
        deadline = time.monotonic() + 5.0
        while not list(open_bag(tmp_path / "b")) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert [tuple(m) for m in open_bag(tmp_path / "b")] == as_tuples(written)
    assert open_bag(tmp_path / "b").problems == []


def test_corrupt_chunk_is_skipped_and_reported(small_bag, tmp_path):
    file, written = small_bag
    with open(file, "rb") as handle:
        chunks = sorted(make_reader(handle).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset)
    target = chunks[2]
    data = bytearray(file.read_bytes())
    middle = target.chunk_start_offset + target.chunk_length - 10
    data[middle] ^= 0xFF
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    bag = open_bag(bad)
    got = [tuple(m) for m in bag]
    lost = {m for m in as_tuples(written) if target.message_start_time <= m[3] <= target.message_end_time}
    assert got == [m for m in as_tuples(written) if m not in lost]
    assert any(f"chunk at offset {target.chunk_start_offset} skipped" in p for p in bag.problems)


@pytest.mark.parametrize(
    "content",
    [
        os.urandom(4096),
        b"rosbag2_bagfile_information:\n  version: 9\n",
        b"\x89MCAP0\r\n" + b"\xff" * 40,  # magic, then no Header record
        b"",
    ],
    ids=["random", "text", "no-header", "empty"],
)
def test_unrelated_files_raise_bag_error(tmp_path, content):
    file = tmp_path / "thing.mcap"
    file.write_bytes(content)
    with pytest.raises(BagError) as info:
        open_bag(file)
    assert str(file) in str(info.value)


def test_other_profile_missing_path_and_empty_directory(tmp_path):
    from mcap.writer import Writer

    with open(tmp_path / "json.mcap", "wb") as handle:
        writer = Writer(handle)
        writer.start(profile="", library="test")
        writer.finish()
    with pytest.raises(BagError, match="not a rosbag2"):
        open_bag(tmp_path / "json.mcap")
    with pytest.raises(BagError, match="does not exist"):
        open_bag(tmp_path / "nothing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(BagError, match="holds no .mcap file"):
        open_bag(tmp_path / "empty")
    assert isinstance(BagError("x"), ValueError)


def test_directory_without_metadata_or_with_missing_files(tmp_path):
    written = message_stream(2500, report_every=0)
    record(tmp_path / "bag", written, max_bytes=30_000, chunk_size=4096, compression="none")
    files = sorted((tmp_path / "bag").glob("*.mcap"))
    assert len(files) >= 11  # so that bag_10 sorts after bag_9 only by index

    (tmp_path / "bag" / "metadata.yaml").rename(tmp_path / "metadata.yaml")
    bag = open_bag(tmp_path / "bag")
    assert [tuple(m) for m in bag] == as_tuples(written)
    assert bag.problems == ["metadata.yaml is missing; using the .mcap files found, in index order"]

    (tmp_path / "metadata.yaml").rename(tmp_path / "bag" / "metadata.yaml")
    (tmp_path / "bag" / "bag_1.mcap").unlink()
    bag = open_bag(tmp_path / "bag")
    got = list(bag)
    assert 0 < len(got) < len(written)
    assert bag.problems == ["bag_1.mcap is listed in metadata.yaml but missing"]
    summary = bag_summary(tmp_path / "bag")
    assert any("metadata.yaml lists" in p for p in summary.problems)


def test_empty_last_file_in_a_directory_is_a_problem_not_an_error(tmp_path):
    written = message_stream(100, report_every=0)
    record(tmp_path / "bag", written)
    (tmp_path / "bag" / "bag_1.mcap").write_bytes(b"")
    bag = open_bag(tmp_path / "bag")
    assert [tuple(m) for m in bag] == as_tuples(written)
    assert bag.problems == [
        "bag_1.mcap is not listed in metadata.yaml; read after the listed files",
        "bag_1.mcap: only 0 bytes, cut off before the MCAP header",
    ]


@pytest.mark.parametrize("text", ["", "[1, 2", "rosbag2_bagfile_information: 3\n", "other: {}\n"])
def test_unreadable_metadata_yaml_falls_back_to_the_files(tmp_path, text):
    written = message_stream(200, report_every=0)
    record(tmp_path / "bag", written, max_bytes=8_000, chunk_size=2048)
    (tmp_path / "bag" / "metadata.yaml").write_text(text)
    bag = open_bag(tmp_path / "bag")
    assert [tuple(m) for m in bag] == as_tuples(written)
    assert len(bag.problems) == 1 and bag.problems[0].startswith("metadata.yaml is unreadable")


def test_recover_bag_turns_an_unfinished_copy_into_a_finished_bag(tmp_path):
    from rosbags.rosbag2 import Reader as Rosbag2Reader
    from rosbags.rosbag2 import ReaderError

    from flexaxis_sim.bag.recovery import recover_bag

    written = message_stream(1200)
    live = BagWriter(tmp_path / "live", max_bytes=40_000, chunk_size=4096, custom_data={"flexaxis.law": "ei"})
    for topic, type_name in {(w.topic, w.type_name) for w in written}:
        live.add_topic(topic, type_name, "- {history: keep_last, depth: 3, reliability: reliable, durability: volatile,"
                       " deadline: {sec: 0, nsec: 0}, lifespan: {sec: 0, nsec: 0}, liveliness: automatic,"
                       " liveliness_lease_duration: {sec: 0, nsec: 0}, avoid_ros_namespace_conventions: false}")
    for i, item in enumerate(written):
        live.write(item.topic, item.data, item.log_time_ns, publish_time_ns=item.log_time_ns - i)
    live.flush()
    shutil.copytree(tmp_path / "live", tmp_path / "crashed")  # as a kill -9 would leave it
    live.close()

    with pytest.raises(ReaderError, match="magic"):  # rosbags refuses the unfinished last file
        with Rosbag2Reader(tmp_path / "crashed") as reader:
            list(reader.messages())
    problems = recover_bag(tmp_path / "crashed", tmp_path / "recovered", compression="none")
    assert any("without summary and footer" in p for p in problems)

    with Rosbag2Reader(tmp_path / "recovered") as reader:
        got = [(c.topic, bytes(d), t) for c, t, d in reader.messages()]
        assert {c.ext.offered_qos_profiles[0].depth for c in reader.connections} == {3}
    assert got == [(w.topic, w.data, w.log_time_ns) for w in written]
    publish = []
    for file in sorted((tmp_path / "recovered").glob("*.mcap")):
        with open(file, "rb") as handle:
            publish += [m.publish_time for _, _, m in make_reader(handle).iter_messages(log_time_order=False)]
    assert publish == [w.log_time_ns - i for i, w in enumerate(written)]
    info = yaml.safe_load((tmp_path / "recovered" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["custom_data"] == {"flexaxis.law": "ei"}
    assert open_bag(tmp_path / "recovered").problems == []
