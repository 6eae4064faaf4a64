"""What the simulated axis takes when it stands in for a ros2_control controller (pure, no ROS).

- :class:`ForwardCommandInput` (forward_command_controller): positions only, one command per cycle;
  the drive's feedforward velocity and acceleration are backward differences of the commands,
  v_k = (p_k − p_{k−1})/dt, a_k = (v_k − v_{k−1})/dt.
- :class:`TrajectoryInput` (joint_trajectory_controller): trajectories of points, each starting at its
  ``header.stamp`` (0: on arrival) and replacing the previous one from then on; between points the
  command is JTC's segment interpolation (:func:`~flexaxis_planner.outputs.jtc.jtc_interpolate`,
  quintic with p, v, a, cubic with p, v, linear with p); after the last point it holds.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from flexaxis_msgs_py.checks import finite_vector
from flexaxis_planner.outputs.jtc import TrajectoryPoints, jtc_interpolate

NS = 1e-9


class ForwardCommandInput:
    """Positions per cycle in, (p, v, a) per cycle out."""

    def __init__(self, joints: Sequence[str], dt: float) -> None:
        self.count = len(joints)
        self.dt = float(dt)
        self._last: tuple[np.ndarray, np.ndarray] | None = None

    def command(self, data: Sequence[float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """ValueError unless ``data`` holds one finite value per joint."""
        p = finite_vector("commands.data", data, self.count)
        if self._last is None:
            v = a = np.zeros(self.count)
        else:
            p_prev, v_prev = self._last
            v = (p - p_prev) / self.dt
            a = (v - v_prev) / self.dt
        self._last = (p, v)
        return p, v, a

    def reset(self, position: Sequence[float]) -> None:
        """The drive holds at rest at ``position``: the next command's differences start from there."""
        self._last = (np.array(position, dtype=float), np.zeros(self.count))


@dataclass(frozen=True)
class Trajectory:
    """One received trajectory: its start (ns), points (joint order of the axis) and interpolation."""

    start_ns: int
    points: TrajectoryPoints
    interpolation: str


def trajectory_from_fields(joints: Sequence[str], names: Sequence[str], times_s: Sequence[float],
                           positions: Sequence[Sequence[float]], velocities: Sequence[Sequence[float]],
                           accelerations: Sequence[Sequence[float]], start_ns: int) -> Trajectory:
    """A trajectory from a JointTrajectory's fields, joints matched by name; ValueError names the field."""
    names = list(names)
    missing = [j for j in joints if j not in names]
    if missing:
        raise ValueError(f"joint_names {names} lack joint(s) {missing}")
    order = [names.index(j) for j in joints]
    if not len(times_s):
        raise ValueError("points must not be empty")
    p = np.array([finite_vector(f"points[{k}].positions", x, len(names)) for k, x in enumerate(positions)])
    kind = "linear"
    v = a = np.zeros_like(p)
    if all(len(x) for x in velocities):
        v = np.array([finite_vector(f"points[{k}].velocities", x, len(names)) for k, x in enumerate(velocities)])
        kind = "cubic"
        if all(len(x) for x in accelerations):
            a = np.array([finite_vector(f"points[{k}].accelerations", x, len(names)) for k, x in enumerate(accelerations)])
            kind = "quintic"
    points = TrajectoryPoints(np.asarray(times_s, dtype=float), p[:, order], v[:, order], a[:, order])
    return Trajectory(int(start_ns), points, kind)


class TrajectoryInput:
    """Trajectories in, (p, v, a) at any servo tick out; holds ``initial`` until the first one starts."""

    def __init__(self, initial: Sequence[float]) -> None:
        self.held = (np.asarray(initial, dtype=float), np.zeros(len(initial)), np.zeros(len(initial)))
        self._active: Trajectory | None = None
        self._before: tuple[float, np.ndarray, np.ndarray, np.ndarray] | None = None
        self._queued: list[Trajectory] = []

    def receive(self, trajectory: Trajectory) -> None:
        """A new trajectory replaces the active one from its start (a later one replaces it in turn)."""
        self._queued = [q for q in self._queued if q.start_ns < trajectory.start_ns] + [trajectory]

    def has_new(self, t_ns: int) -> bool:
        """True when a received trajectory starts at or before ``t_ns`` and is not yet active."""
        return bool(self._queued) and self._queued[0].start_ns <= t_ns

    def hold(self, position: Sequence[float]) -> None:
        """Drop every trajectory and hold at rest at ``position`` (the drive stopped; a new one starts from there)."""
        self.held = (np.array(position, dtype=float), np.zeros(len(position)), np.zeros(len(position)))
        self._active, self._before, self._queued = None, None, []

    def sample(self, t_ns: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The command at ``t_ns`` (ticks in increasing time)."""
        while self._queued and self._queued[0].start_ns <= t_ns:
            new = self._queued.pop(0)
            rel = (t_ns - new.start_ns) * NS
            self._before = (min(rel, 0.0) - 1e-9, *self.held) if new.points.times[0] > 0.0 else None
            self._active = new
        if self._active is not None:
            rel = np.array([(t_ns - self._active.start_ns) * NS])
            p, v, a = jtc_interpolate(self._active.points, rel, interpolation=self._active.interpolation,
                                      before=self._before)
            self.held = (p[0], v[0], a[0])
        return self.held
