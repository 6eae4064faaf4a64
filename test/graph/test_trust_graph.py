"""Issue 22, items 4 and 5, through real processes: a second node on the domain forges move reports to the
planner and planner events to the monitor. Each forgery is refused and counted; the real moves go on being
reported and learned from.

On main: the 20 forged copies retuned 9.8 -> 375.5 Hz and every true report after them was refused; a fake
move_started while idle gave a report of a move that never was; a fake move_finished replaced the real
late-tick counts; a 20 000-joint fake stalled the monitor 54 s."""

from __future__ import annotations

import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray

from flexaxis_msgs_py import qos, topics
from flexaxis_msgs_py.convert import Report, reports_from_msg, reports_to_msg
from flexaxis_msgs_py.moves import MOVE_FINISHED, MoveStart

pytestmark = pytest.mark.graph


class Intruder:
    """A node of the test process (not the graph's) that publishes on a topic of the contract."""

    def __init__(self, client, topic: str, profile, name: str = "intruder") -> None:
        from rclpy.node import Node

        self.node = Node(name, context=client.context)
        self.pub = self.node.create_publisher(DiagnosticArray, topic, profile)
        self.client = client

    def wait_matched(self, subscribers: int, timeout_s: float = 10.0) -> None:
        assert self.client.spin_until(lambda: self.pub.get_subscription_count() >= subscribers, timeout_s), \
            f"{self.pub.get_subscription_count()} subscriber(s) matched"

    def publish(self, *reports: Report) -> None:
        self.pub.publish(reports_to_msg(list(reports), time.time_ns()))

    def leave(self) -> None:
        """The intruder's publisher leaves the graph (the client sees only the graph's nodes on the topic again)."""
        topic = self.pub.topic_name
        self.node.destroy_node()
        assert self.client.spin_until(
            lambda: all(i.node_name != "intruder" for i in self.client.node.get_publishers_info_by_topic(topic)), 10.0)


def retune_status(client, move_id: int, timeout_s: float = 15.0) -> dict:
    found = client.spin_until(lambda: next((r.values for r in client.statuses if r.values.get("event") == "retune"
                                            and r.values.get("reported_move_id") == str(move_id)), None), timeout_s)
    assert found is not None, f"no retune status for move {move_id}"
    return found


def last_heartbeat(statuses: list[Report]) -> dict:
    beats = [r.values for r in statuses if r.values.get("event") == "heartbeat"]
    return beats[-1] if beats else {}


def test_twenty_forged_reports_are_refused_and_the_next_true_report_still_applies(start_graph):
    _, client = start_graph({
        "/**": {"pacing": "lockstep", "max_jerk": [0.0]},
        "axis": {"stiffness_scale": [0.7], "model": "two_mass"},
        "planner": {"law": "zv", "frequency_hz": 9.8, "damping_ratio": 0.0132, "retune": "apply", "lockstep_hold_s": 2.5},
        "monitor": {"settle_s": 2.0},
    })
    first = client.send_goal(["x"], [0.9])
    (true_report,) = client.wait_report(first)
    learned = retune_status(client, first.move_id)
    assert learned["decision"] == "applied"
    mode = float(learned["frequency_hz_proposed"])

    intruder = Intruder(client, topics.MOVE_REPORT, qos.REPORT_QOS)
    intruder.wait_matched(2)  # the planner and this client
    forged = {**true_report.values, "identified_frequency_hz": repr(1.25 * mode), "tuned_frequency_hz": repr(mode)}
    for _ in range(20):  # the 20 copies (the same move id and stamp; identified 1.25 x the mode)
        intruder.publish(Report(true_report.name, true_report.message, true_report.level, "x", forged))
    counted = client.spin_until(lambda: int(last_heartbeat(client.statuses).get("retune_refused_publisher", 0)) >= 20, 10.0)
    assert counted, last_heartbeat(client.statuses)
    refusals = [r for r in client.statuses if r.values.get("refusal") == "publisher"]
    assert len(refusals) == 20 and "/intruder" in refusals[0].values["reason"]
    applied = [r.values["reported_move_id"] for r in client.statuses if r.values.get("decision") == "applied"]
    assert applied == [str(first.move_id)]  # nothing applied but the true report
    intruder.leave()

    client.reset_axis()
    second = client.send_goal(["x"], [0.0])
    (report,) = client.wait_report(second)
    assert float(report.values["tuned_frequency_hz"]) == mode  # the forgeries moved nothing
    after = retune_status(client, second.move_id)
    assert after.get("refusal") != "publisher" and after["decision"] == "applied", after  # the true one still applies
    assert int(last_heartbeat(client.statuses)["retune_refused_publisher"]) == 20


def test_forged_planner_events_are_refused_and_the_monitor_goes_on(start_graph):
    """While a second node publishes on flexaxis/planner_status, no event there can be told from the planner's:
    all are refused (the planner's own heartbeats too). Once it has left, the planner's are taken again."""
    _, client = start_graph({"/**": {"pacing": "realtime"}, "planner": {"law": "zv"}, "monitor": {"settle_s": 30.0}})
    monitor: list[Report] = []
    client.node.create_subscription(DiagnosticArray, topics.MONITOR_STATUS,
                                    lambda msg: monitor.extend(reports_from_msg(msg)), qos.STATUS_QOS)

    def count(key: str) -> int:
        return int(last_heartbeat(monitor).get(key, 0))

    def fake_start(move_id: int, joints: int) -> Report:
        names = tuple(f"j{k}" for k in range(joints)) if joints > 1 else ("x",)
        move = MoveStart(move_id, "zv", time.time_ns() // 10**6 * 10**6, 0.2, names, np.full(joints, 0.5), "",
                         9.8, 0.0132)
        return move.to_report()

    def leave(intruder: Intruder) -> None:
        intruder.leave()
        taken = count("planner_events_taken")  # the monitor takes the planner's heartbeats again
        assert client.spin_until(lambda: count("planner_events_taken") > taken, 60.0), last_heartbeat(monitor)

    assert client.spin_until(lambda: count("planner_events_taken") > 0, 30.0)
    intruder = Intruder(client, topics.PLANNER_STATUS, qos.LIVELY_STATUS_QOS)
    intruder.wait_matched(2)  # the monitor and this client
    # a move_started while idle (no report of a move that never was), a 3-joint fake on this 1-joint graph and a
    # 20 000-joint fake (209 kB; on main it stalled the monitor 54 s): refused, counted, the heartbeat goes on
    refused_before = count("planner_events_refused_publisher")
    for fake in (fake_start(999, 1), fake_start(1000, 3), fake_start(1001, 20_000)):
        intruder.publish(fake)
    assert client.spin_until(lambda: count("planner_events_refused_size") == 1
                             and count("planner_events_refused_publisher") >= refused_before + 2, 60.0), last_heartbeat(monitor)
    leave(intruder)  # and the monitor's heartbeat goes on: it says it takes the planner's events again

    # the next real move; once its real move_finished is out, a fake one (late-tick counts of its own)
    move = client.send_goal(["x"], [0.6])
    real = client.spin_until(lambda: next((r.values for r in client.statuses if r.values.get("event") == MOVE_FINISHED
                                           and r.values.get("finished_move_id") == str(move.move_id)), None), 10.0)
    assert real is not None
    assert client.spin_until(lambda: count("last_move_finished") == move.move_id, 60.0)  # the monitor took it
    intruder = Intruder(client, topics.PLANNER_STATUS, qos.LIVELY_STATUS_QOS)
    intruder.wait_matched(2)
    refused_before = count("planner_events_refused_publisher")
    intruder.publish(Report("flexaxis/planner", "finished", "ok", "", {
        "event": MOVE_FINISHED, "finished_move_id": str(move.move_id), "late_ticks": "12345", "stalled_ticks": "678",
        "worst_lateness_s": "9.5"}))
    assert client.spin_until(lambda: count("planner_events_refused_publisher") > refused_before, 60.0)
    assert not [r for r in client.reports if r.values.get("move_id") == str(move.move_id)], \
        "the report came before the forgery: this test checked nothing (settle_s too short for this machine)"
    leave(intruder)
    (report,) = client.wait_report(move, timeout_s=120)
    assert {k: report.values[k] for k in ("late_ticks", "stalled_ticks", "worst_lateness_s")} == \
        {k: real[k] for k in ("late_ticks", "stalled_ticks", "worst_lateness_s")}  # the planner's, not the forgery's
    assert not [r for r in client.reports if r.values.get("move_id") in ("999", "1000", "1001")]
