"""Typed converters between the flexaxis messages and numpy arrays or dataclasses.

Every parser validates what it reads and raises :class:`ContractError` (a
``ValueError``) naming the field at fault.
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
from flexaxis_msgs_py.stamps import from_ns, to_ns


@dataclass(frozen=True)
class Goal:
    """Target positions (m) of named joints."""

    joint_names: tuple[str, ...]
    positions: np.ndarray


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


def goal_from_msg(msg: JointTrajectory, expected_joints: Sequence[str] | None = None) -> Goal:
    """Parse a goal: the last point's positions are the targets of ``msg.joint_names``."""
    names = joint_names("joint_names", msg.joint_names, expected_joints)
    if not msg.points:
        raise ContractError("points is empty: a goal needs at least one point holding the targets")
    last = len(msg.points) - 1
    positions = finite_vector(f"points[{last}].positions", msg.points[last].positions, len(names))
    return Goal(names, positions)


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
