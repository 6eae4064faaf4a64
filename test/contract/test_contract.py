"""The topic contract: converters, validation, and round trips through real CDR serialization."""

from __future__ import annotations

import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from hypothesis import given, settings
from hypothesis import strategies as st
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from flexaxis_msgs_py import qos, topics
from flexaxis_msgs_py.checks import ContractError
from flexaxis_msgs_py.convert import (
    EncoderSample,
    Goal,
    Report,
    Setpoint,
    encoder_from_msg,
    encoder_to_msg,
    goal_from_msg,
    goal_to_msg,
    reports_from_msg,
    reports_to_msg,
    setpoint_from_msg,
    setpoint_to_msg,
)
from flexaxis_msgs_py.stamps import MAX_NS, from_ns, to_ns

finite = st.floats(min_value=-1e3, max_value=1e3, allow_nan=False)
stamps = st.integers(min_value=0, max_value=MAX_NS)


def through_cdr(msg):
    return deserialize_message(serialize_message(msg), type(msg))


@settings(max_examples=50, deadline=None)
@given(stamps)
def test_stamp_round_trip(ns):
    assert to_ns(from_ns(ns)) == ns


@pytest.mark.parametrize("ns", [-1, MAX_NS + 1])
def test_stamp_out_of_range(ns):
    with pytest.raises(ValueError, match="stamp must be in"):
        from_ns(ns)


@settings(max_examples=50, deadline=None)
@given(st.lists(finite, min_size=1, max_size=4), stamps)
def test_setpoint_round_trip_through_cdr(values, ns):
    names = tuple(f"j{i}" for i in range(len(values)))
    sample = Setpoint(ns, names, np.array(values), -np.array(values), 2 * np.array(values))
    back = setpoint_from_msg(through_cdr(setpoint_to_msg(sample)), expected_joints=names)
    assert back.stamp_ns == ns and back.joint_names == names
    np.testing.assert_array_equal(back.position, sample.position)
    np.testing.assert_array_equal(back.velocity, sample.velocity)
    np.testing.assert_array_equal(back.acceleration, sample.acceleration)


def test_goal_and_encoder_round_trip_through_cdr():
    goal = Goal(("x", "y"), np.array([0.9, -0.1]))
    back = goal_from_msg(through_cdr(goal_to_msg(goal)), expected_joints=("x", "y", "z"))
    assert back.joint_names == ("x", "y")
    np.testing.assert_array_equal(back.positions, goal.positions)

    enc = EncoderSample(123_456_789, ("x",), np.array([0.25]), np.array([1.5]))
    back_enc = encoder_from_msg(through_cdr(encoder_to_msg(enc)))
    assert back_enc.stamp_ns == enc.stamp_ns
    np.testing.assert_array_equal(back_enc.position, [0.25])
    np.testing.assert_array_equal(back_enc.velocity, [1.5])


def test_reports_round_trip_keep_numbers_and_levels():
    reports = [
        Report("flexaxis/move", "done", "ok", "x", {"law": "zvd", "cycle_time_s": 1.0123456789, "lost": 0}),
        Report("flexaxis/planner", "rejected", "error", "", {"reason": "bad", "nan_value": math.nan}),
    ]
    back = reports_from_msg(through_cdr(reports_to_msg(reports, stamp_ns=5)))
    assert [r.level for r in back] == ["ok", "error"]
    assert back[0].values["law"] == "zvd"
    assert back[0].number("cycle_time_s") == 1.0123456789
    assert back[0].number("lost") == 0
    assert math.isnan(back[1].number("nan_value"))


def test_goal_uses_last_point():
    msg = JointTrajectory(joint_names=["x"])
    msg.points = [JointTrajectoryPoint(positions=[0.1]), JointTrajectoryPoint(positions=[0.7])]
    assert goal_from_msg(msg).positions[0] == 0.7


def _goal(names, *points):
    msg = JointTrajectory(joint_names=list(names))
    msg.points = [JointTrajectoryPoint(positions=list(p)) for p in points]
    return msg


@pytest.mark.parametrize(
    ("msg", "expected", "field"),
    [
        (_goal(["x"]), None, "points is empty"),
        (_goal([], [0.1]), None, "joint_names is empty"),
        (_goal(["x"], [math.nan]), None, "points[0].positions[0] must be finite"),
        (_goal(["x"], [0.1], [math.inf]), None, "points[1].positions[0] must be finite"),
        (_goal(["x", "y"], [0.1]), None, "points[0].positions has 1 values, expected 2"),
        (_goal(["x", "x"], [0.1, 0.2]), None, "duplicate joint names"),
        (_goal(["q"], [0.1]), ("x",), "unknown joints ['q']"),
    ],
)
def test_bad_goals_name_the_field(msg, expected, field):
    with pytest.raises(ContractError) as err:
        goal_from_msg(msg, expected_joints=expected)
    assert field in str(err.value)
    assert isinstance(err.value, ValueError)


def test_bad_setpoint_and_encoder_name_the_field():
    msg = setpoint_to_msg(Setpoint(0, ("x",), np.array([0.0]), np.array([0.0]), np.array([0.0])))
    msg.points[0].velocities = [math.nan]
    with pytest.raises(ContractError, match=r"points\[0\]\.velocities\[0\] must be finite"):
        setpoint_from_msg(msg)
    msg.points = []
    with pytest.raises(ContractError, match="points has 0 entries"):
        setpoint_from_msg(msg)
    state = JointState(name=["x"], position=[0.0, 1.0])
    with pytest.raises(ContractError, match="position has 2 values, expected 1"):
        encoder_from_msg(state)


def test_bad_report_level():
    with pytest.raises(ContractError, match="level must be one of"):
        reports_to_msg([Report("n", level="fatal")])
    msg = DiagnosticArray()
    msg.status = reports_to_msg([Report("n")]).status
    msg.status[0].level = b"\x09"
    with pytest.raises(ContractError, match=r"status\[0\]\.level"):
        reports_from_msg(msg)


def test_qos_contract():
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    assert qos.SETPOINT_QOS.reliability == ReliabilityPolicy.RELIABLE
    assert qos.SETPOINT_QOS.depth >= 1000
    assert qos.MONITOR_QOS.reliability == ReliabilityPolicy.BEST_EFFORT
    assert qos.REPORT_QOS.durability == DurabilityPolicy.TRANSIENT_LOCAL


def test_topics_are_relative_and_namespace(ros_context):
    import rclpy.node

    node = rclpy.node.Node("contract_probe", namespace="/gantry", context=ros_context)
    try:
        for name in topics.TYPES:
            assert not name.startswith("/")
            pub = node.create_publisher(JointTrajectory, name, 1)
            assert pub.topic_name == f"/gantry/{name}"
            node.destroy_publisher(pub)
    finally:
        node.destroy_node()
