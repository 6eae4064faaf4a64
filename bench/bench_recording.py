"""Write rate of BagWriter against the plain mcap Writer, on 1 kHz-like setpoint/encoder traffic.

Both writers get the same pre-serialized messages (JointTrajectory setpoints and
JointState encoder samples, alternating, 1 ms apart), the same schemas and channel
metadata, the same chunk size and compression. The mcap Writer is the peer: it has no
time-based chunk closing, no flush to the OS per chunk, no splitting, no metadata.yaml and
no locking. The ratio is BagWriter's rate divided by the peer's, measured in the same run
(best of ``repeats``). The read rate of BagReader is compared the same way with the mcap
reader (file order) and rosbags' rosbag2 Reader on the bag BagWriter wrote.

Run: ``.venv/bin/python bench/bench_recording.py [--messages N]``
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

from mcap.writer import CompressionType, Writer

from flexaxis_sim.bag import msgdefs
from flexaxis_sim.bag.qos_yaml import offered_qos_profiles_yaml
from flexaxis_sim.bag.writer import BagWriter

TOPICS = (
    ("/flexaxis/setpoint", "trajectory_msgs/msg/JointTrajectory"),
    ("/flexaxis/encoder", "sensor_msgs/msg/JointState"),
)
CHUNK_SIZE = 1024 * 1024
T0_NS = 1_700_000_000_000_000_000


def make_messages(count: int) -> list[tuple[str, bytes, int]]:
    """``count`` serialized messages, alternating setpoint / encoder, 1 ms apart."""
    from builtin_interfaces.msg import Duration
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    out = []
    for k in range(count):
        t = T0_NS + k * 1_000_000
        sec, nanosec = divmod(t, 1_000_000_000)
        if k % 2 == 0:
            msg = JointTrajectory(joint_names=["x"])
            msg.points = [JointTrajectoryPoint(
                positions=[1e-3 * k], velocities=[0.4], accelerations=[2.0],
                time_from_start=Duration(sec=0, nanosec=1_000_000))]
            topic = TOPICS[0][0]
        else:
            msg = JointState(name=["x"], position=[1e-3 * k - 1e-6], velocity=[0.4], effort=[0.1])
            topic = TOPICS[1][0]
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
        out.append((topic, serialize_message(msg), t))
    return out


def write_bagwriter(path: Path, messages, compression: str) -> float:
    start = time.perf_counter()
    with BagWriter(path, chunk_size=CHUNK_SIZE, compression=compression) as bag:
        for topic, type_name in TOPICS:
            bag.add_topic(topic, type_name)
        write = bag.write
        for topic, data, t in messages:
            write(topic, data, t)
    return time.perf_counter() - start


def write_plain_mcap(path: Path, messages, compression: str) -> float:
    kinds = {"none": CompressionType.NONE, "zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4}
    path.mkdir()
    start = time.perf_counter()
    with open(path / "plain.mcap", "wb") as stream:
        writer = Writer(stream, chunk_size=CHUNK_SIZE, compression=kinds[compression])
        writer.start(profile="ros2", library="bench")
        channels = {}
        for topic, type_name in TOPICS:
            schema = writer.register_schema(type_name, "ros2msg", msgdefs.message_definition(type_name).encode())
            channels[topic] = writer.register_channel(
                topic, "cdr", schema,
                {"offered_qos_profiles": offered_qos_profiles_yaml(None),
                 "topic_type_hash": msgdefs.type_description_hash(type_name)},
            )
        add = writer.add_message
        for topic, data, t in messages:
            add(channels[topic], t, data, t)
        writer.finish()
    return time.perf_counter() - start


def read_ours(path: Path) -> float:
    from flexaxis_sim.bag.reader import open_bag

    start = time.perf_counter()
    count = sum(1 for _ in open_bag(path))
    elapsed = time.perf_counter() - start
    assert count > 0
    return elapsed


def read_mcap(path: Path) -> float:
    from mcap.reader import make_reader

    start = time.perf_counter()
    for file in sorted(path.glob("*.mcap")):
        with open(file, "rb") as handle:
            for _ in make_reader(handle).iter_messages(log_time_order=False):
                pass
    return time.perf_counter() - start


def read_rosbags(path: Path) -> float:
    from rosbags.rosbag2 import Reader

    start = time.perf_counter()
    with Reader(path) as reader:
        for _ in reader.messages():
            pass
    return time.perf_counter() - start


def _size(path: Path) -> int:
    return sum(p.stat().st_size for p in path.glob("*.mcap"))


def run(messages: int = 100_000, repeats: int = 3) -> dict:
    """Write: messages/s of both writers for "zstd" and "none", ratio = ours / plain mcap.
    Read ("read"): messages/s of BagReader, the mcap reader and rosbags on one zstd bag."""
    data = make_messages(messages)
    results: dict[str, dict[str, float]] = {}
    root = Path(tempfile.mkdtemp(prefix="bench_recording_"))
    try:
        for compression in ("zstd", "none"):
            best = {"bagwriter": float("inf"), "mcap": float("inf")}
            sizes = {}
            for rep in range(repeats):
                for name, fn in (("bagwriter", write_bagwriter), ("mcap", write_plain_mcap)):
                    path = root / f"{name}_{compression}_{rep}"
                    best[name] = min(best[name], fn(path, data, compression))
                    sizes[name] = _size(path)
                    shutil.rmtree(path)
            results[compression] = {
                "messages": messages,
                "bagwriter_msgs_per_s": messages / best["bagwriter"],
                "mcap_msgs_per_s": messages / best["mcap"],
                "ratio": best["mcap"] / best["bagwriter"],
                "bagwriter_bytes": sizes["bagwriter"],
                "mcap_bytes": sizes["mcap"],
            }
        # Read rates of the same zstd bag: BagReader against the mcap reader and rosbags.
        path = root / "read"
        write_bagwriter(path, data, "zstd")
        best = {name: min(fn(path) for _ in range(repeats))
                for name, fn in (("BagReader", read_ours), ("mcap", read_mcap), ("rosbags", read_rosbags))}
        results["read"] = {
            "messages": messages,
            **{f"{name}_msgs_per_s": messages / t for name, t in best.items()},
            "ratio_vs_mcap": best["mcap"] / best["BagReader"],
            "ratio_vs_rosbags": best["rosbags"] / best["BagReader"],
        }
    finally:
        shutil.rmtree(root, ignore_errors=True)
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--messages", type=int, default=100_000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    results = run(args.messages, args.repeats)
    print(f"{'compression':<12}{'BagWriter msg/s':>17}{'mcap Writer msg/s':>19}{'ratio':>8}{'BagWriter MB':>14}{'mcap MB':>9}")
    for compression in ("zstd", "none"):
        r = results[compression]
        print(
            f"{compression:<12}{r['bagwriter_msgs_per_s']:>17,.0f}{r['mcap_msgs_per_s']:>19,.0f}"
            f"{r['ratio']:>8.2f}{r['bagwriter_bytes'] / 1e6:>14.2f}{r['mcap_bytes'] / 1e6:>9.2f}"
        )
    print(f"({results['zstd']['messages']} messages each, best of {args.repeats}; ratio = BagWriter rate / mcap Writer rate)")
    r = results["read"]
    print()
    print(f"{'read (zstd)':<12}{'BagReader msg/s':>17}{'mcap reader msg/s':>19}{'rosbags msg/s':>15}")
    print(f"{'':<12}{r['BagReader_msgs_per_s']:>17,.0f}{r['mcap_msgs_per_s']:>19,.0f}{r['rosbags_msgs_per_s']:>15,.0f}")
    print(f"(ratios: BagReader / mcap reader {r['ratio_vs_mcap']:.2f}, BagReader / rosbags {r['ratio_vs_rosbags']:.2f})")


if __name__ == "__main__":
    main()
