"""The signals to identify, read from a recording: a JointState field per joint, or one Imu axis.

Times are the messages' header stamps when they increase, else the recorder's log times. Samples whose value is not finite are skipped
and counted. Joints are matched by name, in whatever order each message lists them.
"""

from __future__ import annotations

import math
from array import array
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexaxis_sim.bag.foreign import Recording, decode
from flexaxis_sim.bag.reader import BagError

__all__ = ["JOINT_STATE", "IMU", "FIELDS", "AXES", "Signals", "pick_topic", "read_joint_states", "read_imu",
           "JOINT_TRAJECTORY", "SETPOINT_TYPES", "read_setpoints"]

JOINT_STATE = "sensor_msgs/msg/JointState"
IMU = "sensor_msgs/msg/Imu"
FIELDS = ("position", "velocity", "effort")
AXES = ("x", "y", "z")


@dataclass
class Signals:
    """Per name (a joint, or ``imu_<axis>``): stamps (ns) and values, sorted by stamp, one per stamp."""

    topic: str
    quantity: str  # "position", "velocity", "effort" or "acceleration"
    series: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    messages: int = 0
    skipped: int = 0


def _normalise(name: str) -> str:
    return name if name.startswith("/") else "/" + name


def pick_topic(recording: Recording, topic: str | None, type_name: str, option: str) -> str:
    """The recorded topic to read: ``topic`` (checked), else the first of ``type_name`` in sorted order."""
    if topic is not None:
        for name in (topic, _normalise(topic)):
            if name in recording.topics:
                if recording.topics[name] != type_name:
                    raise ValueError(f"{option} {topic} is a {recording.topics[name]} topic, not {type_name}")
                return name
        raise ValueError(f"{option} {topic}: no such topic in the recording (topics: {sorted(recording.topics) or 'none'})")
    found = sorted(name for name, kind in recording.topics.items() if kind == type_name)
    if not found:
        raise ValueError(f"the recording holds no {type_name} topic (topics: {sorted(recording.topics) or 'none'})")
    return found[0]


def _stamp_ns(header: object) -> int:
    stamp = header.stamp  # type: ignore[attr-defined]
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


class _Collector:
    def __init__(self) -> None:
        self.stamps: dict[str, array] = {}
        self.logs: dict[str, array] = {}
        self.values: dict[str, array] = {}

    def add(self, name: str, stamp_ns: int, log_ns: int, value: float) -> None:
        if name not in self.values:
            self.stamps[name], self.logs[name], self.values[name] = array("q"), array("q"), array("d")
        self.stamps[name].append(stamp_ns)
        self.logs[name].append(log_ns)
        self.values[name].append(value)

    def finish(self, signals: Signals) -> Signals:
        for name in self.values:
            stamps = np.frombuffer(self.stamps[name], dtype=np.int64)
            logs = np.frombuffer(self.logs[name], dtype=np.int64)
            values = np.frombuffer(self.values[name], dtype=float)
            use = stamps if stamps.size > 1 and np.all(stamps > 0) and np.all(np.diff(stamps) > 0) else logs
            order = np.argsort(use, kind="stable")
            unique, first = np.unique(use[order], return_index=True)
            signals.series[name] = (unique, values[order][first])
        return signals


def _decoded(recording: Recording, topic: str, type_name: str, signals: Signals) -> Iterator[tuple[int, Any]]:
    """(log time, message) of every message on ``topic`` that decodes as ``type_name``; each one counted in
    ``signals.messages``, each that does not decode in ``signals.skipped``."""
    for _, log_ns, data in recording.messages([topic]):
        signals.messages += 1
        try:
            message = decode(data, type_name)
        except BagError:
            signals.skipped += 1
            continue
        yield log_ns, message


def read_joint_states(recording: Recording, topic: str, quantity: str = "position",
                      joints: list[str] | None = None) -> Signals:
    """One series per joint of ``quantity`` (a JointState field) on ``topic``."""
    if quantity not in FIELDS:
        raise ValueError(f"--field must be one of {', '.join(FIELDS)}, got {quantity!r}")
    signals = Signals(topic, quantity)
    collector = _Collector()
    wanted = None if not joints else set(joints)
    named: set[str] = set()  # every joint the topic gives a finite value of ``quantity``, wanted or not
    for log_ns, message in _decoded(recording, topic, JOINT_STATE, signals):
        values = getattr(message, quantity)
        stamp = _stamp_ns(message.header)
        for name, value in zip(message.name, np.asarray(values, dtype=float).tolist()):
            if wanted is not None and name not in wanted:
                if math.isfinite(value):
                    named.add(name)
                continue
            if math.isfinite(value):
                collector.add(name, stamp, log_ns, value)
            else:
                signals.skipped += 1
    collector.finish(signals)
    if wanted is not None:
        missing = sorted(wanted - set(signals.series))
        if missing:
            raise ValueError(f"--joint {', '.join(missing)}: not in {topic} "
                             f"(joints with {quantity}: {sorted(named | set(signals.series)) or 'none'})")
    return signals


def read_imu(recording: Recording, topic: str, axis: str) -> Signals:
    """The linear acceleration along ``axis`` of an Imu topic, as the series ``imu_<axis>``."""
    if axis not in AXES:
        raise ValueError(f"--axis must be one of {', '.join(AXES)}, got {axis!r}")
    signals = Signals(topic, "acceleration")
    collector = _Collector()
    for log_ns, message in _decoded(recording, topic, IMU, signals):
        value = float(getattr(message.linear_acceleration, axis))
        if math.isfinite(value):
            collector.add(f"imu_{axis}", _stamp_ns(message.header), log_ns, value)
        else:
            signals.skipped += 1
    return collector.finish(signals)


JOINT_TRAJECTORY = "trajectory_msgs/msg/JointTrajectory"
SETPOINT_TYPES = (JOINT_TRAJECTORY, JOINT_STATE)


def read_setpoints(recording: Recording, topic: str, joints: list[str] | None = None) -> Signals:
    """Commanded positions per joint: a JointTrajectory topic (each message's first point, stamped with its
    header plus the point's time_from_start: the planner's setpoints, a JTC command) or a JointState topic."""
    kind = recording.topics.get(topic)
    if kind == JOINT_STATE:
        return read_joint_states(recording, topic, "position", joints)
    if kind != JOINT_TRAJECTORY:
        raise ValueError(f"--setpoint-topic {topic} is a {kind} topic, not one of {', '.join(SETPOINT_TYPES)}")
    signals = Signals(topic, "position")
    collector = _Collector()
    wanted = None if not joints else set(joints)
    for log_ns, message in _decoded(recording, topic, JOINT_TRAJECTORY, signals):
        if not message.points:
            signals.skipped += 1
            continue
        point = message.points[0]
        offset = int(point.time_from_start.sec) * 1_000_000_000 + int(point.time_from_start.nanosec)
        stamp = _stamp_ns(message.header) + offset
        for name, value in zip(message.joint_names, np.asarray(point.positions, dtype=float).tolist()):
            if wanted is not None and name not in wanted:
                continue
            if math.isfinite(value):
                collector.add(name, stamp, log_ns + offset, value)
            else:
                signals.skipped += 1
    collector.finish(signals)
    if wanted is not None and not set(signals.series) & wanted:
        raise ValueError(f"--joint {', '.join(sorted(wanted))}: not in {topic} (joints: {sorted(signals.series) or 'none'})")
    return signals
