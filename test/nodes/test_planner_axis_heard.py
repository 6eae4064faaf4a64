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


class Clock:
    """The node module's monotonic clock, set by the test (ns)."""

    def __init__(self, now_ns: int) -> None:
        self.now_ns = now_ns

    def __call__(self) -> int:
        return self.now_ns


def silences(statuses) -> list[dict]:
    return [r.values | {"message": r.message} for r in statuses if r.values.get("event") == "axis_silent"]


@pytest.mark.parametrize(("checks_s", "late_s"), [
    ((0.05, 0.10, 0.15, 0.20, 0.25, 0.30, 0.35), 0.0),  # every 50 ms: reported at the first check past 0.3 s
    ((0.05, 1.00), 0.9),  # the check after 0.05 s came 0.95 s later (a starved process)
])
def test_a_silent_axis_is_reported_with_how_late_the_check_ran(planner, monkeypatch, checks_s, late_s):
    from flexaxis_planner.ros import node as node_module

    node, sent, statuses = planner()
    clock = Clock(10**12)
    monkeypatch.setattr(node_module.time, "monotonic_ns", clock)
    node._on_timer()
    node._on_encoder(encode_joint_state(node.servo_clock.stamp_ns(0), ("x",), [0.0]))  # heard at t = 0
    answered_ns = clock.now_ns
    node._check_axis()
    for t in checks_s:
        node._emit(1)  # a tick the axis does not answer
        clock.now_ns = answered_ns + round(t * 1e9)
        node._check_axis()
    (event,) = silences(statuses)
    assert f"no encoder answer for {checks_s[-1]:.2f} s" in event["message"]
    assert float(event["check_late_s"]) == pytest.approx(late_s, abs=1e-9)
    # on time, the report comes within the silence rule plus one check period
    assert checks_s[-1] - float(event["check_late_s"]) <= node_module.AXIS_SILENCE_S + node_module.AXIS_CHECK_PERIOD_S + 1e-9
