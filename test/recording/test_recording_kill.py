"""kill -9 of a recording process: every chunk closed before the kill is readable."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from rosbags.rosbag2 import Reader as Rosbag2Reader

from flexaxis_sim.bag.messages import deserialize
from flexaxis_sim.bag.reader import open_bag
from flexaxis_sim.bag.recovery import recover_bag

CHUNK_INTERVAL_S = 0.2

CHILD = textwrap.dedent(
    """
    import sys, time
    from flexaxis_msgs_py.message_cdr import serialize
    from sensor_msgs.msg import JointState
    from flexaxis_sim.bag.writer import BagWriter

    bag = BagWriter(sys.argv[1], chunk_interval_s={interval}, max_bytes=int(sys.argv[2]) or None)
    bag.add_topic("/flexaxis/encoder", "sensor_msgs/msg/JointState")
    k = 0
    while True:
        for _ in range(10):
            msg = JointState(name=["x"], position=[k * 1e-3], velocity=[2.0 * k], effort=[-1.0])
            msg.header.stamp.sec = k
            bag.write("/flexaxis/encoder", serialize(msg), 1_000_000 * k)
            k += 1
        print(k, time.monotonic(), flush=True)
        time.sleep(0.005)
    """
).format(interval=CHUNK_INTERVAL_S)


def _run_and_kill(tmp_path: Path, max_bytes: int) -> tuple[Path, list[tuple[int, float]], float]:
    script = tmp_path / "child.py"
    script.write_text(CHILD)
    bag_path = tmp_path / "bag"
    child = subprocess.Popen(
        [sys.executable, str(script), str(bag_path), str(max_bytes)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        first = child.stdout.readline()  # blocks until the child has written messages
        assert first, child.stderr.read()
        time.sleep(1.5)
        killed_at = time.monotonic()
        os.kill(child.pid, signal.SIGKILL)
        out, _ = child.communicate(timeout=10)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert child.returncode == -signal.SIGKILL
    progress = [(int(k), float(t)) for k, t in (line.split() for line in (first + out).splitlines())]
    return bag_path, progress, killed_at


@pytest.mark.parametrize("max_bytes", [0, 64 * 1024], ids=["one-file", "split"])
def test_kill_9_leaves_a_readable_prefix(tmp_path, max_bytes):
    bag_path, progress, killed_at = _run_and_kill(tmp_path, max_bytes)
    bag = open_bag(bag_path)
    messages = list(bag)
    assert len(messages) > 0
    stamps = []
    for message in messages:
        msg = deserialize(message.data, message.type_name)  # intact CDR
        k = msg.header.stamp.sec
        assert list(msg.position) == [k * 1e-3] and list(msg.velocity) == [2.0 * k]
        assert message.log_time_ns == 1_000_000 * k
        stamps.append(k)
    assert stamps == list(range(len(stamps))), "messages must be complete and in order"

    # Anything written more than one chunk interval (plus scheduling slack) before the kill
    # had its chunk closed and handed to the OS.
    safe = [k for k, t in progress if t <= killed_at - CHUNK_INTERVAL_S - 0.3]
    assert safe, "the child wrote too little to judge"
    assert len(messages) >= safe[-1]
    assert len(messages) <= progress[-1][0]
    assert any("without summary and footer" in p or "cut off" in p for p in bag.problems)

    # The recovered copy is a finished bag that rosbags reads in full.
    recover_bag(bag_path, tmp_path / "recovered")
    with Rosbag2Reader(tmp_path / "recovered") as reader:
        assert [bytes(d) for _, _, d in reader.messages()] == [m.data for m in messages]

    info = yaml.safe_load((bag_path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    files = sorted(bag_path.glob("*.mcap"), key=lambda p: int(p.stem.rsplit("_", 1)[1]))
    assert info["relative_file_paths"] == [p.name for p in files]
    if max_bytes:
        assert len(files) >= 2
        for file in files[:-1]:  # finished files are complete for every MCAP reader
            with open(file, "rb") as handle:
                reader = make_reader(handle)
                assert reader.get_summary().statistics.message_count > 0
                assert sum(1 for _ in reader.iter_messages()) == reader.get_summary().statistics.message_count
