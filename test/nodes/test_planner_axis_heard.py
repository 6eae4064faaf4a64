"""The planner's heartbeat says whether it has heard the axis (``axis_heard``): what a graph's readiness waits on,
since a publisher matched to the axis's reader is not yet a setpoint delivered and answered."""

from __future__ import annotations

import pytest

from flexaxis_msgs_py.cdr import encode_joint_state
from planner_harness import planner_nodes


@pytest.fixture
def planner(ros_context):
    yield from planner_nodes(ros_context, {"pacing": "realtime"})


def heartbeat(node, statuses) -> dict:
    node._heartbeat()
    return [r.values for r in statuses if r.values.get("event") == "heartbeat"][-1]


def test_axis_heard_turns_true_with_the_first_encoder_answer_and_stays(planner):
    node, sent, statuses = planner()
    node._on_timer()  # setpoints go out; nothing answers yet
    first = heartbeat(node, statuses)
    assert sent and first["axis_heard"] == "false" and first["pacing"] == "realtime"  # readiness waits on it in realtime
    node._on_encoder(encode_joint_state(node.servo_clock.stamp_ns(0), ("x",), [0.0]))
    assert heartbeat(node, statuses)["axis_heard"] == "true"
    assert heartbeat(node, statuses)["axis_heard"] == "true"  # a later silence is axis_silent's to say
