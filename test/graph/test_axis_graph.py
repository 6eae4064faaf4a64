"""The axis node over real DDS: one answer per setpoint, gaps bridged, duplicates answered, bad input refused."""

from __future__ import annotations

import numpy as np
import pytest
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from flexaxis_msgs_py import qos, topics
from flexaxis_msgs_py.cdr import decode_joint_state, encode_setpoint
from flexaxis_sim.plant import TwoMassAxis

pytestmark = pytest.mark.graph
PERIOD_NS = 1_000_000


def test_axis_steps_once_per_setpoint_bridges_gaps_and_reports_them(start_graph):
    _, client = start_graph({"axis": {"publish_load": False}}, nodes=("axis",))
    answers = []
    client.node.create_subscription(JointState, topics.JOINT_STATES, lambda d: answers.append(decode_joint_state(d)), qos.ENCODER_QOS, raw=True)
    pub = client.node.create_publisher(JointTrajectory, topics.SETPOINT, qos.SETPOINT_QOS)
    assert client.spin_until(lambda: pub.get_subscription_count() > 0, 10.0)
    client.spin_until(lambda: False, 0.3)
    assert answers == [], "before the first setpoint the axis holds still and says nothing"

    reference = 0.5 * 4.0 * (np.arange(200) * 1e-3) ** 2  # from rest at max_acceleration (a ramp from rest would
    # be a velocity step, refused by the drive guard)
    ticks = [k for k in range(200) if k not in (50, 51, 52)] + [199]  # three lost, one repeated
    for k in ticks:
        pub.publish(encode_setpoint(10**9 + k * PERIOD_NS, ["x"], [reference[k]], [0.0], [0.0]))
    assert client.spin_until(lambda: len(answers) == len(ticks), 10.0)

    assert [a.stamp_ns for a in answers] == [10**9 + k * PERIOD_NS for k in ticks], "answers carry the setpoint stamps"
    assert answers[-1].position[0] == answers[-2].position[0], "a duplicate is answered with the last sample"
    held = reference.copy()
    held[50:53] = np.interp([50, 51, 52], [49, 53], reference[[49, 53]])  # lost cycles: the line to the next one
    expected = TwoMassAxis().stepper(1e-3)
    offline = [expected.step(float(x), 0.0, 0.0).motor_position for x in held]
    online = [a.position[0] for a in answers[:-1]]
    np.testing.assert_allclose(online, [offline[k] for k in ticks[:-1]], rtol=0, atol=1e-7)  # encoder quantisation

    def counted():
        values = client.axis_statuses[-1].values if client.axis_statuses else {}
        return values.get("lost") == "3" and values.get("duplicates") == "1"

    assert client.spin_until(counted, 5.0)


def test_axis_refuses_bad_setpoints_and_parameters_and_keeps_running(start_graph):
    _, client = start_graph(nodes=("axis",))
    answers = []
    client.node.create_subscription(JointState, topics.JOINT_STATES, lambda d: answers.append(d), qos.ENCODER_QOS, raw=True)
    pub = client.node.create_publisher(JointTrajectory, topics.SETPOINT, qos.SETPOINT_QOS)
    assert client.spin_until(lambda: pub.get_subscription_count() > 0, 10.0)
    pub.publish(encode_setpoint(10**9, ["x"], [float("nan")], [0.0], [0.0]))
    pub.publish(encode_setpoint(10**9, ["q"], [0.1], [0.0], [0.0]))
    pub.publish(b"\x00\x01\x00\x00garbage")
    assert client.spin_until(
        lambda: client.axis_statuses and client.axis_statuses[-1].values.get("rejected") == "3", 5.0
    )
    assert "CDR" in client.axis_statuses[-1].values["last_rejection"]  # the reason of the last one, the garbage
    for name, value, reason in (
        ("stiffness_scale", [-1.0], "stiffness_scale must be in"),
        ("model", "rigid", "model must be one of"),
        ("damping_ratio", [1.5], "damping_ratio must be in"),
    ):
        ((ok, text),) = client.set_parameters("axis", {name: value})
        assert not ok and reason in text, (name, text)
    pub.publish(encode_setpoint(2 * 10**9, ["x"], [0.1], [0.0], [0.0]))
    assert client.spin_until(lambda: len(answers) == 1, 5.0), "the axis still answers good setpoints"


def test_axis_rings_as_its_mode_table_says_and_refuses_a_bad_one_by_name(start_graph):
    table = {"mode_table.x.position": [0.0, 0.5, 1.0], "mode_table.x.frequency_hz": [11.0, 9.8, 8.5]}
    _, client = start_graph({"axis": {**table, "frequency_hz": 9.8}}, nodes=("axis",))  # a number, as the planner's
    for name, value, reason in (
        ("mode_table.x.position", [0.0, 1.0, 0.5], "mode_table.x.position must be strictly increasing"),
        ("mode_table.x.frequency_hz", [11.0, 0.0, 8.5], "mode_table.x.frequency_hz"),
        ("mode_table.x.frequency_hz", [11.0, 9.8], "mode_table.x.frequency_hz must hold 1 or 3 values"),
        ("stiffness_variation", 0.3, "stiffness_variation and mode_table.x.* both describe"),
    ):
        ((ok, text),) = client.set_parameters("axis", {name: value})
        assert not ok and reason in text, (name, text)
    ((ok, text),) = client.set_parameters("axis", {"mode_table.x.frequency_hz": [10.5, 9.8, 9.0]})
    assert ok, text
    ((ok, text),) = client.set_parameters("axis", {"frequency_hz": [10.0]})  # one per joint, or one for all
    assert ok, text
    ((ok, text),) = client.set_parameters("axis", {"frequency_hz": "fast"})
    assert not ok and "frequency_hz must be a number or a list of numbers" in text, text
