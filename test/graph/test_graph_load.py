"""The graph under load and losing a node: realtime streaming beside CPU hogs, an axis killed mid-move."""

from __future__ import annotations

import re
import signal
import time

import numpy as np
import pytest
import yaml

from flexaxis_msgs_py.cdr import decode_joint_state, decode_setpoint
from flexaxis_sim.bag.reader import open_bag
from flexaxis_sim.graph.load import CpuHogs
from light_realtime import REALTIME, SERVO_RATE_HZ

pytestmark = pytest.mark.graph
PERIOD_NS = 1_000_000
STREAM_S = 20.0
MOVES = 5


def missing_in(stamps: list[int]) -> int:
    """Ticks absent between the first and the last stamp (an independent count of the loss)."""
    unique = np.unique(np.array(stamps, dtype=np.int64))
    return int((unique[-1] - unique[0]) // PERIOD_NS + 1 - unique.size)


def test_realtime_streaming_under_cpu_load_counts_every_lost_sample(start_graph, bag_path):
    with CpuHogs(max_s=300) as hogs:
        graph, client = start_graph({"/**": {"pacing": "realtime"}, "planner": {"law": "zvd"}, "monitor": {"settle_s": 0.5}})
        started, targets, reports = time.monotonic(), [0.6, 0.1], []
        # At least STREAM_S of streaming and at least MOVES reports: a starved graph takes longer per move,
        # it is waited for (each report has its own time-out), never judged by how many fit in a fixed time.
        while time.monotonic() - started < STREAM_S or len(reports) < MOVES:
            move = client.send_goal(["x"], [targets[len(reports) % 2]])
            reports += client.wait_report(move, timeout_s=30)
        assert hogs.running() == hogs.count
        client.watch = None  # the planner stops first, so that the axis's counts are final
        graph.processes["planner"].send_signal(signal.SIGTERM)
        graph.processes["planner"].wait(timeout=15)
        seen = len(client.axis_statuses)
        client.spin_until(lambda: len(client.axis_statuses) > seen + 1, 10.0)
        axis_status = [r for r in client.axis_statuses if "lost" in r.values][-1]
        codes = graph.stop(signal.SIGTERM)
    assert codes == {"planner": 0, "axis": 0, "monitor": 0}
    assert not graph.merged_params.exists()  # the merged parameter file goes with the graph
    # The monitor's loss counts equal what its recording shows missing, stream by stream.
    custom = yaml.safe_load((bag_path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]["custom_data"]
    bag = open_bag(bag_path)
    setpoints = [decode_setpoint(m.data).stamp_ns for m in bag.messages(["/flexaxis/setpoint"])]
    measured = [decode_joint_state(m.data).stamp_ns for m in bag.messages(["/flexaxis/load_states"])]
    assert int(custom["setpoint_lost"]) == missing_in(setpoints)
    assert int(custom["measured_lost"]) == missing_in(measured)
    for report in reports:  # each report's loss is the window's missing stamps in the recording
        start, end = int(report.values["start_stamp_ns"]), None
        end = start + round((float(report.values["duration_s"]) + 0.5) * 1e3) * PERIOD_NS
        window = (end - start) // PERIOD_NS + 1
        assert int(report.values["lost_setpoints"]) == window - len({s for s in setpoints if start <= s <= end})
        lost = int(report.values["lost_setpoints"]) + int(report.values["lost_encoder"])
        assert ("measurement incomplete" in report.message) == (lost > 0)
    # The axis reports its gaps (a starved axis finds the oldest of its 1000-deep queue overwritten):
    # every tick from its first answer to the recording's last setpoint is received, counted lost, or
    # skipped by a new start after a gap beyond its 1 s horizon, except a tail lost after the last tick
    # it received, which no later stamp reveals (at most its queue depth and the stop).
    span = (max(setpoints) - min(measured)) // PERIOD_NS + 1
    counts = axis_status.values
    accounted = int(counts["received"]) + int(counts["lost"]) + int(counts["skipped"])
    assert int(counts["stamp_jumps"]) > 0 or int(counts["skipped"]) == 0  # only a new start skips
    assert accounted >= span - 2000, (accounted, span, axis_status.values)


def test_axis_killed_mid_move_is_reported_within_a_second_and_a_restarted_axis_is_picked_up(start_graph):
    graph, client = start_graph({"/**": REALTIME, "planner": {"law": "zvd"}, "monitor": {"settle_s": 1.0}})
    move = client.send_goal(["x"], [0.9])
    client.spin_until(lambda: False, 0.4)
    client.watch = None  # the axis dies on purpose
    graph.processes["axis"].send_signal(signal.SIGKILL)
    killed = time.monotonic()

    def silent():
        return [r for r in client.statuses if r.values.get("event") == "axis_silent"]

    def reported():
        return [r for r in client.reports if r.values.get("move_id") == str(move.move_id)]

    (event, *_) = client.spin_until(silent, 5.0)
    planner_s = time.monotonic() - killed
    (report,) = client.spin_until(reported, 5.0)
    monitor_s = time.monotonic() - killed
    # The planner noticed within a second of the axis's last answer (its own clock, in its message), less what its
    # silence check itself ran late (a process starved beside a hog: the scheduler's delay, said in the event) …
    noticed_after_s = float(re.search(r"no encoder answer for ([0-9.]+) s", event.message).group(1))
    check_late_s = float(event.values["check_late_s"])
    assert noticed_after_s - check_late_s < 1.0, (event.message, check_late_s)
    # … and both reports reached this client soon after (its own delays included on a loaded machine).
    assert planner_s < 2.0 and monitor_s < 2.0, (planner_s, monitor_s)
    assert int(report.values["lost_encoder"]) > 0.5 * SERVO_RATE_HZ and "measurement incomplete" in report.message
    assert graph.processes["planner"].poll() is None and graph.processes["monitor"].poll() is None

    client.axis_statuses.clear()  # readiness from the new axis's own statuses, not the killed one's last
    graph.start_node("axis")
    assert client.spin_until(lambda: any(r.values.get("event") == "axis_back" for r in client.statuses), 30.0)
    client.wait_for_nodes(timeout_s=30.0)  # the new axis's streams reach the monitor too
    again = client.send_goal(["x"], [0.2])
    (after,) = client.wait_report(again, timeout_s=30)
    client.watch = graph.check_alive
    window = round((again.duration_s + 1.0) * SERVO_RATE_HZ) + 1
    assert int(after.values["lost_encoder"]) <= 0.01 * window  # the new axis answers the whole move
    graph.check_alive()
