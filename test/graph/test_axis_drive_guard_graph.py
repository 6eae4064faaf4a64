"""The drive guard through a real axis process, on each of its three inputs (issue 22, items 2, 3 and 7).

The test's own node publishes what a hostile or broken upstream would: values outside the stroke (5 m on a
0..1 m stroke, -3 m, -1e6 m, 1e300 m), a step with v = a = 0, a second publisher; it reads the axis's answers
(what the plant did) and waits on the axis's status counts. Then a real planner: restarted elsewhere, it
starts where the axis holds; given limits beyond the axis's declaration, it refuses them with one line.
Each fails on the code before the guard: the axis followed 5 m (48.8 m/s) on the ros2_control inputs, followed
the step on all three, took a second publisher's commands, and the planner accepted any limits.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import pytest
from builtin_interfaces.msg import Duration
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from flexaxis_msgs_py import qos, topics
from flexaxis_msgs_py.cdr import encode_setpoint

pytestmark = pytest.mark.graph

INPUTS = ("flexaxis", "forward_command", "joint_trajectory")
PERIOD_NS = 1_000_000
STROKE = (-0.1, 1.1)  # the axis's 0..1 m with its stated 10 % margin (setpoint_guard.POSITION_MARGIN)
TIMEOUT_S = 20.0


class Upstream:
    """Publishes on one axis input from the test's node; records the axis's answers."""

    def __init__(self, running, axis_input: str) -> None:
        self.running, self.kind = running, axis_input
        node = running.client.node
        self.answers: list[float] = []
        answer_topic = topics.JOINT_STATES if axis_input == "flexaxis" else "joint_states"
        node.create_subscription(JointState, answer_topic, lambda m: self.answers.extend(m.position[:1]),
                                 qos.SETPOINT_QOS)
        if axis_input == "flexaxis":
            self.pub = node.create_publisher(JointTrajectory, topics.SETPOINT, qos.SETPOINT_QOS)
        elif axis_input == "forward_command":
            self.pub = node.create_publisher(Float64MultiArray, "forward_position_controller/commands", qos.SETPOINT_QOS)
        else:
            self.pub = node.create_publisher(JointTrajectory, "joint_trajectory_controller/joint_trajectory", qos.GOAL_QOS)
        self.tick = 1000
        assert self.spin_until(lambda: self.pub.get_subscription_count() >= 1), "the axis never matched the input"

    def spin_until(self, condition: Callable[[], bool], timeout_s: float = TIMEOUT_S) -> bool:
        return bool(self.running.client.spin_until(condition, timeout_s))

    def send(self, positions: list[float]) -> None:
        """flexaxis/forward_command: one setpoint per tick (v = a = 0); joint_trajectory: a trajectory per value,
        its one point 10 ms on (JTC interpolates from where it is)."""
        for p in positions:
            if self.kind == "flexaxis":
                self.pub.publish(encode_setpoint(self.tick * PERIOD_NS, ("x",), [p], [0.0], [0.0]))
            elif self.kind == "forward_command":
                self.pub.publish(Float64MultiArray(data=[p]))
            else:
                point = JointTrajectoryPoint(positions=[p], time_from_start=Duration(sec=0, nanosec=10_000_000))
                self.pub.publish(JointTrajectory(joint_names=["x"], points=[point]))
            self.tick += 1

    def hold(self, position: float, ticks: int) -> None:
        """``ticks`` answers at ``position`` (a trajectory input answers every tick by itself)."""
        wanted = len(self.answers) + ticks
        if self.kind == "joint_trajectory":
            self.send([position])
        else:
            for start in range(0, ticks, 200):
                self.send([position] * min(200, ticks - start))
                self.spin_until(lambda: len(self.answers) >= wanted - ticks + start + min(200, ticks - start), 5.0)
        assert self.spin_until(lambda: len(self.answers) >= wanted), f"{len(self.answers)} answers, {wanted} wanted"

    def count(self, key: str) -> int:
        statuses = [r for r in self.running.client.axis_statuses if key in r.values]
        return int(float(statuses[-1].values[key])) if statuses else 0

    def wait_count(self, key: str, at_least: int) -> None:
        assert self.spin_until(lambda: self.count(key) >= at_least), f"{key} = {self.count(key)}, {at_least} wanted"


def axis_alone(flexaxis_graph, axis_input: str) -> Upstream:
    running = flexaxis_graph({"axis": {"input": axis_input, "publish_load": False}}, nodes=("axis",))
    return Upstream(running, axis_input)


@pytest.mark.parametrize("axis_input", INPUTS)
def test_values_outside_the_stroke_are_refused_on_every_input(flexaxis_graph, axis_input):
    up = axis_alone(flexaxis_graph, axis_input)
    up.hold(0.0, 50)
    up.send([5.0, -3.0, -1e6, 1e300])
    up.wait_count("refused_out_of_stroke", 4)
    up.hold(0.0, 500)  # 500 good commands after 1e300
    assert all(math.isfinite(p) and STROKE[0] <= p <= STROKE[1] for p in up.answers)  # before: 5 m, then 1e290
    assert abs(up.answers[-1]) < 1e-9


@pytest.mark.parametrize("axis_input", INPUTS)
def test_a_step_is_refused_and_the_stream_is_not_resumed_by_a_jump(flexaxis_graph, axis_input):
    up = axis_alone(flexaxis_graph, axis_input)
    up.hold(0.0, 50)
    up.hold(0.05, 300)  # a 50 mm step with v = a = 0, then a stream that goes on from it
    assert up.spin_until(lambda: up.count("refused_discontinuous") + up.count("refused_over_limit") >= 1)
    assert max(abs(p) for p in up.answers) < 1e-9  # the axis held where it was: before, it followed the step
    up.hold(0.0, 50)  # a stream that starts where the axis holds is taken again
    up.wait_count("streams_resumed", 2)


@pytest.mark.parametrize("axis_input", ["forward_command", "joint_trajectory"])
def test_a_second_publisher_on_a_controller_input_is_refused(flexaxis_graph, axis_input):
    up = axis_alone(flexaxis_graph, axis_input)
    up.hold(0.0, 50)
    second = Upstream(up.running, axis_input)  # another publisher on the same topic

    def both_sent_and_refused() -> bool:
        up.send([0.0])
        second.send([0.02])
        return up.count("refused_second_publisher") >= 1

    assert up.spin_until(both_sent_and_refused), up.running.graph.log_tail("axis")  # counted every 0.1 s
    up.wait_count("refused_second_publisher", 1)
    assert max(abs(p) for p in up.answers) < 1e-9  # before: the axis took both (7 mm in the probe)


def test_a_restarted_planner_starts_where_the_axis_holds(flexaxis_graph):
    running = flexaxis_graph({"planner": {"law": "jerk"}, "monitor": {"settle_s": 0.5}})
    client = running.client
    answers: list[float] = []
    client.node.create_subscription(JointState, topics.JOINT_STATES, lambda m: answers.extend(m.position[:1]),
                                    qos.SETPOINT_QOS)
    move = running.move([0.2414])
    running.wait_report(move)
    planner = running.graph.processes["planner"]
    planner.terminate()
    planner.wait(timeout=10)
    statuses_before = len(client.statuses)
    heard = len(answers)
    running.graph.start_node("planner")  # the same parameters: initial_position 0.0
    assert client.spin_until(lambda: any(r.values.get("event") == "start_at_axis" for r in client.statuses[statuses_before:]),
                             TIMEOUT_S), "the restarted planner never started where the axis holds"
    assert client.spin_until(lambda: len(answers) > heard + 500, TIMEOUT_S)
    steps = [abs(b - a) for a, b in zip(answers[heard:], answers[heard + 1:])]
    # no answer further from the last than the axis moves in a tick at twice max_velocity (4 mm; the mode's ringing
    # after the move is micrometres): before, 0.2414 -> 0.0000 m between two answers
    assert max(steps) < 2 * 2.0 * 1e-3 and abs(answers[-1] - 0.2414) < 1e-4
    client.spin_until(lambda: any(r.values.get("event") == "heartbeat" for r in client.statuses[statuses_before:]), TIMEOUT_S)
    move = client.send_goal(("x",), [0.5])
    client.wait_report(move)  # the move from where the axis held, taken by the axis to its end
    assert abs(answers[-1] - 0.5) < 1e-4


def test_the_planner_refuses_limits_beyond_the_axis_declaration(flexaxis_graph):
    running = flexaxis_graph({"planner": {"min_position": [-1000.0], "max_position": [1000.0], "max_velocity": [1e3]}},
                             nodes=("axis", "planner"))
    client = running.client
    assert client.spin_until(lambda: any(r.values.get("event") == "limits_refused" for r in client.statuses), TIMEOUT_S)
    refused = next(r for r in client.statuses if r.values.get("event") == "limits_refused")
    assert "min_position" in refused.message and "allowed [0, 1] m" in refused.message and "\n" not in refused.message
    with pytest.raises(Exception, match=r"min_position.*allowed \[0, 1\] m"):
        running.move([0.5])
    results = running.set_parameters("planner", {"min_position": [0.0], "max_position": [1.0]})
    assert all(ok for ok, _ in results), results  # the stroke back within the axis's; the velocity still beyond
    with pytest.raises(Exception, match=r"max_velocity.*allowed \(0, 2\] m/s"):
        running.move([0.5])
    (ok, reason), = running.set_parameters("planner", {"max_velocity": [1e3]})
    assert not ok and "max_velocity" in reason and "(0, 2] m/s" in reason
    (ok, _), = running.set_parameters("planner", {"max_velocity": [2.0]})
    assert ok
    move = running.move([0.5])  # and it keeps running: the next goal is planned
    assert move.targets[0] == 0.5
