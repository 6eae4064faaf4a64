"""The planner's outputs besides its own setpoint stream: what ros2_control controllers take.

- ``flexaxis``: ``flexaxis/setpoint``, one single-point JointTrajectory per servo tick (the node itself);
- ``forward_command``: ``std_msgs/Float64MultiArray`` on ``<command_controller>/commands``, one per
  servo tick, the setpoint positions in the order of ``joints`` (forward_command_controller's contract);
- ``joint_trajectory``: the whole move as one ``trajectory_msgs/JointTrajectory`` on
  ``<trajectory_controller>/joint_trajectory`` (joint_trajectory_controller's contract), points at
  ``trajectory_rate_hz`` with p, v, a and exact ``time_from_start``
  (:func:`~flexaxis_planner.outputs.jtc.trajectory_points`), ``header.stamp`` the move's first tick.
  A preempting goal sends the remainder from the tick it takes effect, stamped with that tick: JTC
  replaces the old trajectory from the new one's start. In realtime pacing a move from rest is sent ahead of its
  first tick (the node's ``JTC_LEAD_TICKS``); one that then does not begin is replaced by a hold (:meth:`hold`). Every point is checked against the envelope
  (the stroke and the limits) first: a trajectory with a point outside it is not sent.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from builtin_interfaces.msg import Duration
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from flexaxis_msgs_py import qos
from flexaxis_msgs_py.runtime.publish import GuardedPublisher
from flexaxis_msgs_py.stamps import NS_PER_S, from_ns
from flexaxis_planner.envelope import Envelope
from flexaxis_planner.laws import Motion
from flexaxis_planner.outputs.jtc import TrajectoryPoints, trajectory_points
from flexaxis_planner.outputs.names import check_outputs


def trajectory_msg(points: TrajectoryPoints, joints: Sequence[str], stamp_ns: int) -> JointTrajectory:
    """One JointTrajectory of ``points``, stamped ``stamp_ns`` (the time of its first point)."""
    msg = JointTrajectory()
    msg.header.stamp = from_ns(stamp_ns)
    msg.joint_names = list(joints)
    for k, t in enumerate(points.times):
        ns = round(float(t) * NS_PER_S)
        msg.points.append(JointTrajectoryPoint(
            positions=points.positions[k].tolist(), velocities=points.velocities[k].tolist(),
            accelerations=points.accelerations[k].tolist(),
            time_from_start=Duration(sec=ns // NS_PER_S, nanosec=ns % NS_PER_S)))
    return msg


class ControllerOutputs:
    """The ros2_control publishers the ``outputs`` parameter asks for."""

    def __init__(self, node: Node, config: dict, pacing: str) -> None:
        names = check_outputs(config["outputs"])
        self.joints = tuple(config["joints"])
        self.rate_hz = float(config["trajectory_rate_hz"])
        self.commands = self.trajectory = None
        if "forward_command" in names:
            topic = f"{config['command_controller']}/commands"
            self.commands = GuardedPublisher(node.create_publisher(Float64MultiArray, topic, qos.servo_qos(pacing)), "commands")
        if "joint_trajectory" in names:
            topic = f"{config['trajectory_controller']}/joint_trajectory"
            self.trajectory = GuardedPublisher(node.create_publisher(JointTrajectory, topic, qos.GOAL_QOS), "trajectory")

    @property
    def publishers(self) -> list[GuardedPublisher]:
        return [p for p in (self.commands, self.trajectory) if p is not None]

    def tick(self, position: np.ndarray) -> None:
        """One servo tick: the commanded positions to the forward_command controller."""
        if self.commands is not None:
            self.commands.publish(Float64MultiArray(data=[float(x) for x in position]))

    def hold(self, position: np.ndarray, stamp_ns: int) -> None:
        """The trajectory controller holds ``position`` from ``stamp_ns`` (one point at rest at 0 s): it replaces a
        trajectory sent ahead for a move that did not begin."""
        if self.trajectory is None:
            return
        zeros = np.zeros((1, len(self.joints)))
        points = TrajectoryPoints(np.array([0.0]), np.asarray(position, dtype=float).reshape(1, -1), zeros, zeros)
        self.trajectory.publish(trajectory_msg(points, self.joints, stamp_ns))

    def move(self, motion: Motion, from_s: float, stamp_ns: int, envelope: Envelope | None = None) -> str | None:
        """A move (or the remainder of a preempted one from ``from_s``) that starts at ``stamp_ns``.

        Returns why it was not sent (a point outside ``envelope``), or None.
        """
        if self.trajectory is None or not motion.duration_s > from_s:
            return None
        points = trajectory_points(motion, self.rate_hz, from_s)
        if envelope is not None:
            stacked = np.stack([points.positions, points.velocities, points.accelerations], axis=1)
            reason = envelope.violation(stacked, None)
            if reason is not None:
                return f"the joint_trajectory of the move was not sent: {reason}"
        self.trajectory.publish(trajectory_msg(points, self.joints, stamp_ns))
        return None
