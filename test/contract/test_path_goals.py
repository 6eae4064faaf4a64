"""The goal contract (issue 29): a timed path, a point goal, or a refusal naming the rule; bounded before any work."""

from __future__ import annotations

import math

import numpy as np
import pytest
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from flexaxis_msgs_py.checks import ContractError
from flexaxis_msgs_py.convert import (
    MAX_PATH_DURATION_S,
    MAX_PATH_POINTS,
    PATH_RULE,
    Goal,
    PathGoal,
    goal_from_msg,
    path_to_msg,
)

JOINTS = ("x", "y")


def _point(positions, t_s=0.0, velocities=None, accelerations=None) -> JointTrajectoryPoint:
    point = JointTrajectoryPoint(positions=list(positions))
    if velocities is not None:
        point.velocities = list(velocities)
    if accelerations is not None:
        point.accelerations = list(accelerations)
    ns = round(t_s * 1e9)
    point.time_from_start.sec, point.time_from_start.nanosec = divmod(ns, 1_000_000_000)
    return point


def _goal(points, names=JOINTS) -> JointTrajectory:
    return JointTrajectory(joint_names=list(names), points=list(points))


def test_strictly_increasing_times_make_a_timed_path_with_every_field():
    msg = _goal([_point([0.1, 0.2], 0.0, [0.0, 0.0]), _point([0.3, 0.1], 0.5, [0.2, -0.1]),
                 _point([0.4, 0.0], 1.25, [0.0, 0.0])])
    goal = goal_from_msg(msg, expected_joints=JOINTS)
    assert isinstance(goal, PathGoal)
    np.testing.assert_array_equal(goal.times_s, [0.0, 0.5, 1.25])
    np.testing.assert_array_equal(goal.positions, [[0.1, 0.2], [0.3, 0.1], [0.4, 0.0]])
    np.testing.assert_array_equal(goal.velocities, [[0.0, 0.0], [0.2, -0.1], [0.0, 0.0]])
    assert goal.accelerations is None


def test_a_path_round_trips_through_its_message():
    path = PathGoal(JOINTS, np.array([0.2, 0.7, 1.1]), np.array([[0.1, 0.0], [0.2, 0.3], [0.2, 0.3]]),
                    np.array([[0.0, 0.0], [0.1, 0.2], [0.0, 0.0]]), np.zeros((3, 2)))
    back = goal_from_msg(path_to_msg(path))
    assert isinstance(back, PathGoal)
    np.testing.assert_array_equal(back.times_s, path.times_s)  # whole nanoseconds: exact in float64
    for field in ("positions", "velocities", "accelerations"):
        np.testing.assert_array_equal(getattr(back, field), getattr(path, field))


def test_one_point_or_every_point_at_zero_is_a_point_goal():
    one = goal_from_msg(_goal([_point([0.4], 2.0)], names=("x",)), expected_joints=JOINTS)
    assert isinstance(one, Goal) and one.joint_names == ("x",) and one.positions.tolist() == [0.4]
    untimed = goal_from_msg(_goal([_point([0.1, 0.2]), _point([0.5, 0.6])]))
    assert isinstance(untimed, Goal) and untimed.positions.tolist() == [0.5, 0.6]


@pytest.mark.parametrize("times", [(0.5, 0.5), (1.0, 0.5), (0.0, 0.4, 0.0), (0.3, 0.0)])
def test_a_multi_point_goal_without_increasing_times_is_refused_with_the_rule(times):
    msg = _goal([_point([0.1 * (i + 1), 0.0], t) for i, t in enumerate(times)])
    with pytest.raises(ContractError) as err:
        goal_from_msg(msg, expected_joints=JOINTS)
    text = str(err.value)
    assert text.startswith(PATH_RULE) and "time_from_start" in text and "\n" not in text


@pytest.mark.parametrize(
    ("points", "names", "field"),
    [
        ([_point([0.1, 0.0], 0.5), _point([math.nan, 0.0], 1.0)], JOINTS, "points[1].positions[0] must be finite"),
        ([_point([0.1, 0.0], 0.5, [0.0, 0.0]), _point([0.2, 0.0], 1.0)], JOINTS,
         "points[1].velocities has 0 values, expected 2 (one per joint name) at every point, or none at any"),
        ([_point([0.1, 0.0], 0.5), _point([0.2, 0.0], 1.0, None, [0.0, math.inf])], JOINTS,
         "points[0].accelerations has 0 values"),
        ([_point([0.1], 0.5), _point([0.2], 1.0)], ("x",), "must name every joint: ['y'] missing"),
        ([_point([0.1, 0.0], 0.5), _point([0.2, 0.0], 1.0)], ("x", "x"), "duplicate joint names"),
        ([_point([0.1, 0.0], 0.5), _point([0.2, 0.0], 1.0)], ("x", "q"), "unknown joints ['q']"),
        ([_point([0.1, 0.0], 0.5), _point([0.2, 0.0], 1e9)], JOINTS,
         f"points[1].time_from_start must be in [0, {MAX_PATH_DURATION_S:g}] s, got 1e+09 s"),
    ],
)
def test_bad_paths_name_the_field_and_its_range(points, names, field):
    with pytest.raises(ContractError) as err:
        goal_from_msg(_goal(points, names), expected_joints=JOINTS)
    assert field in str(err.value)


def test_a_negative_time_from_start_is_refused_with_the_range():
    point = _point([0.1, 0.0])
    point.time_from_start.sec = -3
    with pytest.raises(ContractError, match=r"points\[0\].time_from_start must be in \[0, "):
        goal_from_msg(_goal([point]), expected_joints=JOINTS)


def test_a_huge_goal_is_refused_by_its_count_before_any_point_is_read():
    class Unreadable:  # reading any point's field would fail the test
        def __getattr__(self, name):
            raise AssertionError(f"point field {name} read")

    msg = JointTrajectory(joint_names=list(JOINTS))
    points = [Unreadable()] * (10**6)
    fake = type("Msg", (), {"joint_names": msg.joint_names, "points": points})()
    with pytest.raises(ContractError, match=f"points has 1000000 entries, at most {MAX_PATH_POINTS} allowed"):
        goal_from_msg(fake, expected_joints=JOINTS)


@pytest.mark.parametrize("joints", [1, 3])
def test_the_largest_path_the_contract_takes_fits_the_size_bound_and_a_million_points_do_not(joints):
    from rclpy.serialization import serialize_message

    from flexaxis_msgs_py.path_bounds import goal_size_refusal, max_goal_bytes

    names = [f"joint_with_a_long_name_{k:041d}" for k in range(joints)]  # 64 characters each
    values = [0.5] * joints
    full = JointTrajectory(joint_names=names)
    full.header.frame_id = "f" * 1000
    full.points = [JointTrajectoryPoint(positions=values, velocities=values, accelerations=values, effort=values)
                   for _ in range(MAX_PATH_POINTS)]
    size = len(serialize_message(full))
    assert size <= max_goal_bytes(joints) and goal_size_refusal(size, joints) is None

    def bare(count: int) -> int:  # one position per joint and nothing else: the smallest points there are
        msg = JointTrajectory(joint_names=names)
        msg.points = [JointTrajectoryPoint(positions=values) for _ in range(count)]
        return len(serialize_message(msg))

    per_point = bare(200) - bare(100)  # CDR: every bare point has the same size
    million = bare(100) + (10**6 - 100) * per_point
    reason = goal_size_refusal(million, joints)
    assert reason is not None and f"over the {max_goal_bytes(joints)} bytes of {MAX_PATH_POINTS} points" in reason
