"""Splitting by size and by duration: several files, all readable in order, nothing lost."""

from __future__ import annotations

import struct

import pytest
import yaml
from mcap.reader import make_reader
from recording_helpers import DT_NS, as_tuples, message_stream, record
from rosbags.rosbag2 import Reader as Rosbag2Reader

from flexaxis_sim.bag.reader import open_bag
from flexaxis_sim.bag.summary import bag_summary
from flexaxis_sim.bag.writer import MESSAGE_RECORD_OVERHEAD


def _check_bag(path, written):
    """Every reader sees every message once, in order; metadata.yaml agrees with the files."""
    files = sorted(path.glob("*.mcap"), key=lambda p: int(p.stem.rsplit("_", 1)[1]))
    info = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["relative_file_paths"] == [p.name for p in files]
    assert [p.name for p in files] == [f"{path.name}_{i}.mcap" for i in range(len(files))]

    per_file = []
    for file in files:
        with open(file, "rb") as handle:
            reader = make_reader(handle)
            messages = [(c.topic, s.name, m.data, m.log_time) for s, c, m in reader.iter_messages(log_time_order=False)]
            assert reader.get_summary().statistics.message_count == len(messages)
        assert messages, f"{file.name} holds no message"
        per_file.append(messages)
    assert [m for chunk in per_file for m in chunk] == as_tuples(written)
    assert [f["message_count"] for f in info["files"]] == [len(m) for m in per_file]
    assert [f["starting_time"]["nanoseconds_since_epoch"] for f in info["files"]] == [m[0][3] for m in per_file]
    assert info["message_count"] == len(written)

    with Rosbag2Reader(path) as reader:
        assert [(c.topic, bytes(d), t) for c, t, d in reader.messages()] == [
            (w.topic, w.data, w.log_time_ns) for w in written
        ]
    bag = open_bag(path)
    assert [tuple(m) for m in bag] == as_tuples(written)
    assert bag.problems == []
    summary = bag_summary(path)
    assert summary.complete and summary.message_count == len(written)
    return files, per_file


@pytest.mark.parametrize("compression", ["none", "zstd"])
def test_split_by_size(tmp_path, compression):
    written = message_stream(4000)
    max_bytes = 40_000
    writer = record(tmp_path / "bag", written, max_bytes=max_bytes, chunk_size=8 * 1024, compression=compression)
    files, per_file = _check_bag(tmp_path / "bag", written)
    assert len(files) >= 3
    assert writer.files == files
    largest = max(len(w.data) for w in written) + MESSAGE_RECORD_OVERHEAD
    for file in files[:-1]:
        data_section = _data_section_bytes(file)
        assert data_section <= max_bytes + 200  # + the DataEnd record, last chunk header
        if compression == "none":
            # It was closed because the next message would not fit: it was nearly full.
            assert data_section > max_bytes - largest - 200


def _data_section_bytes(file) -> int:
    """Bytes before the summary, without the rosbag2 metadata record written at the end."""
    with open(file, "rb") as handle:
        data = handle.read()
        handle.seek(0)
        (meta,) = list(make_reader(handle).iter_metadata())
    # Footer: opcode(1) length(8) summary_start(8) summary_offset_start(8) crc(4), then magic(8).
    summary_start = struct.unpack_from("<Q", data, len(data) - 8 - 20)[0]
    meta_record = 9 + 4 + len(meta.name.encode()) + 4 + sum(
        8 + len(k.encode()) + len(v.encode()) for k, v in meta.metadata.items()
    )
    return summary_start - meta_record


def test_split_by_duration(tmp_path):
    written = message_stream(3500)  # 3.5 s at 1 kHz
    record(tmp_path / "bag", written, max_duration_s=1.0, chunk_size=8 * 1024)
    files, per_file = _check_bag(tmp_path / "bag", written)
    assert len(files) == 4
    for messages in per_file:
        assert messages[-1][3] - messages[0][3] < 1_000_000_000
    for earlier, later in zip(per_file, per_file[1:]):
        # the split came exactly when the next log time reached 1 s after the file start
        assert later[0][3] - earlier[0][3] >= 1_000_000_000
        assert later[0][3] - earlier[0][3] <= 1_000_000_000 + DT_NS


def test_split_by_size_and_duration_together(tmp_path):
    written = message_stream(3000)
    record(tmp_path / "bag", written, max_duration_s=0.7, max_bytes=30_000, chunk_size=4096)
    files, per_file = _check_bag(tmp_path / "bag", written)
    assert len(files) >= 5


def test_a_message_larger_than_max_bytes_gets_a_file_of_its_own(tmp_path):
    from recording_helpers import ENCODER_TOPIC, ENCODER_TYPE

    from flexaxis_sim.bag.writer import BagWriter

    with BagWriter(tmp_path / "bag", max_bytes=1024, compression="none") as bag:
        bag.add_topic(ENCODER_TOPIC, ENCODER_TYPE)
        payloads = [bytes([i]) * 3000 for i in range(3)]  # opaque payloads: the writer never decodes
        for i, payload in enumerate(payloads):
            bag.write(ENCODER_TOPIC, payload, i)
    assert len(bag.files) == 3
    assert [m.data for m in open_bag(tmp_path / "bag")] == payloads


def _traced_growth(path, chunks: int, early: int, **writer_args) -> int:
    """Python memory the writer holds after ``chunks`` chunks minus after ``early`` (a chunk per message pair)."""
    import tracemalloc

    from recording_helpers import ENCODER_TOPIC, ENCODER_TYPE, SETPOINT_TOPIC, SETPOINT_TYPE, T0_NS

    from flexaxis_sim.bag.writer import BagWriter

    payload = bytes(40)
    tracemalloc.start()
    try:
        with BagWriter(path, compression="none", chunk_interval_s=3600.0, **writer_args) as bag:
            bag.add_topic(SETPOINT_TOPIC, SETPOINT_TYPE)
            bag.add_topic(ENCODER_TOPIC, ENCODER_TYPE)
            for k in range(chunks):
                if k == early:
                    held = tracemalloc.get_traced_memory()[0]
                bag.write(SETPOINT_TOPIC, payload, T0_NS + 2 * k * DT_NS)
                bag.write(ENCODER_TOPIC, payload, T0_NS + (2 * k + 1) * DT_NS)
                bag.flush()
            return tracemalloc.get_traced_memory()[0] - held
    finally:
        tracemalloc.stop()


def test_a_split_bounds_the_memory_of_a_long_recording(tmp_path):
    """MCAP keeps each chunk's index for the file's summary: the writer's memory grows with the chunks of a file
    (two channels: hundreds of bytes a chunk; the monitor closes two chunks a second) and a split frees it."""
    chunks, early = 3000, 600
    whole = _traced_growth(tmp_path / "whole", chunks, early)
    split = _traced_growth(tmp_path / "split", chunks, early, max_duration_s=500 * 2 * DT_NS / 1e9)  # 500 chunks a file
    assert len(list((tmp_path / "split").glob("*.mcap"))) == chunks // 500
    assert whole > 200 * (chunks - early), whole  # the index grows with every chunk of a file
    assert split < 0.3 * whole, (split, whole)  # bounded by one file's index
