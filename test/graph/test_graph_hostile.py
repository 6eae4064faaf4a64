"""Hostile traffic into a live graph (issue 16): a goal flood, and a fuzz of random goals and
setpoints. Afterwards every node is alive and streaming, and no setpoint of the planner or
encoder value of the axis is non-finite or outside the stroke (the axis's with its margin)."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from flexaxis_msgs_py import qos, topics
from flexaxis_sim.nodes.setpoint_guard import POSITION_MARGIN
from light_realtime import REALTIME

pytestmark = pytest.mark.graph
FUZZ_FRAME = "fuzz"


class Streams:
    """The planner's setpoints (not ours: their frame is not FUZZ_FRAME) and the axis's encoder values."""

    def __init__(self, client):
        self.setpoints: list[tuple[int, float, float, float, int]] = []  # stamp, p, v, a, arrival
        self.encoder: list[float] = []
        node = client.node
        node.create_subscription(JointTrajectory, topics.SETPOINT, self._on_setpoint, qos.SETPOINT_QOS, raw=True)
        node.create_subscription(JointState, topics.JOINT_STATES, self._on_encoder, qos.monitoring_qos("realtime"), raw=True)

    def _on_setpoint(self, data: bytes) -> None:
        msg = deserialize_message(data, JointTrajectory)
        if msg.header.frame_id == FUZZ_FRAME:
            return
        point = msg.points[0]
        stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        self.setpoints.append((stamp, point.positions[0], point.velocities[0], point.accelerations[0], time.monotonic_ns()))

    def _on_encoder(self, data: bytes) -> None:
        self.encoder.extend(deserialize_message(data, JointState).position)


def goal(names, targets, stamp_ns=0) -> JointTrajectory:
    msg = JointTrajectory()
    msg.header.stamp = Time(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9)
    msg.joint_names = list(names)
    msg.points = [JointTrajectoryPoint(positions=[float(t) for t in targets])]
    return msg


def test_a_goal_flood_neither_starves_the_servo_stream_nor_loses_the_latest_goal(start_graph):
    """Measured where the stream is made and where it is used: the planner's own tick lateness and the
    axis's count of lost setpoints (this client, the flooder, is itself too busy to time the stream)."""
    _, client = start_graph({"/**": {"pacing": "realtime"}, "planner": {"law": "zv"}}, nodes=("axis", "planner"))
    setpoints: list[bytes] = []  # counted, not decoded: the flooder keeps its CPU for the flood
    counter = client.node.create_subscription(JointTrajectory, topics.SETPOINT, setpoints.append, qos.SETPOINT_QOS, raw=True)
    client.spin_until(lambda: len(setpoints) > 200 and client.axis_statuses, 10.0)
    client.node.destroy_subscription(counter)  # on 2 cores a flooder decoding the stream would starve the axis
    axis_before = dict(client.axis_statuses[-1].values)
    beats = [r.values for r in client.statuses if r.values.get("event") == "heartbeat"]
    worst_before = float(beats[-1]["worst_lateness_s"]) if beats else 0.0  # the node's life: its start too
    sent, end = 0, time.monotonic() + 3.0
    while time.monotonic() < end:  # ~2 kHz of goals, alternating targets; this client keeps receiving
        for _ in range(10):
            client.goal_pub.publish(goal(["x"], [0.2 + 0.6 * (sent % 2)]))
            sent += 1
        batch_end = time.monotonic() + 0.005
        while time.monotonic() < batch_end:
            client.executor.spin_once(timeout_sec=0.001)
    seen = len(client.axis_statuses), len(client.statuses)
    last = client.send_goal(["x"], [0.77])  # the latest wins, answered in time
    assert last.targets[0] == pytest.approx(0.77)

    def after_flood() -> tuple[list[dict], list[dict]]:
        """Axis statuses and planner heartbeats received after the flood, but for the first of each (it may
        have been sent before the flood's end)."""
        axis = [r.values for r in client.axis_statuses[seen[0]:] if "lost" in r.values][1:]
        beats = [r.values for r in client.statuses[seen[1]:] if r.values.get("event") == "heartbeat"][1:]
        return axis, beats

    assert client.spin_until(lambda: all(after_flood()), 10.0), "no axis status or planner heartbeat after the flood"
    axis, planner = (values[-1] for values in after_flood())
    # before: no setpoint for 8.8 s of a 10 s flood at 1 kHz, 2 s late afterwards
    worst = float(planner["worst_lateness_s"])
    assert worst < 0.5 or worst == worst_before, f"the planner sent a tick {worst:.2f} s late during {sent} goals"
    for key in ("lost", "streams_lost"):
        assert int(axis[key]) == int(axis_before[key]), (key, axis_before[key], axis[key], sent)
    assert int(axis["received"]) > int(axis_before["received"]) + 2000  # most of the 3 s flood at 1 kHz, none lost
    assert sent > 1000 and int(planner["goals_superseded"]) > 0


names = st.one_of(st.just(["x"]), st.lists(st.text(max_size=8), max_size=3), st.just(["x" * 100_000]))
values = st.one_of(
    st.floats(min_value=0.0, max_value=1.0),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([5e-324, -5e-324, 2.2250738585072014e-308, 1.7e308, -1.7e308, 1.0 + 1e-12, -1e-300]),
)
stamp_offsets = st.one_of(st.integers(-2 * 10**9, 2 * 10**9), st.integers(-(2**62), 2**62), st.just(0))
message = st.tuples(st.booleans(), names, st.lists(values, max_size=3), st.lists(values, max_size=3), stamp_offsets,
                    st.integers(1, 3))


def test_fuzz_random_goals_and_setpoints_into_a_live_graph(start_graph):
    graph, client = start_graph({"/**": REALTIME, "planner": {"law": "zvd"}})
    streams = Streams(client)
    setpoint_pub = client.node.create_publisher(JointTrajectory, topics.SETPOINT, qos.SETPOINT_QOS)
    client.spin_until(lambda: len(streams.setpoints) > 100, 10.0)

    @settings(max_examples=150, deadline=None, database=None, derandomize=True,
              suppress_health_check=list(HealthCheck))
    @given(st.lists(message, min_size=1, max_size=8))
    def publish(batch):
        for is_goal, joint_names, positions, rates, offset, points in batch:
            if is_goal:
                client.goal_pub.publish(goal(joint_names, positions, max(0, time.time_ns() + offset)))
                continue
            last = streams.setpoints[-1][0] if streams.setpoints else time.time_ns()
            stamp = min(max(0, last + offset), 2**63 - 1)
            msg = goal(joint_names, positions, stamp)
            msg.header.frame_id = FUZZ_FRAME
            msg.points = [JointTrajectoryPoint(positions=positions, velocities=rates, accelerations=rates[::-1])] * points
            setpoint_pub.publish(msg)
        client.executor.spin_once(timeout_sec=0.001)

    publish()
    graph.check_alive()
    before = len(streams.setpoints), len(streams.encoder)
    client.spin_until(lambda: False, 1.5)
    graph.check_alive()  # every node alive ...
    assert len(streams.setpoints) - before[0] > 100 and len(streams.encoder) - before[1] > 100  # ... and streaming
    p = np.array([s[1] for s in streams.setpoints])
    v = np.array([s[2] for s in streams.setpoints])
    a = np.array([s[3] for s in streams.setpoints])
    assert np.all(np.isfinite(p) & np.isfinite(v) & np.isfinite(a))
    assert p.min() >= 0.0 and p.max() <= 1.0  # the planner's stroke
    assert np.all(np.abs(v) <= 2.0 * (1 + 1e-9)) and np.all(np.abs(a) <= 4.0 * (1 + 1e-9))
    encoder = np.array(streams.encoder)
    assert np.all(np.isfinite(encoder))
    assert encoder.min() >= -POSITION_MARGIN and encoder.max() <= 1.0 + POSITION_MARGIN  # the axis's bounds
    assert math.isfinite(float(client.axis_statuses[-1].values["rejected"]))
    rejected = max(int(r.values["rejected"]) for r in client.axis_statuses)
    assert rejected > 0, [(r.message, r.values.get("last_rejection")) for r in client.axis_statuses[-3:]]


def test_loss_counts_of_a_preempting_soak_match_the_bag(start_graph, bag_path):
    """Issue 16, item 9: 20 moves each preempted after 250 ms. Before: each preempted move claimed
    its whole unsent window as lost (about 10^3 per move); now the losses the reports name are
    at most the setpoints missing from the bag's own recording."""
    from flexaxis_sim.bag.reader import open_bag

    graph, client = start_graph({"/**": {"pacing": "realtime"}, "planner": {"law": "zvd"}, "monitor": {"settle_s": 0.5}})
    moves = []
    for k in range(20):
        moves.append(client.send_goal(["x"], [0.2 + 0.6 * (k % 2)]))
        client.spin_until(lambda: False, 0.25)
    client.wait_report(moves[-1], timeout_s=30)
    assert graph.stop()["monitor"] == 0
    reports = [r for r in client.reports if r.values.get("move_id") in {str(m.move_id) for m in moves}]
    assert len(reports) == 20 and sum(r.values["preempted"] in ("True", "true") for r in reports) == 19
    bag = open_bag(bag_path)
    stamps = sorted({_stamp(m.data) for m in bag.messages(['/' + topics.SETPOINT])})
    first, last = moves[0].start_ns, moves[-1].start_ns
    recorded = [s for s in stamps if first <= s < last]
    missing_in_bag = (last - first) // 1_000_000 - len(recorded)
    reported = sum(int(r.values["lost_setpoints"]) for r in reports[:-1])
    assert reported <= missing_in_bag, (reported, missing_in_bag)


def _stamp(data: bytes) -> int:
    from flexaxis_msgs_py.cdr import header_stamp_ns

    return header_stamp_ns(data)
