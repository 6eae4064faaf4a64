"""Issue 22, item 4, the decision without a graph: a move report retunes only when it comes from the paired
monitor, is of a move this planner planned (id, start stamp and tuning as the planner recorded them), and is
used once; the learned mode stays within retune_max_from_nominal of the nominal and ~/reset_modes returns to it.

On main, 20 copies of one report (identified 1.25 x the mode) were all applied: 9.8 -> 375.5 Hz."""

from __future__ import annotations

import math

import pytest

from flexaxis_msgs_py.checks import ContractError
from flexaxis_msgs_py.convert import Report
from flexaxis_msgs_py.moves import MOVE_REPORT_NAME
from flexaxis_msgs_py.trust import Endpoint, KnownParticipants, check_node_name, full_node_name, publisher_refusal
from flexaxis_planner.retune import RetuneSettings
from flexaxis_planner.ros.planner_params import joint_modes, retune_changes
from flexaxis_planner.ros.retune_reports import (
    MoveRecord,
    PlannedMove,
    Refusal,
    RefusalCounts,
    decision_for_report,
    refusal_code,
    reset_changes,
)

F0, Z0 = 9.8, 0.0132
START_NS = 1_798_065_803_355_174_134


def config_with(frequency_hz: float = F0, **more) -> dict:
    return {"joints": ["x"], "frequency_hz": frequency_hz, "damping_ratio": Z0, "law": "zv", "retune": "apply", **more}


def report(move_id: int = 1, identified_hz: float = 1.25 * F0, start_ns: int = START_NS, tuned_hz: float = F0,
           tuned_damping: float = Z0) -> Report:
    """A report as the monitor writes it (every value text, floats by repr)."""
    values = {"move_id": str(move_id), "start_stamp_ns": str(start_ns), "target_m": "0.9", "preempted": "False",
              "lost_setpoints": "0", "lost_encoder": "0", "residual_vibration_m": "1e-3",
              "tuned_frequency_hz": repr(tuned_hz), "tuned_damping_ratio": repr(tuned_damping),
              "identified_frequency_hz": repr(identified_hz), "identified_damping_ratio": "0.0132",
              "identified_frequency_std_hz": "0.001", "identified_damping_std": "0.0001"}
    return Report(MOVE_REPORT_NAME, "move", "ok", "x", values)


def record_of(*move_ids: int, tuned_hz: float = F0, kept: int = 256) -> MoveRecord:
    record = MoveRecord(kept)
    for move_id in move_ids:
        record.add(PlannedMove(move_id, START_NS, ((tuned_hz, Z0),), ("apply",)))
    return record


def applied_frequency(config: dict, found) -> dict:
    """The configuration after an applied decision (as the node sets its parameters)."""
    decision, values = found
    assert decision.action == "applied", decision.reason
    return {**config, **retune_changes(config, "x", *decision.proposed, values.get("target_m"))}


def test_twenty_copies_of_one_report_move_the_mode_once():
    config, record = config_with(), record_of(1)
    nominal = joint_modes(config)
    outcomes = [decision_for_report(config, report(), record, nominal) for _ in range(20)]
    config = applied_frequency(config, outcomes[0])
    # the first is decided (a step bounded by retune_max_step: 9.8 -> 11.76 Hz); the 19 others are refused, used
    assert joint_modes(config)[0].first[0] == pytest.approx(F0 * 1.2)
    assert all(isinstance(o, Refusal) and o.code == "used" for o in outcomes[1:])


def test_a_replay_of_an_older_report_is_refused_as_used():
    config, record = config_with(), record_of(1, 2)
    nominal = joint_modes(config)
    config = applied_frequency(config, decision_for_report(config, report(1, 1.1 * F0), record, nominal))
    decision_for_report(config, report(2, 1.1 * F0, tuned_hz=F0), record, nominal)
    replay = decision_for_report(config, report(1, 1.1 * F0), record, nominal)
    assert isinstance(replay, Refusal) and replay.code == "used" and "move 1" in replay.reason


@pytest.mark.parametrize(("changed", "code"), [
    ({"start_ns": START_NS + 1_000_000}, "start_stamp"),  # one tick off
    ({"tuned_hz": 375.5}, "tuning"),  # the forged "planned at"
    ({"tuned_hz": math.nextafter(F0, 10.0)}, "tuning"),  # equal means equal
    ({"tuned_damping": 0.19}, "tuning"),
    ({"move_id": 7}, "unknown_move"),  # never planned here
])
def test_a_report_that_does_not_match_the_planners_record_is_refused(changed, code):
    config, record = config_with(), record_of(1)
    found = decision_for_report(config, report(**changed), record, joint_modes(config))
    assert isinstance(found, Refusal) and found.code == code, found
    # and it used nothing: the true report of that move is still taken
    true = decision_for_report(config, report(), record, joint_modes(config))
    assert not isinstance(true, Refusal) and true[0].action == "applied"


def test_the_decision_uses_the_recorded_tuning_never_the_reports():
    """A move planned at 12 Hz whose report says 12 Hz: the deviation gate measures from the record's 12 Hz;
    the issue's 'planned at' echo (the report's value) cannot widen it."""
    config, record = config_with(), record_of(1, tuned_hz=12.0)
    found = decision_for_report(config, report(identified_hz=12.0 * 1.6, tuned_hz=12.0), record, joint_modes(config))
    decision, _ = found
    assert decision.action == "refused" and "from the planned 12 Hz" in decision.reason


def test_a_record_keeps_only_its_last_moves():
    config, record = config_with(), record_of(*range(1, 12), kept=10)
    assert len(record) == 10
    old = decision_for_report(config, report(1), record, joint_modes(config))
    assert isinstance(old, Refusal) and old.code == "unknown_move"
    assert not isinstance(decision_for_report(config, report(11), record, joint_modes(config)), Refusal)


def test_a_walk_of_true_reports_stops_at_the_range_and_reset_returns_to_nominal():
    """Each report says 1.25 x the mode it was planned at (the issue's walk): the mode climbs by the bounded
    step until +40 % of the nominal 9.8 Hz, then every further report is refused as held at the range."""
    config = config_with()
    nominal = joint_modes(config)
    record, counts, seen = MoveRecord(), RefusalCounts(), []
    for move_id in range(1, 9):
        now = joint_modes(config)[0].first
        record.add(PlannedMove(move_id, START_NS, (now,), ("apply",)))
        found = decision_for_report(config, report(move_id, 1.25 * now[0], tuned_hz=now[0], tuned_damping=now[1]),
                                    record, nominal)
        decision, values = found
        seen.append(decision.action)
        if decision.changes:
            config = {**config, **retune_changes(config, "x", *decision.proposed, values["target_m"])}
        elif refusal_code(decision):
            counts.count(refusal_code(decision))
    assert joint_modes(config)[0].first[0] == pytest.approx(1.4 * F0)  # 9.8 -> 11.76 -> 13.72 (held), no further
    assert seen[:2] == ["applied", "applied"] and set(seen[2:]) == {"refused"}
    assert counts.as_values()["retune_refused_range"] == 6
    back = {**config, **reset_changes(config, nominal)}
    assert joint_modes(back)[0].first == (F0, Z0)


def test_the_range_is_a_checked_parameter():
    assert RetuneSettings.from_config(config_with(retune_max_from_nominal=0.1)).max_from_nominal == 0.1
    with pytest.raises(ValueError, match=r"retune_max_from_nominal must be in \(0, 0.9\]"):
        RetuneSettings.from_config(config_with(retune_max_from_nominal=0.0))
    with pytest.raises(ContractError, match="retune_monitor_node must be a node name"):
        RetuneSettings.from_config(config_with(retune_monitor_node="mon itor"))


MONITOR = Endpoint("monitor", "/", (1,) * 16)


@pytest.mark.parametrize(("endpoints", "refused"), [
    ([MONITOR], None),
    ([MONITOR, Endpoint("intruder", "/", (2,) * 16)], "publishers other than /monitor (/intruder)"),
    ([Endpoint("intruder", "/", (2,) * 16)], "other than /monitor"),
    ([MONITOR, Endpoint("monitor", "/", (3,) * 16)], "2 publishers on the topic claim to be /monitor"),
    ([Endpoint("monitor", "/cell2", (1,) * 16)], "other than /monitor (/cell2/monitor)"),
    ([Endpoint("_NODE_NAME_UNKNOWN_", "_NODE_NAMESPACE_UNKNOWN_", (2,) * 16), MONITOR], "other than /monitor"),
    ([], "no publisher of /monitor"),
])
def test_a_report_is_taken_only_while_the_monitor_alone_publishes(endpoints, refused):
    reason = publisher_refusal(endpoints, "/monitor")
    assert reason is None if refused is None else refused in reason


def test_a_publisher_matched_before_the_graph_names_it_is_refused():
    """DDS delivers only from a matched writer; the graph may name a new one later: more matched than named is a
    stranger not told apart yet (the second-publisher check of the axis's inputs saw the same lag)."""
    assert publisher_refusal([MONITOR], "/monitor", matched=1) is None
    assert "2 publishers matched, the graph names 1" in publisher_refusal([MONITOR], "/monitor", matched=2)
    assert "2 publishers matched, the graph names 0" in publisher_refusal([], "/monitor", matched=2)


def test_an_unnamed_endpoint_of_the_trusted_nodes_participant_is_its_own_and_no_other():
    """The graph names an endpoint's node only once its discovery info arrived: after a SIGSTOP beside CPU hogs the
    monitor saw the planner's status writer unnamed for two minutes and refused every event of the move."""
    unnamed = Endpoint("_NODE_NAME_UNKNOWN_", "_NODE_NAMESPACE_UNKNOWN_", MONITOR.gid)
    stranger = Endpoint("_NODE_NAME_UNKNOWN_", "_NODE_NAMESPACE_UNKNOWN_", (1,) * 12 + (9,) * 4)  # same participant
    other = Endpoint("_NODE_NAME_UNKNOWN_", "_NODE_NAMESPACE_UNKNOWN_", (2,) * 16)
    known = KnownParticipants()
    assert "other than /monitor" in publisher_refusal([unnamed], "/monitor", known)  # never seen named: refused
    assert publisher_refusal([MONITOR], "/monitor", known) is None  # seen named once ...
    assert publisher_refusal([unnamed], "/monitor", known) is None  # ... its participant's unnamed writer is its
    assert "2 publishers on the topic claim" in publisher_refusal([unnamed, stranger], "/monitor", known)
    assert "other than /monitor" in publisher_refusal([unnamed, other], "/monitor", known)
    assert "other than /cell2/monitor" in publisher_refusal([unnamed], "/cell2/monitor", known)  # per trusted name


def test_node_names_resolve_in_the_planners_namespace():
    assert full_node_name("monitor", "/") == "/monitor"
    assert full_node_name("monitor", "/cell1") == "/cell1/monitor"
    assert full_node_name("/cell2/monitor", "/cell1") == "/cell2/monitor"
    for bad in ("", "1monitor", "a b", "monitor/", 7):
        with pytest.raises(ContractError):
            check_node_name("retune_monitor_node", bad)
