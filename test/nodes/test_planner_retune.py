"""The planner's retune loop in the node: a move report in, the joint's mode changed (apply) or only said (advise)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexaxis_msgs_py.convert import Report, reports_to_msg
from flexaxis_msgs_py.moves import MOVE_REPORT_NAME
from flexaxis_planner.ros.planner_params import build_streamer, retune_settings
from flexaxis_planner.ros.retune_reports import decision_for_report

BASE = {"joints": ["x", "y"], "frequency_hz": 9.8, "damping_ratio": 0.0132, "law": "zv", "max_jerk": [0.0]}
IDENTIFIED = {"identified_frequency_hz": "8.24", "identified_damping_ratio": "0.0111",
              "identified_frequency_std_hz": "0.001", "identified_damping_std": "0.0001"}


def move_report(joint: str, move_id: int = 1, **values: str) -> Report:
    fields = {"move_id": str(move_id), "target_m": "0.9", "preempted": "False", "lost_setpoints": "0",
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
    planned = {1: ("apply", "off"), 2: ("off", "off")}
    assert decision_for_report(config, move_report("y"), planned) is None  # retune off there
    assert decision_for_report(config, move_report("q"), planned) is None  # not a joint of the planner
    assert decision_for_report(config, Report("flexaxis/planner", "x", "ok", "x", {}), planned) is None
    # a move planned while retune was off (a late report after retune was switched on), or not planned here
    assert decision_for_report(config, move_report("x", move_id=2), planned) is None
    assert decision_for_report(config, move_report("x", move_id=9), planned) is None
    decision, _ = decision_for_report(config, move_report("x"), planned)
    assert decision.action == "applied" and decision.proposed[0] == pytest.approx(8.24)


def planned_move(node) -> int:
    """Plan and announce one move (as a goal does: planned in the worker, begun at the next tick); returns its id."""
    node._start_goal(np.array([0.9, 0.0]), 0)
    if node._planning is not None:
        node._planning.future.result(timeout=30.0)
        node._emit(1)
    return node.move_id


def test_apply_sets_the_joints_mode_through_its_parameters(planner):
    node, statuses = planner({"retune": ["apply", "off"]})
    assert planned_move(node) == 1
    node._on_move_report(reports_to_msg([move_report("x"), move_report("y")]))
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
    node._on_move_report(reports_to_msg([move_report("x")]))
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
    node._on_move_report(reports_to_msg([move_report("x", **values)]))
    assert node.get_parameter("modes.x.frequency_hz").value is None
    (said,) = [s for s in statuses if s.get("event") == "retune"]
    assert said["decision"] == "refused" and reason in said["reason"] and said["level"] == "warn"


def test_a_report_of_a_move_planned_with_retune_off_is_not_used(planner):
    node, statuses = planner({"retune": "off"})
    planned_move(node)
    from rclpy.parameter import Parameter

    results = node.set_parameters([Parameter("retune", value="apply")])
    assert results[0].successful
    node._on_move_report(reports_to_msg([move_report("x")]))  # its move was made untuned on purpose
    assert node.get_parameter("modes.x.frequency_hz").value is None
    assert not [s for s in statuses if s.get("event") == "retune"]


def test_a_malformed_report_is_said_and_the_node_goes_on(planner):
    node, statuses = planner({"retune": "apply"})
    planned_move(node)
    node._on_move_report(reports_to_msg([move_report("x", tuned_frequency_hz="x")]))
    node._on_move_report(reports_to_msg([move_report("x", move_id="seven")]))  # not a move id: not used
    node._on_move_report(reports_to_msg([move_report("x")]))
    said = [s for s in statuses if s.get("event") == "retune"]
    assert said[0]["decision"] == "refused"
    assert said[-1]["decision"] == "applied" and not math.isnan(node.get_parameter("modes.x.frequency_hz").value[0])
