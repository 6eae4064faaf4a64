"""A move from rest is planned off the tick path in realtime pacing, inline in lockstep.

The node runs in this process and its servo ticks are called directly (no timer, no graph): the
worker's plan is held on an event, so the test decides when it is ready, and nothing is timed."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from flexaxis_msgs_py.cdr import decode_setpoint
from flexaxis_msgs_py.convert import reports_from_msg
from flexaxis_planner.laws import plan
from flexaxis_planner.streamer import StartRequest
from planner_harness import planner_nodes

BASE = {"joints": ["x", "y"], "frequency_hz": 9.8, "damping_ratio": 0.0132, "law": "zvd", "initial_position": [0.1, 0.2]}
TARGET = np.array([0.9, 0.2])


@pytest.fixture
def planner(ros_context):
    yield from planner_nodes(ros_context, BASE)


@pytest.fixture
def held_plan(monkeypatch):
    """StartRequest.plan waits for the returned event (set by the test) before it plans."""
    release = threading.Event()
    original = StartRequest.plan

    def gated(self):
        assert release.wait(30.0)
        return original(self)

    monkeypatch.setattr(StartRequest, "plan", gated)
    return release


def positions(sent) -> np.ndarray:
    return np.array([decode_setpoint(data).position for data in sent])


def started(statuses) -> list:
    return [r for r in statuses if r.values.get("event") == "move_started"]


def test_realtime_ticks_hold_while_the_move_is_planned_then_the_move_runs_as_planned_offline(planner, held_plan):
    node, sent, statuses = planner({"pacing": "realtime"})
    assert node._start_goal(TARGET, 7) == 0  # nothing released, nothing planned on this path
    assert not node.streamer.is_moving and node.move_id == 1
    node._emit(40)  # ticks due while the worker plans: the axis is held where it rests
    np.testing.assert_array_equal(positions(sent), np.tile([0.1, 0.2], (40, 1)))
    assert started(statuses) == []  # announced when it begins, with its first tick
    held_plan.set()
    assert node.plans.wait(30.0)
    node._emit(2000)
    begun = started(statuses)
    assert len(begun) == 1 and begun[0].values["move_id"] == "1" and begun[0].values["goal_stamp_ns"] == "7"
    assert int(begun[0].values["start_stamp_ns"]) == decode_setpoint(sent[40]).stamp_ns  # the first tick after the plan
    offline = plan("zvd", [0.1, 0.2], TARGET, node.streamer.limits, node.streamer.modes, 1e-3)
    moved = positions(sent)[40:40 + offline.position.shape[0]]
    np.testing.assert_array_equal(moved, offline.position)  # online equals offline, sample for sample
    np.testing.assert_array_equal(positions(sent)[-1], TARGET)


def test_a_goal_while_the_move_is_planned_follows_it_and_a_parameter_change_waits(planner, held_plan):
    from rclpy.parameter import Parameter

    node, sent, statuses = planner({"pacing": "realtime"})
    node._start_goal(TARGET, 1)
    streamer = node.streamer
    assert node.set_parameters([Parameter("frequency_hz", value=12.0)])[0].successful
    assert node.streamer is streamer and node._design is not None  # the plan in flight keeps its streamer
    node._queue_goal(np.array([0.5, 0.2]), 2)  # as _handle_goal does while a plan is in flight
    held_plan.set()
    assert node.plans.wait(30.0)
    node._emit(1)  # the start begins; the queued goal preempts it (off the path again)
    assert node.streamer.is_moving and node.plans.busy and node.plans.move.at_tick is not None
    assert node.plans.wait(30.0)
    node._emit(3000)
    assert [r.values["move_id"] for r in started(statuses)] == ["1", "2"]
    np.testing.assert_array_equal(positions(sent)[-1], [0.5, 0.2])


def test_lockstep_plans_a_move_from_rest_inline_at_the_goals_tick(planner, held_plan):
    held_plan.set()  # inline: nothing waits
    node, sent, statuses = planner({"pacing": "lockstep"})
    tick = node.streamer.tick
    node._start_goal(TARGET, 3)
    assert not node.plans.busy and node.streamer.is_moving and node.streamer.end_tick > tick
    assert len(started(statuses)) == 1


def test_a_preemption_is_only_computed_in_the_worker_and_announced_recorded_and_sent_on_the_tick_thread(planner):
    """Every publish, the move's record (the retune path reads it) and the trajectory a controller is sent happen
    on the thread that runs the ticks, the announcement ahead of the preemption's first setpoint (before, the
    worker published the move_started event and recorded the move itself)."""
    node, _, _ = planner({"pacing": "lockstep"})
    log: list[tuple[str, int, object]] = []  # (what, thread, payload), in the order it happened
    node.setpoint_pub.publish = lambda data: log.append(("setpoint", threading.get_ident(), decode_setpoint(data)))
    node.status_pub.publish = lambda msg: log.extend(("status", threading.get_ident(), r) for r in reports_from_msg(msg))
    add, send = node._planned_moves.add, node.outputs.move
    node._planned_moves.add = lambda move: (log.append(("record", threading.get_ident(), move)), add(move))
    node.outputs.move = lambda *args: (log.append(("trajectory", threading.get_ident(), None)), send(*args))[1]
    node._start_goal(TARGET, 1)  # lockstep: from rest inline
    node._emit(200)
    node._start_goal(np.array([0.5, 0.2]), 2)
    assert node.plans.busy and node.plans.move.at_tick == node.streamer.tick + 20  # PREEMPT_LEAD_TICKS
    assert node.plans.wait(30.0)
    node._emit(3000)
    assert {what for what, _, _ in log} == {"setpoint", "status", "record", "trajectory"}
    assert {thread for _, thread, _ in log} == {threading.get_ident()}
    begun = [(k, r) for k, (what, _, r) in enumerate(log) if what == "status" and r.values.get("event") == "move_started"]
    assert [r.values["move_id"] for _, r in begun] == ["1", "2"]
    at, second = begun[1]
    first_ns = int(second.values["start_stamp_ns"])
    (sent_at,) = [k for k, (what, _, sp) in enumerate(log) if what == "setpoint" and sp.stamp_ns == first_ns]
    assert at < sent_at  # announced before its first setpoint goes out
    assert [r.move_id for what, _, r in log if what == "record"] == [1, 2]
    np.testing.assert_array_equal([sp for what, _, sp in log if what == "setpoint"][-1].position, [0.5, 0.2])


@pytest.fixture
def held_design(monkeypatch):
    """The design worker's job waits for the returned event (set by the test) before it designs."""
    from flexaxis_planner.ros import node as node_module

    release = threading.Event()
    original = node_module._design_streamer

    def gated(config, start, *designer):
        assert release.wait(30.0)
        return original(config, start, *designer)

    monkeypatch.setattr(node_module, "_design_streamer", gated)
    return release


def events(statuses, event: str) -> list:
    return [r for r in statuses if r.values.get("event") == event]


def test_realtime_designs_a_change_off_the_tick_path_and_a_goal_from_rest_waits_for_it(planner, held_design):
    from rclpy.parameter import Parameter

    node, sent, statuses = planner({"pacing": "realtime"})
    before = node.streamer
    assert node.set_parameters([Parameter("law", value="si")])[0].successful  # the cheap checks only
    assert node.streamer is before and node.config["law"] == "zvd" and node.upcoming_config["law"] == "si"
    assert node._waits_for_design()  # a goal from rest now waits; the ticks go on holding
    node._take_design()
    node._emit(40)
    assert node.streamer is before and events(statuses, "parameters_pending") and not events(statuses, "parameters_applied")
    np.testing.assert_array_equal(positions(sent), np.tile([0.1, 0.2], (40, 1)))
    held_design.set()
    node._design.future.result(timeout=60.0)
    node._take_design()
    assert node.streamer.law == "si" and node.config["law"] == "si" and not node._waits_for_design()
    (applied,) = events(statuses, "parameters_applied")
    assert float(applied.values["design_s"]) > 0


def test_realtime_a_design_that_fails_is_refused_and_the_parameters_put_back(planner):
    """law ei with tolerance 1e-9 passes every cheap check; only the design finds it unusable."""
    from rclpy.parameter import Parameter

    node, _, statuses = planner({"pacing": "realtime"})
    result = node.set_parameters_atomically([Parameter("law", value="ei"), Parameter("tolerance", value=1e-9)])
    assert result.successful
    node._design.future.exception(timeout=60.0)
    node._take_design()
    (refused,) = events(statuses, "parameter_rejected")
    assert refused.level == "error" and refused.values["reason"] == node.params.rejections[-1]
    assert node.config["law"] == "zvd" and node.streamer.law == "zvd"  # the settings in use stay
    assert node.get_parameter("law").value == "zvd" and node.get_parameter("tolerance").value == 0.05  # put back
    assert node._design is None and not events(statuses, "parameters_applied")


def test_lockstep_designs_a_change_on_set_and_refuses_it_there(planner):
    from rclpy.parameter import Parameter

    node, _, _ = planner({"pacing": "lockstep"})
    result = node.set_parameters_atomically([Parameter("law", value="ei"), Parameter("tolerance", value=1e-9)])
    assert not result.successful and node.get_parameter("law").value == "zvd"
    assert node.set_parameters([Parameter("law", value="si")])[0].successful
    assert node.streamer.law == "si" and node._design is None  # deterministic: applied in the callback
