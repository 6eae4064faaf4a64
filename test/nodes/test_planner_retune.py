"""The planner's retune loop in the node: a move report in, the joint's mode changed (apply) or only said (advise)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dds_matching import wait_publishers

from flexaxis_msgs_py.convert import Report, reports_to_msg
from flexaxis_msgs_py.moves import MOVE_REPORT_NAME
from flexaxis_msgs_py.trust import Endpoint
from flexaxis_planner.ros.planner_params import build_streamer, joint_modes, retune_settings
from flexaxis_planner.ros.retune_reports import MoveRecord, PlannedMove, decision_for_report

BASE = {"joints": ["x", "y"], "frequency_hz": 9.8, "damping_ratio": 0.0132, "law": "zv", "max_jerk": [0.0]}
IDENTIFIED = {"identified_frequency_hz": "8.24", "identified_damping_ratio": "0.0111",
              "identified_frequency_std_hz": "0.001", "identified_damping_std": "0.0001"}


START_NS = 1_000_000
MONITOR = [Endpoint("monitor", "/", (1, 2, 3))]
"""The graph as the planner sees it in these tests: the monitor alone publishes move reports."""


def move_report(joint: str, move_id: int = 1, **values: str) -> Report:
    fields = {"move_id": str(move_id), "start_stamp_ns": str(START_NS), "target_m": "0.9", "preempted": "False", "lost_setpoints": "0",
              "lost_encoder": "0", "residual_vibration_m": "1e-4", "tuned_frequency_hz": "9.8",
              "tuned_damping_ratio": "0.0132", **IDENTIFIED, **values}
    return Report(MOVE_REPORT_NAME, f"move {move_id}", "ok", joint, fields)


@pytest.fixture
def planner(ros_context):
    from rclpy.parameter import Parameter

    from flexaxis_planner.ros.node import PlannerNode

    made = []

    def make(overrides):
        node = PlannerNode(context=ros_context, parameter_overrides=[Parameter(k, value=v) for k, v in {**BASE, **overrides}.items()])
        statuses: list[dict] = []
        node._status = lambda level, message, **values: statuses.append({"level": level, "message": message, **values})
        node._report_publishers = lambda: MONITOR
        made.append(node)
        return node, statuses

    yield make
    for node in made:
        node.close()
        node.destroy_node()


def test_retune_is_one_value_or_one_per_joint_and_refused_otherwise():
    assert [s.mode for s in retune_settings({**BASE, "retune": "apply"})] == ["apply", "apply"]
    assert [s.mode for s in retune_settings({**BASE, "retune": ["apply", "off"]})] == ["apply", "off"]
    for bad, rule in ((["apply", "off", "advise"], "retune must hold 1 or 2 values"), ("always", "retune must be one of")):
        with pytest.raises(ValueError, match=rule):
            retune_settings({**BASE, "retune": bad})
    with pytest.raises(ValueError, match=r"retune_max_step must be in \(0, 0.5\]"):
        retune_settings({**BASE, "retune": "apply", "retune_max_step": 0.9})


def test_only_reports_of_retuning_joints_are_decided():
    config = {**BASE, "retune": ["apply", "off"]}
    planned = MoveRecord()
    for move_id, retune in ((1, ("apply", "off")), (2, ("off", "off"))):
        planned.add(PlannedMove(move_id, START_NS, ((9.8, 0.0132), (9.8, 0.0132)), retune))
    nominal = joint_modes(config)
    assert decision_for_report(config, move_report("y"), planned, nominal) is None  # retune off there
    assert decision_for_report(config, move_report("q"), planned, nominal) is None  # not a joint of the planner
    assert decision_for_report(config, Report("flexaxis/planner", "x", "ok", "x", {}), planned, nominal) is None
    # a move planned while retune was off (a late report after retune was switched on)
    assert decision_for_report(config, move_report("x", move_id=2), planned, nominal) is None
    assert decision_for_report(config, move_report("x", move_id=9), planned, nominal).code == "unknown_move"
    decision, _ = decision_for_report(config, move_report("x"), planned, nominal)
    assert decision.action == "applied" and decision.proposed[0] == pytest.approx(8.24)


def planned_move(node) -> int:
    """Plan and announce one move (as a goal does: planned in the worker, begun at the next tick); returns its id.
    (node_report: a report of it, with its start stamp)."""
    node._start_goal(np.array([0.9, 0.0]), 0)
    if node.plans.busy:
        assert node.plans.wait(30.0)
        node._emit(1)
    return node.move_id


def node_report(node, joint: str, move_id: int = 1, **values: str) -> Report:
    """The monitor's report of move ``move_id`` planned by ``node``, with that move's start stamp."""
    planned = node._planned_moves.get(move_id)
    return move_report(joint, move_id, **{"start_stamp_ns": str(planned.start_ns if planned else START_NS), **values})


def test_apply_sets_the_joints_mode_through_its_parameters(planner):
    node, statuses = planner({"retune": ["apply", "off"]})
    assert planned_move(node) == 1
    node._on_move_report(reports_to_msg([node_report(node, "x"), node_report(node, "y")]))
    assert node.get_parameter("modes.x.frequency_hz").value == pytest.approx([8.24])
    assert node.get_parameter("modes.x.damping_ratio").value == pytest.approx([0.0111])
    assert node.get_parameter("modes.y.frequency_hz").value is None  # retune off: untouched
    said = [s for s in statuses if s.get("event") == "retune"]
    assert [(s["joint"], s["decision"], s["reported_move_id"]) for s in said] == [("x", "applied", 1)]
    assert "retuned x mode 1: 9.8000 -> 8.2400 Hz" in said[0]["message"] and said[0]["handling_s"] > 0
    upcoming = build_streamer(node.upcoming_config)  # the next move is planned at the new mode
    info = upcoming.set_goal([0.9, 0.0])
    assert info.metadata["joint_modes"][0] == [(pytest.approx(8.24), pytest.approx(0.0111))]


def test_advise_says_the_change_and_keeps_the_mode(planner):
    node, statuses = planner({"retune": "advise"})
    planned_move(node)
    node._on_move_report(reports_to_msg([node_report(node, "x")]))
    assert node.get_parameter("modes.x.frequency_hz").value is None
    (said,) = [s for s in statuses if s.get("event") == "retune"]
    assert said["decision"] == "advised" and said["frequency_hz_proposed"] == pytest.approx(8.24)
    assert "would retune" in said["message"]


@pytest.mark.parametrize(("values", "reason"), [
    ({"identified_frequency_hz": "nan"}, "no mode identified"),
    ({"identified_frequency_std_hz": "0.9"}, "uncertain"),
    ({"identified_damping_ratio": "0.45"}, "not a lightly damped mode"),
    ({"lost_encoder": "12"}, "lost samples"),
    ({"preempted": "True"}, "preempted"),
    ({"target_m": "abc"}, "preempted"),  # a report without a usable target is not used
])
def test_a_bad_identification_is_never_applied(planner, values, reason):
    node, statuses = planner({"retune": "apply"})
    planned_move(node)
    node._on_move_report(reports_to_msg([node_report(node, "x", **values)]))
    assert node.get_parameter("modes.x.frequency_hz").value is None
    (said,) = [s for s in statuses if s.get("event") == "retune"]
    assert said["decision"] == "refused" and reason in said["reason"] and said["level"] == "warn"


def test_a_report_of_a_move_planned_with_retune_off_is_not_used(planner):
    node, statuses = planner({"retune": "off"})
    planned_move(node)
    from rclpy.parameter import Parameter

    results = node.set_parameters([Parameter("retune", value="apply")])
    assert results[0].successful
    node._on_move_report(reports_to_msg([node_report(node, "x")]))  # its move was made untuned on purpose
    assert node.get_parameter("modes.x.frequency_hz").value is None
    assert not [s for s in statuses if s.get("event") == "retune"]


def test_a_malformed_report_is_said_and_the_node_goes_on(planner):
    node, statuses = planner({"retune": "apply"})
    planned_move(node)
    node._on_move_report(reports_to_msg([node_report(node, "x", tuned_frequency_hz="x")]))
    node._on_move_report(reports_to_msg([node_report(node, "x", move_id="seven")]))  # not a move id: not used
    node._on_move_report(reports_to_msg([node_report(node, "x")]))
    said = [s for s in statuses if s.get("event") == "retune"]
    assert said[0]["decision"] == "refused"
    assert said[-1]["decision"] == "applied" and not math.isnan(node.get_parameter("modes.x.frequency_hz").value[0])


def test_a_report_while_another_node_publishes_reports_is_refused_and_counted(planner):
    node, statuses = planner({"retune": "apply"})
    planned_move(node)
    node._report_publishers = lambda: MONITOR + [Endpoint("intruder", "/", (9,) * 16)]
    for _ in range(3):
        node._on_move_report(reports_to_msg([node_report(node, "x")]))
    assert node.get_parameter("modes.x.frequency_hz").value is None
    said = [s for s in statuses if s.get("event") == "retune"]
    assert [s["refusal"] for s in said] == ["publisher"] * 3 and "/intruder" in said[0]["reason"]
    node._report_publishers = lambda: MONITOR  # the intruder left: the true report is taken
    node._on_move_report(reports_to_msg([node_report(node, "x")]))
    assert node.get_parameter("modes.x.frequency_hz").value == pytest.approx([8.24])
    node._heartbeat()
    (beat,) = [s for s in statuses if s.get("event") == "heartbeat"]
    assert beat["retune_refused_publisher"] == 3 and beat["retune_refused_used"] == 0


def test_a_report_while_a_publisher_the_graph_does_not_name_yet_is_matched_is_refused(planner, ros_context):
    """Two real writers matched (the monitor's stand-in and a stranger) while the graph names the monitor alone, as
    it does for a moment after a new node joins."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray

    from flexaxis_msgs_py import qos, topics

    node, statuses = planner({"retune": "apply"})
    planned_move(node)
    (subscription,) = [s for s in node.subscriptions if s.topic_name == f"/{topics.MOVE_REPORT}"]
    writers = rclpy.create_node("writers", context=ros_context)
    try:
        first, second = (writers.create_publisher(DiagnosticArray, topics.MOVE_REPORT, qos.REPORT_QOS) for _ in range(2))
        wait_publishers(subscription, 2)
        node._on_move_report(reports_to_msg([node_report(node, "x")]))
        assert node.get_parameter("modes.x.frequency_hz").value is None  # before: applied (8.24 Hz)
        (said,) = [s for s in statuses if s.get("event") == "retune"]
        assert said["refusal"] == "publisher" and "2 publishers matched, the graph names 1" in said["reason"]
        writers.destroy_publisher(second)
        wait_publishers(subscription, 1)
        node._on_move_report(reports_to_msg([node_report(node, "x")]))  # the graph and the match agree: taken
        assert node.get_parameter("modes.x.frequency_hz").value == pytest.approx([8.24])
        writers.destroy_publisher(first)
    finally:
        writers.destroy_node()


def test_reset_modes_returns_to_the_nominal_and_an_operators_change_is_the_new_nominal(planner):
    from rclpy.parameter import Parameter
    from std_srvs.srv import Trigger

    node, statuses = planner({"retune": "apply", "retune_max_from_nominal": 0.1})
    planned_move(node)
    node._on_move_report(reports_to_msg([node_report(node, "x")]))  # 8.24 Hz is 16 % below: held at -10 %
    assert node.get_parameter("modes.x.frequency_hz").value == pytest.approx([9.8 * 0.9])
    response = node._on_reset_modes(Trigger.Request(), Trigger.Response())
    assert response.success and node.get_parameter("modes.x.frequency_hz").value == pytest.approx([9.8])
    assert [s["event"] for s in statuses][-1] == "modes_reset"
    # an operator sets 12 Hz: the nominal from now on (a retune never moves it)
    assert node.set_parameters([Parameter("modes.x.frequency_hz", value=[12.0])])[0].successful
    assert node._nominal_modes[0].first[0] == 12.0
    assert node.set_joint_mode("x", 11.5, 0.0132) is None  # the retune path
    assert node.get_parameter("modes.x.frequency_hz").value == pytest.approx([11.5])
    assert node._nominal_modes[0].first[0] == 12.0
    node._on_reset_modes(Trigger.Request(), Trigger.Response())
    assert node.get_parameter("modes.x.frequency_hz").value == pytest.approx([12.0])
