"""The planner node with a command-stream input, in this process: its ticks called directly (no timer, no graph).

Messages go to the stream subscription's handler, ticks to ``_emit``; what goes out is compared with the offline
CommandStream fed the same commands at the same ticks, and the statuses with what the monitor takes as a move."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from flexaxis_msgs_py.cdr import decode_setpoint
from flexaxis_msgs_py.moves import move_start_from_report
from flexaxis_planner.command_stream import CommandStream
from flexaxis_planner.envelope import Envelope
from flexaxis_planner.filters.shapers import make_shaper
from flexaxis_planner.filters.stream import filter_taps
from planner_harness import planner_nodes

DT = 1e-3
BASE = {"joints": ["x"], "frequency_hz": 9.8, "damping_ratio": 0.0132, "law": "zvd", "initial_position": [0.2],
        "input": "stream_forward_command", "pacing": "lockstep"}


@pytest.fixture
def planner(ros_context):
    yield from planner_nodes(ros_context, BASE)


def events(statuses, name: str) -> list:
    return [r for r in statuses if r.values.get("event") == name]


def test_a_stream_goes_out_as_the_offline_stream_and_its_segment_as_one_move(planner):
    node, sent, statuses = planner()
    commands = {k: min(0.2 + 0.5 * k * DT, 0.4) for k in range(0, 1200, 5)}  # 200 Hz ramp, then 0.4 held
    first = node.tick
    for k in range(1800):
        if k in commands:
            node._on_stream_command(Float64MultiArray(data=[commands[k]]))
        node._emit(1)
    out = np.array([decode_setpoint(data).position[0] for data in sent])
    stream = CommandStream(Envelope.of(["x"], [0.0], [1.0], [2.0], [4.0]), DT,
                           [filter_taps(make_shaper("zvd", 9.8, 0.0132), DT)], [0.2])
    expected = []
    for k in range(1800):
        if k in commands:
            stream.command([commands[k]])
        expected.append(stream.step()[0, 0])
    np.testing.assert_allclose(out[-1800:], expected, rtol=0, atol=1e-12)  # same operations, same order
    (started,) = events(statuses, "move_started")
    move = move_start_from_report(started)
    assert move is not None and move.targets[0] == pytest.approx(0.4, abs=1e-12)
    # the command of tick 0 is where the stream rests: the output leaves rest on the tick of the next one
    assert move.start_ns == node.servo_clock.stamp_ns(first + 5)
    (finished,) = events(statuses, "move_finished")
    assert finished.values["finished_move_id"] == str(move.move_id)


def test_goals_are_refused_while_the_input_is_a_stream_and_input_changes_only_at_rest(planner):
    from rclpy.parameter import Parameter

    node, _, statuses = planner()
    node._handle_goal(serialize_message(JointTrajectory(joint_names=["x"], points=[JointTrajectoryPoint(positions=[0.5])])))
    (rejected,) = events(statuses, "goal_rejected")
    assert "goals are refused while the planner takes a command stream" in rejected.values["reason"]
    node._on_stream_command(Float64MultiArray(data=[0.6]))
    node._emit(5)
    assert node.stream is not None and node.stream.moving
    result = node.set_parameters([Parameter("input", value="goals")])[0]
    assert not result.successful and "input can change only at rest" in result.reason
    for _ in range(3000):  # the stream settles on its command
        node._emit(1)
        if not node.stream.moving:
            break
    assert not node.stream.moving
    assert node.set_parameters([Parameter("input", value="goals")])[0].successful
    node._on_timer()  # the next tick switches
    assert node.stream is None and np.asarray(node.streamer.goal)[0] == pytest.approx(0.6, abs=1e-12)


def test_bad_commands_are_counted_in_the_heartbeat(planner):
    node, _, statuses = planner()
    for data in ([float("nan")], [0.3, 0.3], [2.0], [0.3]):
        node._on_stream_command(Float64MultiArray(data=data))
    node._heartbeat()
    beat = events(statuses, "heartbeat")[-1].values
    assert (beat["stream_refused_not_finite"], beat["stream_refused_malformed"], beat["stream_refused_out_of_stroke"],
            beat["stream_received"], beat["input"]) == ("1", "1", "1", "4", "stream_forward_command")
