"""The axis's controller inputs refuse a second publisher's first message, before the graph count sees it.

The graph's count of the topic's publishers is polled every ``PUBLISHERS_CHECK_S``; a second publisher's message
that comes before the next poll used to be taken (the drive-guard graph test saw the axis move 2.04 mm towards a
second trajectory publisher once in a fresh-clone run). Here the node is never spun, so the poll never runs: only
the subscription's matched publishers, counted at the message, can refuse it. The matching is real DDS.
"""

from __future__ import annotations

import pytest
from dds_matching import wait_publishers
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from flexaxis_sim.nodes.drive_guard import REFUSED_SECOND_PUBLISHER

def trajectory_to(position: float) -> JointTrajectory:
    msg = JointTrajectory(joint_names=["x"])
    point = JointTrajectoryPoint(positions=[position])
    point.time_from_start.nanosec = 500_000_000
    msg.points = [point]
    return msg


@pytest.mark.parametrize("axis_input", ["forward_command", "joint_trajectory"])
def test_the_first_message_of_a_second_publisher_is_refused(ros_context, axis_input):
    import rclpy

    from flexaxis_sim.nodes.axis_node import AxisNode

    axis = AxisNode(context=ros_context, parameter_overrides=[Parameter("input", value=axis_input)])
    other = rclpy.create_node("second_upstream", context=ros_context)
    try:
        controller = axis.controller_input
        kind = Float64MultiArray if axis_input == "forward_command" else JointTrajectory
        (subscription,) = [s for s in axis.subscriptions if s.topic_name == f"/{controller.topic}"]
        first = other.create_publisher(kind, controller.topic, 10)
        wait_publishers(subscription, 1)
        assert controller.publishers == 0  # the graph poll never ran
        second = other.create_publisher(kind, controller.topic, 10)
        wait_publishers(subscription, 2)
        if axis_input == "forward_command":
            controller._on_command(Float64MultiArray(data=[0.0005]))
        else:
            controller._on_trajectory(trajectory_to(0.02))
            for _ in range(100):
                controller._on_timer()
        assert axis.guard.counts[REFUSED_SECOND_PUBLISHER] == 1
        assert abs(axis.motor[0]) < 1e-12  # before: the axis followed it (2.04 mm in the graph test)
        other.destroy_publisher(second)
        other.destroy_publisher(first)
    finally:
        other.destroy_node()
        axis.destroy_node()
