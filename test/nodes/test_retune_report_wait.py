"""A goal from rest waits for the report of the move that just ended (retune apply), bounded by a time-out.

The decision (``ReportsDue``) is pure and driven with explicit instants; the node's wiring is driven tick by tick
in this process (its timer's pacing stubbed to send nothing, so nothing is timed)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from rclpy.serialization import serialize_message

from flexaxis_msgs_py.convert import Goal, goal_to_msg, reports_to_msg
from flexaxis_msgs_py.trust import Endpoint
from flexaxis_planner.retune import RetuneSettings
from flexaxis_planner.ros.retune_reports import PlannedMove, ReportsDue
from planner_harness import planner_nodes
from test_planner_retune import MONITOR, move_report

S = 1_000_000_000
APPLY = RetuneSettings(mode="apply")  # retune_report_timeout_s 5 s
TUNED = ((9.8, 0.0132), (9.8, 0.0132))


def ended(retune: tuple[str, ...], move_id: int = 3, at_ns: int = 10 * S) -> ReportsDue:
    due = ReportsDue()
    due.ended(PlannedMove(move_id, 0, TUNED[:len(retune)], retune), at_ns)
    return due


def test_a_goal_waits_until_every_retuning_joints_report_of_the_move_is_heard():
    due = ended(("apply", "apply"))
    assert due.wait(10 * S, [APPLY, APPLY], None).hold
    due.heard(2, 0)  # another move's report: not the one awaited
    due.heard(3, 0)
    assert due.wait(11 * S, [APPLY, APPLY], None).hold  # joint 1's is still due
    due.heard(3, 1)
    verdict = due.wait(11 * S, [APPLY, APPLY], None)
    assert not verdict.hold and verdict.late == ""


def test_the_wait_ends_at_the_time_out_after_the_moves_end_and_says_so_once():
    due = ended(("apply",))
    assert due.wait(10 * S + 5 * S - 1, [APPLY], None).hold
    verdict = due.wait(15 * S, [APPLY], None)
    assert not verdict.hold and verdict.move_id == 3 and verdict.waited_s == pytest.approx(5.0)
    assert "report of move 3" in verdict.late and "retune_report_timeout_s = 5 s" in verdict.late
    assert due.wait(16 * S, [APPLY], None).late == ""  # not awaited any more: the next goal goes at once
    short = ended(("apply",))
    assert not short.wait(10 * S + S // 10, [replace(APPLY, report_timeout_s=0.1)], None).hold


def test_no_wait_when_no_report_can_come_and_it_is_said():
    due = ended(("apply",))
    verdict = due.wait(10 * S, [APPLY], "no publisher of /monitor is on the topic")
    assert not verdict.hold and "no report can come: no publisher of /monitor" in verdict.late


@pytest.mark.parametrize("retune_then, retune_now, timeout_s", [
    (("off", "advise"), ("apply", "apply"), 5.0),  # the move was planned without apply on any joint
    (("apply", "off"), ("off", "off"), 5.0),  # retune switched off since
    (("apply", "off"), ("advise", "apply"), 5.0),  # the awaited joint advises now
    (("apply", "apply"), ("apply", "apply"), 0.0),  # time-out 0: goals never wait
])
def test_nothing_waits_unless_retune_applies_on_an_awaited_joint(retune_then, retune_now, timeout_s):
    due = ended(retune_then)
    settings = [RetuneSettings(mode=m, report_timeout_s=timeout_s) for m in retune_now]
    verdict = due.wait(10 * S, settings, None)
    assert not verdict.hold and verdict.late == ""


def test_a_move_beginning_or_an_unrecorded_move_awaits_nothing():
    due = ended(("apply",))
    due.started()
    assert due.awaited is None and not due.wait(10 * S, [APPLY], None).hold
    due.ended(None, 10 * S)
    assert due.awaited is None


def test_the_time_out_is_a_checked_parameter():
    for bad in (-0.1, 61.0, float("nan")):
        with pytest.raises(ValueError, match=r"retune_report_timeout_s must"):
            RetuneSettings(mode="apply", report_timeout_s=bad)
    assert RetuneSettings.from_config({"retune": "apply", "retune_report_timeout_s": 2.5}).report_timeout_s == 2.5


# --- the node ------------------------------------------------------------------------------------

BASE = {"joints": ["x", "y"], "frequency_hz": 9.8, "damping_ratio": 0.0132, "law": "zv", "max_jerk": [0.0],
        "pacing": "realtime"}


@pytest.fixture
def planner(ros_context):
    yield from planner_nodes(ros_context, BASE)


def events(statuses, event: str) -> list:
    return [r for r in statuses if r.values.get("event") == event]


def ready(overrides, planner, publishers=MONITOR):
    """A node that made one move to its end; its timer sends no tick (the test sends them)."""
    node, _, statuses = planner(overrides)
    node._report_publishers = lambda: publishers
    node.pacer.on_timer = lambda tick, now: 0
    node._start_goal(np.array([0.9, 0.0]), 0)
    assert node.plans.wait(30.0)
    node._emit(1)
    while node.streamer.is_moving:
        node._emit(100)
    return node, statuses


def goal(node, target: float) -> None:
    node._on_goal(bytes(serialize_message(goal_to_msg(Goal(("x", "y"), np.array([target, 0.0]))))))


def started_moves(statuses) -> list:
    return events(statuses, "move_started")


def report_of(node, move_id: int = 1):
    planned = node._planned_moves.get(move_id)
    return reports_to_msg([move_report("x", move_id, start_stamp_ns=str(planned.start_ns)),
                           move_report("y", move_id, start_stamp_ns=str(planned.start_ns))])


def take_goal(node, statuses) -> dict:
    """Timer calls until the goal is taken and its move begins; the move_started values."""
    for _ in range(2000):
        node._on_timer()
        if node.plans.busy:
            assert node.plans.wait(30.0)
            node._emit(1)
        if len(started_moves(statuses)) == 2:
            return started_moves(statuses)[1].values
        if node._design is not None:
            node._design.future.result(timeout=60.0)
    raise AssertionError("the goal was never taken")


def test_a_goal_sent_before_the_report_waits_for_it_and_its_design_then_moves_retuned(planner):
    node, statuses = ready({"retune": ["apply", "off"]}, planner)
    goal(node, 0.0)
    for _ in range(5):  # the report is due: the goal stays where it is, tick after tick
        node._on_timer()
    assert node._latest_goal is not None and len(started_moves(statuses)) == 1
    node._on_move_report(report_of(node))
    assert node._design is not None  # applied: the next move's design is on its way
    move = take_goal(node, statuses)
    assert float(move["frequency_hz"]) == pytest.approx(8.24)  # planned with the report's mode
    assert not events(statuses, "retune_report_late")


def test_without_apply_a_goal_never_waits_for_a_report(planner):
    for retune in ("off", "advise"):
        node, statuses = ready({"retune": retune}, planner)
        assert node._reports_due.awaited is None
        goal(node, 0.0)
        node._on_timer()
        assert node._latest_goal is None and (node.plans.busy or len(started_moves(statuses)) == 2)


@pytest.mark.parametrize("publishers, words", [
    ([], "no report can come: no publisher of /monitor"),  # the monitor is gone
    (MONITOR + [Endpoint("forger", "/", (9, 9, 9))], "no report can come: the topic has publishers other than"),
])
def test_a_goal_goes_at_once_when_no_report_can_come(planner, publishers, words):
    node, statuses = ready({"retune": "apply"}, planner, publishers)
    goal(node, 0.0)
    node._on_timer()
    assert node._latest_goal is None
    (late,) = events(statuses, "retune_report_late")
    assert late.level == "warn" and words in late.message


def test_a_report_that_never_comes_holds_the_goal_only_until_the_time_out(planner):
    node, statuses = ready({"retune": "apply", "retune_report_timeout_s": 2.0}, planner)
    goal(node, 0.0)
    node._on_timer()
    assert node._latest_goal is not None
    awaited = node._reports_due.awaited  # the move ended 2 s ago
    node._reports_due.awaited = replace(awaited, ended_ns=awaited.ended_ns - 2 * S)
    move = take_goal(node, statuses)
    assert float(move["frequency_hz"]) == 9.8  # planned with what the planner has
    (late,) = events(statuses, "retune_report_late")
    assert "none within retune_report_timeout_s = 2 s" in late.message and late.values["reported_move_id"] == "1"


def test_the_time_out_is_shipped_and_a_bad_value_refused_by_the_node_which_keeps_its_own(planner):
    from pathlib import Path

    import yaml
    from rclpy.parameter import Parameter

    shipped = Path(__file__).resolve().parents[2] / "src" / "flexaxis_sim" / "config" / "flexaxis.yaml"
    assert yaml.safe_load(shipped.read_text())["planner"]["ros__parameters"]["retune_report_timeout_s"] == \
        RetuneSettings().report_timeout_s
    node, _, _ = planner({"retune": "apply"})
    result = node.set_parameters([Parameter("retune_report_timeout_s", value=-1.0)])[0]
    assert not result.successful and "retune_report_timeout_s" in result.reason and "60" in result.reason  # the descriptor
    assert node.get_parameter("retune_report_timeout_s").value == 5.0
