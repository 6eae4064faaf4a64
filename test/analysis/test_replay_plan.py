"""The pure part of `flexaxis replay`: topics, QoS kinds, send times."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flexaxis_msgs_py.convert import Report
from flexaxis_sim.replay.plan import ReplayClock, check_rate, replay_offsets_s, replay_topics, report_keys, topic_kind

RECORDED = {
    "/flexaxis/setpoint": "trajectory_msgs/msg/JointTrajectory",
    "/flexaxis/load_states": "sensor_msgs/msg/JointState",
    "/flexaxis/joint_states": "sensor_msgs/msg/JointState",
    "/flexaxis/planner_status": "diagnostic_msgs/msg/DiagnosticArray",
    "/flexaxis/move_report": "diagnostic_msgs/msg/DiagnosticArray",
    "/flexaxis/axis_status": "diagnostic_msgs/msg/DiagnosticArray",
    "/flexaxis/goal": "trajectory_msgs/msg/JointTrajectory",
    "/gantry/flexaxis/setpoint": "trajectory_msgs/msg/JointTrajectory",
    "/chatter": "std_msgs/msg/String",
}


def test_default_topics_are_what_a_monitor_needs():
    chosen = replay_topics(RECORDED)
    assert [t.name for t in chosen] == ["/flexaxis/setpoint", "/flexaxis/load_states", "/flexaxis/planner_status"]
    assert [t.kind for t in chosen] == ["servo", "servo", "status"]
    assert [t.is_event for t in chosen] == [False, False, True]
    encoder = replay_topics(RECORDED, measure="encoder")
    assert [t.name for t in encoder][1] == "/flexaxis/joint_states"
    no_load = {k: v for k, v in RECORDED.items() if k != "/flexaxis/load_states"}
    assert "/flexaxis/joint_states" in [t.name for t in replay_topics(no_load)]


def test_requested_topics_by_full_name_or_ending():
    chosen = replay_topics(RECORDED, ["/flexaxis/goal", "chatter", "/gantry/flexaxis/setpoint"])
    assert [(t.name, t.kind) for t in chosen] == [("/flexaxis/goal", "goal"), ("/chatter", "other"),
                                                  ("/gantry/flexaxis/setpoint", "servo")]
    assert [t.name for t in replay_topics(RECORDED, ["flexaxis/load_states", "/flexaxis/load_states"])] == [
        "/flexaxis/load_states"]
    with pytest.raises(ValueError, match="matches several topics"):
        replay_topics(RECORDED, ["flexaxis/setpoint"])
    with pytest.raises(ValueError, match="'/nope' is not a recorded topic"):
        replay_topics(RECORDED, ["/nope"])
    with pytest.raises(ValueError, match="not a recorded topic"):
        replay_topics(RECORDED, [""])
    with pytest.raises(ValueError, match="not a flexaxis recording"):
        replay_topics({"/chatter": "std_msgs/msg/String"})


def test_topic_kinds():
    assert topic_kind("/a/b/flexaxis/load_states") == "servo"
    assert topic_kind("/flexaxis/move_report") == "status"
    assert topic_kind("/flexaxis/goal") == "goal"
    assert topic_kind("/xflexaxis/setpoint") == "other"


@pytest.mark.parametrize(("rate", "words"), [(-1.0, "finite and >= 0"), (math.nan, "finite and >= 0"),
                                             (math.inf, "finite and >= 0"), ("fast", "a real number"),
                                             (None, "a real number")])
def test_bad_rates_are_refused(rate, words):
    with pytest.raises(ValueError, match=f"rate must be {words}"):
        check_rate(rate)


def test_send_times_scale_with_the_rate():
    log = np.array([10_000_000_000, 10_001_000_000, 10_003_000_000, 12_000_000_000], dtype=np.int64)
    assert replay_offsets_s(log, 1.0) == pytest.approx([0.0, 0.001, 0.003, 2.0], abs=1e-15)
    assert replay_offsets_s(log, 2.0) == pytest.approx([0.0, 0.0005, 0.0015, 1.0], abs=1e-15)
    assert replay_offsets_s(log, 0.5) == pytest.approx([0.0, 0.002, 0.006, 4.0], abs=1e-15)
    assert np.array_equal(replay_offsets_s(log, 0.0), np.zeros(4))
    assert replay_offsets_s([], 1.0).size == 0
    assert ReplayClock(100, 4.0).due_s(100 + 2_000_000_000) == pytest.approx(0.5)
    assert ReplayClock(100, 4.0).due_s(50) == 0.0


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, 10**12), min_size=1, max_size=50), st.floats(0.1, 50.0))
def test_send_times_keep_the_file_order(log_times, rate):
    offsets = replay_offsets_s(log_times, rate)
    assert offsets[0] == 0.0 and np.all(np.diff(offsets) >= 0)
    expected = np.maximum.accumulate(np.maximum(np.array(log_times) - log_times[0], 0) * 1e-9 / rate)
    assert np.allclose(offsets, expected, rtol=1e-12, atol=0)


def test_report_keys_take_only_move_reports():
    reports = [Report("flexaxis/move", values={"move_id": 3, "start_stamp_ns": 17}),
               Report("flexaxis/planner", values={"move_id": 4, "start_stamp_ns": 18})]
    assert report_keys(reports) == {("3", "17")}
