"""Typed converters between the flexaxis messages and numpy arrays or dataclasses.

Every parser validates what it reads and raises :class:`ContractError` (a
``ValueError``) naming the field at fault.

A goal (``flexaxis/goal``, a ``JointTrajectory``) is one of two things (:func:`goal_from_msg`), never
silently flattened:

- a **point goal** (:class:`Goal`): one point, or every point at ``time_from_start`` 0; the last point's
  positions are the targets of the joints named (the others keep theirs);
- a **timed path** (:class:`PathGoal`): two or more points whose ``time_from_start`` strictly increases
  (the first at 0 s or later), naming every joint; each point carries positions, and velocities (and
  accelerations) at every point or at none, as joint_trajectory_controller takes them.

Any other multi-point goal is refused with the rule. Sizes are bounded before any work:
at most :data:`MAX_PATH_POINTS` points, times within [0, :data:`MAX_PATH_DURATION_S`] s.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from flexaxis_msgs_py.checks import ContractError, finite_vector, joint_names
from flexaxis_msgs_py.path_bounds import MAX_PATH_DURATION_S, MAX_PATH_POINTS, PATH_RULE
from flexaxis_msgs_py.stamps import from_ns, to_ns


@dataclass(frozen=True)
class Goal:
    """Target positions (m) of named joints."""

    joint_names: tuple[str, ...]
    positions: np.ndarray


@dataclass(frozen=True)
class PathGoal:
    """A timed path of named joints: ``times_s`` (n,) strictly increasing, ``positions`` (n, J) m, and
    ``velocities`` / ``accelerations`` (n, J) or None when the points carry none (JTC's interpolation
    follows from what they carry: linear, cubic, quintic)."""

    joint_names: tuple[str, ...]
    times_s: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray | None = None
    accelerations: np.ndarray | None = None


@dataclass(frozen=True)
class Setpoint:
    """One servo-tick sample of the reference: stamp, and position/velocity/acceleration per joint (SI)."""

    stamp_ns: int
    joint_names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


@dataclass(frozen=True)
class EncoderSample:
    """One encoder reading per joint (m), stamped with the setpoint it answers."""

    stamp_ns: int
    joint_names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray | None = None


LEVELS: dict[str, bytes] = {
    "ok": DiagnosticStatus.OK,
    "warn": DiagnosticStatus.WARN,
    "error": DiagnosticStatus.ERROR,
    "stale": DiagnosticStatus.STALE,
}


@dataclass(frozen=True)
class Report:
    """A diagnostic status: a move report, a planner status, or an axis status."""

    name: str
    message: str = ""
    level: str = "ok"
    hardware_id: str = ""
    values: Mapping[str, str | float | int | bool] = field(default_factory=dict)

    def number(self, key: str) -> float:
        """A value as a float (``nan`` for 'nan'); KeyError names the key if absent."""
        return float(self.values[key])


def goal_to_msg(goal: Goal, stamp_ns: int = 0) -> JointTrajectory:
    msg = JointTrajectory()
    msg.header.stamp = from_ns(stamp_ns)
    msg.joint_names = list(goal.joint_names)
    msg.points = [JointTrajectoryPoint(positions=[float(p) for p in goal.positions])]
    return msg


def path_to_msg(path: PathGoal, stamp_ns: int = 0) -> JointTrajectory:
    """A timed path as the goal message (``time_from_start`` to the nanosecond)."""
    msg = JointTrajectory()
    msg.header.stamp = from_ns(stamp_ns)
    msg.joint_names = list(path.joint_names)
    for i, t in enumerate(path.times_s):
        point = JointTrajectoryPoint(positions=[float(p) for p in path.positions[i]])
        if path.velocities is not None:
            point.velocities = [float(v) for v in path.velocities[i]]
        if path.accelerations is not None:
            point.accelerations = [float(a) for a in path.accelerations[i]]
        ns = round(float(t) * 1e9)
        point.time_from_start.sec, point.time_from_start.nanosec = divmod(ns, 1_000_000_000)
        msg.points.append(point)
    return msg


def goal_from_msg(msg: JointTrajectory, expected_joints: Sequence[str] | None = None) -> Goal | PathGoal:
    """Parse a goal: a point goal or a timed path (module docs); ContractError names the field and its range."""
    names = joint_names("joint_names", msg.joint_names, expected_joints)
    count = len(msg.points)
    if not count:
        raise ContractError("points is empty: a goal needs at least one point holding the targets")
    if count > MAX_PATH_POINTS:
        raise ContractError(f"points has {count} entries, at most {MAX_PATH_POINTS} allowed")
    times = [_time_from_start(i, point) for i, point in enumerate(msg.points)]
    last = count - 1
    if count == 1 or not any(times):
        positions = finite_vector(f"points[{last}].positions", msg.points[last].positions, len(names))
        return Goal(names, positions)
    for i in range(1, count):
        if times[i] <= times[i - 1]:
            raise ContractError(f"{PATH_RULE}: points[{i}].time_from_start is {times[i]:g} s after "
                                f"{times[i - 1]:g} s at points[{i - 1}]")
    if expected_joints is not None and len(names) != len(expected_joints):
        missing = [j for j in expected_joints if j not in names]
        raise ContractError(f"joint_names of a timed path must name every joint: {missing} missing")
    positions = _point_field(msg.points, "positions", len(names), required=True)
    velocities = _point_field(msg.points, "velocities", len(names))
    accelerations = _point_field(msg.points, "accelerations", len(names))
    assert positions is not None
    return PathGoal(names, np.array(times), positions, velocities, accelerations)


def _time_from_start(index: int, point: JointTrajectoryPoint) -> float:
    """A point's time_from_start in s, within [0, MAX_PATH_DURATION_S]."""
    value = (point.time_from_start.sec * 1_000_000_000 + point.time_from_start.nanosec) / 1e9  # exact for whole ns
    if not 0.0 <= value <= MAX_PATH_DURATION_S:
        raise ContractError(f"points[{index}].time_from_start must be in [0, {MAX_PATH_DURATION_S:g}] s, got {value:g} s")
    return value


def _point_field(points: Sequence[JointTrajectoryPoint], name: str, joints: int,
                 required: bool = False) -> np.ndarray | None:
    """(n, J) values of field ``name`` of every point; None when no point carries it (unless ``required``).

    Every length is checked before any value is converted."""
    lengths = [len(getattr(point, name)) for point in points]
    if not required and not any(lengths):
        return None
    for i, length in enumerate(lengths):
        if length != joints:
            rule = f"{joints} (one per joint name)" if required else f"{joints} (one per joint name) at every point, or none at any"
            raise ContractError(f"points[{i}].{name} has {length} values, expected {rule}")
    values = np.array([getattr(point, name) for point in points], dtype=float).reshape(len(points), joints)
    if not np.all(np.isfinite(values)):
        i, j = (int(k) for k in np.argwhere(~np.isfinite(values))[0])
        raise ContractError(f"points[{i}].{name}[{j}] must be finite, got {values[i, j]}")
    return values


def setpoint_to_msg(sample: Setpoint) -> JointTrajectory:
    msg = JointTrajectory()
    msg.header.stamp = from_ns(sample.stamp_ns)
    msg.joint_names = list(sample.joint_names)
    point = JointTrajectoryPoint()
    point.positions = [float(x) for x in sample.position]
    point.velocities = [float(x) for x in sample.velocity]
    point.accelerations = [float(x) for x in sample.acceleration]
    msg.points = [point]
    return msg


def setpoint_from_msg(msg: JointTrajectory, expected_joints: Sequence[str] | None = None) -> Setpoint:
    """Parse a one-point setpoint; velocities and accelerations default to 0 when absent."""
    names = joint_names("joint_names", msg.joint_names, expected_joints)
    if len(msg.points) != 1:
        raise ContractError(f"points has {len(msg.points)} entries; a setpoint carries exactly one")
    point = msg.points[0]
    n = len(names)
    position = finite_vector("points[0].positions", point.positions, n)
    velocity = finite_vector("points[0].velocities", point.velocities, n) if len(point.velocities) else np.zeros(n)
    acceleration = (
        finite_vector("points[0].accelerations", point.accelerations, n) if len(point.accelerations) else np.zeros(n)
    )
    return Setpoint(to_ns(msg.header.stamp), names, position, velocity, acceleration)


def encoder_to_msg(sample: EncoderSample) -> JointState:
    msg = JointState()
    msg.header.stamp = from_ns(sample.stamp_ns)
    msg.name = list(sample.joint_names)
    msg.position = [float(x) for x in sample.position]
    if sample.velocity is not None:
        msg.velocity = [float(x) for x in sample.velocity]
    return msg


def encoder_from_msg(msg: JointState, expected_joints: Sequence[str] | None = None) -> EncoderSample:
    names = joint_names("name", msg.name, expected_joints)
    position = finite_vector("position", msg.position, len(names))
    velocity = finite_vector("velocity", msg.velocity, len(names)) if len(msg.velocity) else None
    return EncoderSample(to_ns(msg.header.stamp), names, position, velocity)


def _format_value(value: str | float | int | bool) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else repr(value)
    return str(value)


def reports_to_msg(reports: Sequence[Report], stamp_ns: int = 0) -> DiagnosticArray:
    msg = DiagnosticArray()
    msg.header.stamp = from_ns(stamp_ns)
    for report in reports:
        if report.level not in LEVELS:
            raise ContractError(f"level must be one of {sorted(LEVELS)}, got {report.level!r}")
        status = DiagnosticStatus(
            level=LEVELS[report.level],
            name=report.name,
            message=report.message,
            hardware_id=report.hardware_id,
        )
        status.values = [KeyValue(key=k, value=_format_value(v)) for k, v in report.values.items()]
        msg.status.append(status)
    return msg


def reports_from_msg(msg: DiagnosticArray) -> list[Report]:
    by_level = {v: k for k, v in LEVELS.items()}
    reports = []
    for i, status in enumerate(msg.status):
        if status.level not in by_level:
            raise ContractError(f"status[{i}].level must be one of OK/WARN/ERROR/STALE, got {status.level!r}")
        reports.append(
            Report(
                name=status.name,
                message=status.message,
                level=by_level[status.level],
                hardware_id=status.hardware_id,
                values={kv.key: kv.value for kv in status.values},
            )
        )
    return reports
