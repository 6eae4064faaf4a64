"""Graph behaviour over real DDS: servo-rate streaming, preemption, bad input, shutdown."""

from __future__ import annotations

import math
import signal
import time

import numpy as np
import pytest
from trajectory_msgs.msg import JointTrajectory

from flexaxis_msgs_py import qos, topics
from flexaxis_msgs_py.cdr import decode_setpoint
from flexaxis_sim.bag.reader import open_bag
from flexaxis_sim.graph.client import GoalRejected

pytestmark = pytest.mark.graph
PERIOD_NS = 1_000_000


class SetpointLog:
    """A reliable test subscriber that keeps every setpoint with its arrival time."""

    def __init__(self, client):
        self.raw = []
        self.arrivals = []
        client.node.create_subscription(JointTrajectory, topics.SETPOINT, self._on, qos.SETPOINT_QOS, raw=True)

    def _on(self, data: bytes) -> None:
        self.raw.append(data)
        self.arrivals.append(time.monotonic_ns())

    @property
    def samples(self):
        return [decode_setpoint(d) for d in self.raw]

    def __len__(self) -> int:
        return len(self.raw)

    def arrays(self):
        stamps = np.array([s.stamp_ns for s in self.samples], dtype=np.int64)
        p = np.array([s.position[0] for s in self.samples])
        v = np.array([s.velocity[0] for s in self.samples])
        a = np.array([s.acceleration[0] for s in self.samples])
        return stamps, p, v, a


def test_realtime_stream_loses_nothing_and_does_not_drift(start_graph):
    graph, client = start_graph({"/**": {"pacing": "realtime"}}, nodes=("axis", "planner"))
    log = SetpointLog(client)
    client.spin_until(lambda: len(log) > 100, 10.0)
    start = len(log)
    client.spin_until(lambda: False, 10.0)
    stamps = np.array([s.stamp_ns for s in log.samples[start:]], dtype=np.int64)
    arrivals = np.array(log.arrivals[start:], dtype=np.int64)
    assert stamps.size >= 9000
    assert np.all(np.diff(stamps) == PERIOD_NS), "every stamp is one period after the last"
    lag = (arrivals - arrivals[0]) - (stamps - stamps[0])
    assert abs(np.median(lag[-1000:]) - np.median(lag[:1000])) < 20e6, "stamps follow the wall clock"
    axis = client.axis_statuses[-1]
    assert int(axis.values["lost"]) == 0 and int(axis.values["duplicates"]) == 0


def test_preemption_keeps_the_stream_continuous(start_graph):
    _, client = start_graph({"/**": {"pacing": "realtime"}, "planner": {"law": "jerk"}}, nodes=("axis", "planner"))
    log = SetpointLog(client)
    first = client.send_goal(["x"], [0.9])
    client.spin_until(lambda: False, 0.45)
    second = client.send_goal(["x"], [0.3])
    client.spin_until(lambda: len(log) and decode_setpoint(log.raw[-1]).stamp_ns > second.start_ns + 3e9, 20.0)
    stamps, p, v, a = log.arrays()
    assert np.all(np.diff(stamps) == PERIOD_NS)
    k = int(np.searchsorted(stamps, second.start_ns))
    assert 0 < k < stamps.size - 10 and first.start_ns < second.start_ns
    dt = 1e-3
    assert np.max(np.abs(v)) <= 2.0 * (1 + 1e-9) and np.max(np.abs(a)) <= 4.0 * (1 + 1e-9)
    for name, x, bound in (("position", p, 2.0 * dt), ("velocity", v, 4.0 * dt), ("acceleration", a, 4.0 * 9.8 * dt)):
        jumps = np.abs(np.diff(x))
        assert np.max(jumps[k - 3 : k + 3]) <= bound * (1 + 1e-6), f"{name} jumps at the preemption"
    assert math.isclose(p[-1], 0.3, abs_tol=1e-12) and abs(v[-1]) < 1e-12


def test_bad_goals_and_parameters_are_rejected_and_streaming_goes_on(start_graph):
    _, client = start_graph({"/**": {"pacing": "realtime"}}, nodes=("axis", "planner"))
    log = SetpointLog(client)
    bad = [
        (["x"], [float("nan")], "must be finite"),
        (["q"], [0.5], "unknown joints"),
        (["x"], [1.5], "outside the stroke"),
        (["x"], [-0.2], "outside the stroke"),
    ]
    for joints, targets, reason in bad:
        with pytest.raises(GoalRejected, match=reason):
            client.send_goal(joints, targets)
    empty = JointTrajectory(joint_names=["x"])
    seen = len(client.statuses)
    client.goal_pub.publish(empty)
    assert client.spin_until(
        lambda: any("points is empty" in r.values.get("reason", "") for r in client.statuses[seen:]), 5.0
    )
    for name, value, reason in (
        ("law", "bogus", "law must be one of"),
        ("frequency_hz", -1.0, "frequency_hz must be in"),
        ("damping_ratio", 1.0, "damping_ratio must be in"),
        ("max_velocity", [0.0], "max_velocity must be in"),
        ("max_acceleration", [float("inf")], "max_acceleration must be finite"),
    ):
        ((ok, text),) = client.set_parameters("planner", {name: value})
        assert not ok and reason in text, (name, text)
    count = len(log)
    client.spin_until(lambda: len(log) > count + 200, 5.0)
    assert len(log) > count + 200, "the planner keeps streaming"
    good = client.send_goal(["x"], [0.2])
    assert good.law == "jerk"


def test_bad_parameter_at_start_exits_with_the_reason(tmp_path):
    import subprocess
    import sys

    result = subprocess.run(
        [sys.executable, "-m", "flexaxis_planner.ros.node", "--ros-args", "-p", "frequency_hz:=-3.0"],
        capture_output=True, text=True, timeout=30,
    )
    assert result.returncode == 2
    assert "frequency_hz must be in (0, 10000]" in result.stderr


def _bag_counts(path):
    bag = open_bag(path)
    counts = {}
    for message in bag:
        counts[message.topic] = counts.get(message.topic, 0) + 1
    return bag, counts


def test_sigterm_leaves_a_complete_bag(start_graph, bag_path):
    from rosbags.rosbag2 import Reader

    graph, client = start_graph({"/**": {"pacing": "lockstep"}, "planner": {"law": "zv"}, "monitor": {"settle_s": 0.5}})
    move = client.send_goal(["x"], [0.5])
    client.wait_report(move, timeout_s=30)
    monitor = graph.processes["monitor"]
    monitor.send_signal(signal.SIGTERM)
    assert monitor.wait(timeout=15) == 0
    bag, counts = _bag_counts(bag_path)
    assert bag.complete
    with Reader(bag_path) as reader:
        rosbags_counts = {c.topic: c.msgcount for c in reader.connections}
    assert rosbags_counts["/flexaxis/setpoint"] == counts["/flexaxis/setpoint"] > 500
    assert counts["/flexaxis/move_report"] >= 1
    import yaml

    custom = yaml.safe_load((bag_path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]["custom_data"]
    recorded = sum(int(custom[f"setpoint_{k}"]) for k in ("received", "duplicates", "out_of_order"))
    assert recorded == counts["/flexaxis/setpoint"]


def test_kill_9_leaves_a_bag_readable_to_the_last_chunk(start_graph, bag_path):
    graph, client = start_graph({"/**": {"pacing": "realtime"}})
    client.spin_until(lambda: False, 3.0)
    graph.processes["monitor"].send_signal(signal.SIGKILL)
    graph.processes["monitor"].wait(timeout=5)
    bag, counts = _bag_counts(bag_path)
    assert not bag.complete
    assert counts.get("/flexaxis/setpoint", 0) > 500
    stamps = [decode_setpoint(m.data).stamp_ns for m in open_bag(bag_path).messages(["/flexaxis/setpoint"])]
    assert stamps == sorted(stamps)


def test_monitor_splits_files_at_the_duration_limit(start_graph, bag_path):
    from rosbags.rosbag2 import Reader

    graph, client = start_graph({"/**": {"pacing": "realtime"}, "monitor": {"max_duration_s": 1.0}})
    client.spin_until(lambda: False, 3.5)
    monitor = graph.processes["monitor"]
    monitor.send_signal(signal.SIGINT)
    assert monitor.wait(timeout=15) == 0
    files = sorted(bag_path.glob("*.mcap"))
    assert len(files) >= 3
    bag, counts = _bag_counts(bag_path)
    assert bag.complete
    with Reader(bag_path) as reader:
        assert sum(c.msgcount for c in reader.connections if c.topic == "/flexaxis/setpoint") == counts["/flexaxis/setpoint"]
    stamps = [decode_setpoint(m.data).stamp_ns for m in open_bag(bag_path).messages(["/flexaxis/setpoint"])]
    assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps)
