"""The axis node's ros2_control side (parameter ``input``): it stands in for a controller and its drive.

- ``forward_command``: ``std_msgs/Float64MultiArray`` on ``<command_controller>/commands``; one plant
  step per command (:class:`~flexaxis_sim.plant.controller_inputs.ForwardCommandInput`), answered on
  ``joint_states``. The drive counts its cycles: answer k is stamped t_0 + k·dt with
  t_0 = min_k (arrival_k − k·dt) on the node's clock (the least-delayed arrival so far; counting starts
  again when the arrivals fall behind the count by more than ``RESYNC_S``), so the stamps keep the
  commands' spacing whatever the transport's jitter and bursts.
- ``joint_trajectory``: ``trajectory_msgs/JointTrajectory`` on ``<trajectory_controller>/joint_trajectory``;
  a servo-rate timer samples JTC's interpolation (:class:`~flexaxis_sim.plant.controller_inputs.TrajectoryInput`)
  at t_k = k·dt on the node's clock, steps the plant and answers on ``joint_states`` stamped t_k. Late
  timer calls catch up on the ticks that are due.

Every command goes through the node's drive guard (:mod:`~flexaxis_sim.nodes.drive_guard`), each trajectory's
points too before it is taken; a refusal is counted by its reason and the axis stops under control, then holds
until a command starts where it holds. While more than one publisher is on the input's topic, every message is
refused (``refused_second_publisher``). The axis goes on. Two counts decide, the larger wins: the graph's
publishers of the topic (every ``PUBLISHERS_CHECK_S``) and, at each message, the publishers the input's
subscription has matched. DDS delivers a sample only from a matched writer, so a second publisher's first message
is refused even before the next graph count sees it.
"""

from __future__ import annotations

from typing import Any

from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory

from flexaxis_msgs_py import qos
from flexaxis_msgs_py.cdr import encode_joint_state
from flexaxis_msgs_py.runtime.backlog import BatchedSubscription
from flexaxis_msgs_py.runtime.publish import GuardedPublisher
from flexaxis_msgs_py.stamps import NS_PER_S, to_ns
from flexaxis_sim.nodes.drive_guard import REFUSED_DISCONTINUOUS, REFUSED_MALFORMED, REFUSED_SECOND_PUBLISHER, GuardMode, trajectory_refusal
from flexaxis_sim.plant.controller_inputs import ForwardCommandInput, TrajectoryInput, trajectory_from_fields

INPUTS = ("flexaxis", "forward_command", "joint_trajectory")
JOINT_STATES = "joint_states"
"""joint_state_broadcaster's topic (relative: a namespace applies)."""
RESYNC_S = 0.5
"""forward_command: arrivals this far behind the cycle count (the commands stopped) start the count again."""
MAX_CATCH_UP_TICKS = 5000
"""A timer call later than this many ticks restarts the grid instead of stepping through the backlog."""
PUBLISHERS_CHECK_S = 0.1
"""How often the publishers of the input's topic are counted (a second one: every message refused)."""


class TrajectoryTiming:
    """What the joint_trajectory input's timer did late (its status): ticks caught up in a later call (each
    computed on its own stamp, so the commands and the plant are those of the grid, only their answers late),
    the worst lateness, grid restarts (more than ``MAX_CATCH_UP_TICKS`` behind: those ticks are not stepped), and
    trajectories that arrived after the tick of their start had been commanded (their first ticks held the state
    before, as JTC holds it until a trajectory comes)."""

    def __init__(self) -> None:
        self.late_ticks = 0
        self.max_late_ns = 0
        self.grid_restarts = 0
        self.trajectories = 0
        self.trajectories_late = 0
        self.max_trajectory_late_ns = 0
        self.last_start_late_ns = 0

    def ticked(self, behind: int, late_ns: int) -> None:
        """A timer call ``behind`` ticks after the next tick's period began, ``late_ns`` after its stamp."""
        self.late_ticks += max(0, behind)
        self.max_late_ns = max(self.max_late_ns, late_ns)

    def arrived(self, start_ns: int, commanded_ns: int) -> None:
        """A trajectory starting at ``start_ns`` arrived once the tick of ``commanded_ns`` had been commanded: the
        ticks from its start to that one held the state before (``last_start_late_ns``, 0 when none did)."""
        late_ns = commanded_ns - start_ns
        self.trajectories += 1
        self.last_start_late_ns = late_ns + 1 if late_ns >= 0 else 0  # the held ticks are < start + this
        if late_ns >= 0:
            self.trajectories_late += 1
            self.max_trajectory_late_ns = max(self.max_trajectory_late_ns, late_ns)

    def values(self) -> dict[str, int | float]:
        return {"trajectory_late_ticks": self.late_ticks, "trajectory_max_late_ms": self.max_late_ns * 1e-6,
                "trajectory_grid_restarts": self.grid_restarts, "trajectories": self.trajectories,
                "trajectories_late": self.trajectories_late,
                "trajectory_max_start_late_ms": self.max_trajectory_late_ns * 1e-6,
                "trajectory_last_start_late_ns": self.last_start_late_ns}


class ControllerInput:
    """Subscriptions, timer and ``joint_states`` publisher of one ros2_control input of ``node``."""

    def __init__(self, node: Node, kind: str, config: dict[str, Any]) -> None:
        self.node = node
        self.joints = node.joints
        self.period_ns = round(NS_PER_S / config["servo_rate_hz"])
        self.state_pub = GuardedPublisher(node.create_publisher(JointState, JOINT_STATES, qos.servo_qos(config["pacing"])), "joint_states")
        if kind == "forward_command":
            self.forward = ForwardCommandInput(self.joints, self.period_ns / NS_PER_S)
            self._origin_ns: int | None = None
            self._count = 0
            self.topic = f"{config['command_controller']}/commands"
            command_qos = qos.servo_qos(config["pacing"])
            self.command_sub = BatchedSubscription(
                node, Float64MultiArray, self.topic, self._on_command, command_qos, qos.backlog_limit(command_qos),
                on_error=lambda exc: node.refuse(REFUSED_MALFORMED, f"command failed: {type(exc).__name__}: {exc}"), raw=False)
            self.input_sub = self.command_sub.subscription
        else:
            self.trajectory = TrajectoryInput(node.motor)
            self._next_tick: int | None = None
            self.timing = TrajectoryTiming()
            self.topic = f"{config['trajectory_controller']}/joint_trajectory"
            self.input_sub = node.create_subscription(JointTrajectory, self.topic, self._on_trajectory, qos.GOAL_QOS)
            node.create_timer(self.period_ns / NS_PER_S, self._on_timer)
        self.publishers = 0
        node.create_timer(PUBLISHERS_CHECK_S, self._count_publishers)

    def values(self) -> dict[str, int | float]:
        """The input's counts for the axis's status (the trajectory input's timing)."""
        timing = getattr(self, "timing", None)
        return {} if timing is None else timing.values()

    def _now(self) -> int:
        return self.node.get_clock().now().nanoseconds

    def _answer(self, stamp_ns: int) -> None:
        self.state_pub.publish(encode_joint_state(stamp_ns, self.joints, self.node.motor))

    def _count_publishers(self) -> None:
        self.publishers = self.node.count_publishers(self.topic)

    def _second_publisher(self) -> bool:
        """True (and the message refused) while more than one publisher is on the input's topic (module docstring)."""
        publishers = max(self.publishers, self.input_sub.get_publisher_count())
        if publishers <= 1:
            return False
        self.node.refuse(REFUSED_SECOND_PUBLISHER, f"{publishers} publishers on {self.topic}: a second setpoint "
                                                   "publisher; every message refused until one remains")
        return True

    def _on_command(self, msg: Float64MultiArray) -> None:
        self.node._last_arrival_ns = self._now()
        if not self._second_publisher():
            try:
                p, v, a = self.forward.command(msg.data)
            except ValueError as exc:
                self.node.refuse(REFUSED_MALFORMED, f"command rejected: {exc}")
            else:
                self.node.command(p, v, a)
        if self.node.guard.mode is not GuardMode.FOLLOWING:  # the next command's differences from where the axis is
            self.forward.reset(self.node.guard.position)
        now = self._now()
        if self._origin_ns is None or now - (self._origin_ns + self._count * self.period_ns) > RESYNC_S * NS_PER_S:
            self._origin_ns, self._count = now, 0
        self._origin_ns = min(self._origin_ns, now - self._count * self.period_ns)
        self._answer(self._origin_ns + self._count * self.period_ns)
        self._count += 1

    def _on_trajectory(self, msg: JointTrajectory) -> None:
        start = to_ns(msg.header.stamp) or self._now()
        try:
            trajectory = trajectory_from_fields(
                self.joints, msg.joint_names,
                [pt.time_from_start.sec + pt.time_from_start.nanosec * 1e-9 for pt in msg.points],
                [pt.positions for pt in msg.points], [pt.velocities for pt in msg.points],
                [pt.accelerations for pt in msg.points], start)
        except ValueError as exc:
            self.node.refuse(REFUSED_MALFORMED, f"trajectory rejected: {exc}")
            return
        if self._second_publisher():
            return
        pts = trajectory.points
        refused = trajectory_refusal(self.node.bounds, pts.times, pts.positions, pts.velocities, pts.accelerations)
        if refused is not None:
            self.node.refuse(refused.key, f"trajectory rejected: {refused.reason}")
            return
        if self.node.guard.mode is GuardMode.STOPPING:
            self.node.refuse(REFUSED_DISCONTINUOUS,
                             "trajectory rejected: the axis is stopping; send it again once the axis holds")
            return
        if self._next_tick is not None:
            self.timing.arrived(trajectory.start_ns, (self._next_tick - 1) * self.period_ns)
        self.trajectory.receive(trajectory)

    def _on_timer(self) -> None:
        now = self._now()
        due = now // self.period_ns
        if self._next_tick is not None and due - self._next_tick > MAX_CATCH_UP_TICKS:
            self.timing.grid_restarts += 1
        if self._next_tick is None or due - self._next_tick > MAX_CATCH_UP_TICKS:
            self._next_tick = due
        self.timing.ticked(due - self._next_tick, now - self._next_tick * self.period_ns)
        while self._next_tick <= due:
            stamp = self._next_tick * self.period_ns
            mode = self.node.guard.mode
            refused = False
            if mode is GuardMode.FOLLOWING or mode is GuardMode.HOLDING and self.trajectory.has_new(stamp):
                p, v, a = self.trajectory.sample(stamp)
                refused = not self.node.command(p, v, a)
            else:
                self.node.idle_tick()
            now_mode = self.node.guard.mode
            if refused or now_mode is GuardMode.STOPPING or now_mode is GuardMode.HOLDING and mode is not GuardMode.HOLDING:
                self.trajectory.hold(self.node.guard.position)  # a refused trajectory is dropped: JTC holds
            self._answer(stamp)
            self._next_tick += 1
