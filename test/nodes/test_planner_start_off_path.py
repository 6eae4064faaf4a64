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

BASE = {"joints": ["x", "y"], "frequency_hz": 9.8, "damping_ratio": 0.0132, "law": "zvd", "initial_position": [0.1, 0.2]}
TARGET = np.array([0.9, 0.2])


@pytest.fixture
def planner(ros_context):
    from rclpy.parameter import Parameter

    from flexaxis_planner.ros.node import PlannerNode

    made = []

    def make(overrides):
        node = PlannerNode(context=ros_context, parameter_overrides=[Parameter(k, value=v) for k, v in {**BASE, **overrides}.items()])
        sent: list = []
        statuses: list = []
        node.setpoint_pub.publish = sent.append
        node.status_pub.publish = lambda msg: statuses.extend(reports_from_msg(msg))
        made.append(node)
        return node, sent, statuses

    yield make
    for node in made:
        node.close()
        node.destroy_node()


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
    node._planning.future.result(timeout=30.0)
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
    node._planning.future.result(timeout=30.0)
    node._emit(1)  # the start begins; the queued goal preempts it (off the path again)
    assert node.streamer.is_moving and node._planning is not None and node._planning.at_tick is not None
    node._planning.future.result(timeout=30.0)
    node._emit(3000)
    assert [r.values["move_id"] for r in started(statuses)] == ["1", "2"]
    np.testing.assert_array_equal(positions(sent)[-1], [0.5, 0.2])


def test_lockstep_plans_a_move_from_rest_inline_at_the_goals_tick(planner, held_plan):
    held_plan.set()  # inline: nothing waits
    node, sent, statuses = planner({"pacing": "lockstep"})
    tick = node.streamer.tick
    node._start_goal(TARGET, 3)
    assert node._planning is None and node.streamer.is_moving and node.streamer.end_tick > tick
    assert len(started(statuses)) == 1
