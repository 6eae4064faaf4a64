"""Timed path goals through the planner node in this process (issue 29): the goal's bytes in, its ticks called
directly (no timer, no graph), the worker waited for, nothing timed. The stream equals the offline shaped path;
every refusal is one status naming the rule, and the node goes on."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.serialization import serialize_message
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from flexaxis_msgs_py.cdr import decode_setpoint
from flexaxis_msgs_py.convert import Goal, PathGoal, goal_to_msg, path_to_msg
from flexaxis_msgs_py.path_bounds import PATH_RULE, max_goal_bytes
from flexaxis_planner.bases.timed_path import shape_path, timed_path
from flexaxis_planner.filters.shapers import make_shaper
from planner_harness import planner_nodes

BASE = {"joints": ["x", "y"], "frequency_hz": 9.8, "damping_ratio": 0.0132, "law": "zvd",
        "initial_position": [0.0, 0.0], "pacing": "realtime"}
VIA = PathGoal(("y", "x"), np.array([0.5, 1.2, 1.9, 2.5]),  # the message's joint order is not the node's
               np.array([[0.2, 0.1], [0.35, 0.4], [0.2, 0.7], [0.05, 0.7]]),
               np.array([[0.2, 0.2], [0.0, 0.4], [-0.25, 0.2], [0.0, 0.0]]))


@pytest.fixture
def planner(ros_context):
    yield from planner_nodes(ros_context, BASE)


def goal(node, msg, stamp: int) -> None:
    """The goal as the subscription hands it over (its CDR bytes), taken by the servo tick."""
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
    node._handle_goal(serialize_message(msg))
    assert node.plans.wait(30.0)


def events(statuses, name: str) -> list:
    return [r for r in statuses if r.values.get("event") == name]


def positions(sent) -> np.ndarray:
    return np.array([[*decode_setpoint(d).position, *decode_setpoint(d).velocity] for d in sent])


def test_a_path_goal_streams_the_offline_shaped_path_and_announces_its_deviation(planner):
    node, sent, statuses = planner()
    goal(node, path_to_msg(VIA), 11)
    node._emit(3000)
    (begun,) = events(statuses, "move_started")
    assert begun.values["goal_stamp_ns"] == "11" and begun.values["extra.path_points"] == "4"
    per_joint = [float(x) for x in begun.values["extra.path_deviation_m"].split(",")]
    passed, deviation = (float(begun.values[f"extra.path_{k}"]) for k in ("points_passed_m", "deviation_joint_space_m"))
    assert 0.0 < passed <= deviation + 2.0 * 1e-3  # a point meets the delayed path between samples: v_max·dt
    start = int(begun.values["start_stamp_ns"])
    first = next(k for k, d in enumerate(sent) if decode_setpoint(d).stamp_ns == start)
    zvd = make_shaper("zvd", 9.8, 0.0132)
    path = timed_path(VIA.times_s, VIA.positions[:, [1, 0]], VIA.velocities[:, [1, 0]], start=np.zeros((3, 2)))
    offline = shape_path(path, [zvd, zvd], 1e-3)
    streamed = np.array([decode_setpoint(d).position for d in sent[first:first + len(offline)]])
    np.testing.assert_allclose(streamed, offline[:, 0], rtol=0, atol=1e-12)  # round-off ~1e-15
    np.testing.assert_array_equal(decode_setpoint(sent[-1]).position, [0.7, 0.05])
    t = np.arange(len(offline)) * 1e-3 - float(zvd.amplitudes @ zvd.times)
    np.testing.assert_allclose(per_joint, np.abs(offline[:, 0] - path.at(t)[:, 0]).max(axis=0), rtol=0, atol=1e-12)


def test_refusals_name_the_rule_and_the_node_keeps_streaming(planner):
    node, sent, statuses = planner()
    untimed = JointTrajectory(joint_names=["x", "y"])
    untimed.points = [JointTrajectoryPoint(positions=[0.3, 0.3]), JointTrajectoryPoint(positions=[0.6, 0.6])]
    untimed.points[0].time_from_start.sec = 2
    goal(node, untimed, 1)
    partial = path_to_msg(PathGoal(("x",), np.array([0.5, 1.0]), np.array([[0.1], [0.2]])))
    goal(node, partial, 2)
    node._handle_goal(b"\x00\x01\x00\x00" + bytes(max_goal_bytes(2)))  # over the size bound: never decoded
    node._handle_goal(b"\x00\x01\x00\x00\x05\x00\x00\x00\x00\x00\x00\x00\xff\xff\xff\x7f")  # a header, then garbage
    reasons = [r.values["reason"] for r in events(statuses, "goal_rejected")]
    assert len(reasons) == 4
    assert reasons[0].startswith(PATH_RULE)
    assert "must name every joint: ['y'] missing" in reasons[1]
    assert reasons[2].startswith("goal message is") and "refused before decoding" in reasons[2]
    assert "could not be decoded" in reasons[3]
    assert [r.values["goal_stamp_ns"] for r in events(statuses, "goal_rejected")] == ["1", "2", "0", "5000000000"]
    goal(node, goal_to_msg(Goal(("x",), np.array([0.4]))), 9)  # and a point goal still moves
    node._emit(2000)
    assert [r.values["goal_stamp_ns"] for r in events(statuses, "move_started")] == ["9"]


@pytest.mark.parametrize("law", ["bangbang", "um_zv"])
def test_a_law_that_cannot_shape_a_path_is_refused_at_once(planner, law):
    node, _, statuses = planner({"law": law})
    node._handle_goal(serialize_message(path_to_msg(VIA)))
    assert not node.plans.busy and not node.streamer.is_moving  # refused on the goal's tick, nothing planned
    (refused,) = events(statuses, "goal_rejected")
    assert f"law '{law}'" in refused.values["reason"] and "'zvd'" in refused.values["reason"]


def test_max_path_deviation_refuses_a_path_shaped_beyond_it(planner):
    node, _, statuses = planner({"max_path_deviation": 1e-4})
    goal(node, path_to_msg(VIA), 4)
    node._emit(5)
    (refused,) = events(statuses, "goal_rejected")
    assert "beyond max_path_deviation 0.0001 m" in refused.values["reason"] and not node.streamer.is_moving


def test_a_path_replacing_a_path_mid_way_is_announced_and_carries_on_without_a_jump(planner):
    node, sent, statuses = planner()
    goal(node, path_to_msg(VIA), 1)
    node._emit(900)
    later = PathGoal(("x", "y"), np.array([0.8, 1.6]), np.array([[0.5, 0.4], [0.4, 0.4]]),
                     np.array([[-0.1, 0.0], [0.0, 0.0]]))
    goal(node, path_to_msg(later), 2)
    node._emit(4000)
    begun = events(statuses, "move_started")
    assert [r.values["goal_stamp_ns"] for r in begun] == ["1", "2"] and "extra.path_deviation_m" in begun[1].values
    assert events(statuses, "goal_rejected") == []
    values = positions(sent)  # p and v of both joints, consecutive ticks
    dt, v_max, a_max = 1e-3, 2.0, 4.0  # the node's limits (defaults)
    assert np.abs(np.diff(values[:, :2], axis=0)).max() <= v_max * dt * (1 + 1e-9)
    assert np.abs(np.diff(values[:, 2:], axis=0)).max() <= a_max * dt * (1 + 1e-9)
    np.testing.assert_array_equal(values[-1, :2], [0.4, 0.4])


def test_max_path_deviation_is_a_checked_parameter_of_the_shipped_file():
    from pathlib import Path

    import yaml

    from flexaxis_planner.ros.planner_params import PLANNER_PARAMS

    spec = {p.name: p for p in PLANNER_PARAMS}["max_path_deviation"]
    assert spec.default == 0.0 and spec.check(0.002) is None
    assert spec.check(-0.1) == "max_path_deviation must be in [0, 1000], got -0.1"
    shipped = Path(__file__).resolve().parents[2] / "src" / "flexaxis_sim" / "config" / "flexaxis.yaml"
    assert yaml.safe_load(shipped.read_text())["planner"]["ros__parameters"]["max_path_deviation"] == 0.0


def test_setting_max_path_deviation_out_of_range_is_refused_and_the_value_kept(planner):
    from rclpy.parameter import Parameter

    node, _, _ = planner()
    result = node.set_parameters([Parameter("max_path_deviation", value=-1.0)])[0]
    assert not result.successful and "max_path_deviation" in result.reason and "1000" in result.reason  # the descriptor's range
    assert node.get_parameter("max_path_deviation").value == 0.0
