"""Synthetic monitor recordings for the analysis tests.

Each move's reference is the cycloidal (sine) law from ``start`` to ``target`` over T_f;
the measured position follows it with a small lag during the move and, after T_f, with
a pure damped oscillation of known amplitude, frequency and damping:
x_ref - x = A exp(-zeta w tau) cos(w_d tau), tau = t - T_f. So the residual vibration
is A, the identified mode is (f, zeta), and the cycle time follows from the envelope.

The recording is written as the monitor writes it: every message is recorded, then
handed to a MoveTracker (the monitor's), whose reports are recorded right after the
message that closed the move. The tracker's results are returned as the reference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from flexaxis_msgs_py.cdr import encode_joint_state, encode_setpoint
from flexaxis_msgs_py.convert import EncoderSample, Report, Setpoint, reports_to_msg
from flexaxis_msgs_py.message_cdr import serialize
from flexaxis_msgs_py.moves import MoveStart
from flexaxis_sim.bag.writer import BagWriter
from flexaxis_sim.measure.move_tracker import MoveResult, MoveTracker

PERIOD_NS = 1_000_000
DT = PERIOD_NS * 1e-9
T0_NS = 1_800_000_000_000_000_000
SETTLE_S = 2.5
BAND_M = 2e-4
KV, KFV = 14.0, 1.0
SETPOINT = "/flexaxis/setpoint"
LOAD = "/flexaxis/load_states"
ENCODER = "/flexaxis/joint_states"
STATUS = "/flexaxis/planner_status"
REPORT = "/flexaxis/move_report"
AXIS = "/flexaxis/axis_status"
TYPES = {
    SETPOINT: "trajectory_msgs/msg/JointTrajectory",
    LOAD: "sensor_msgs/msg/JointState",
    ENCODER: "sensor_msgs/msg/JointState",
    STATUS: "diagnostic_msgs/msg/DiagnosticArray",
    REPORT: "diagnostic_msgs/msg/DiagnosticArray",
    AXIS: "diagnostic_msgs/msg/DiagnosticArray",
}
MONITOR_DATA = {
    "monitor.kv": str(KV),
    "monitor.kfv": str(KFV),
    "monitor.settle_s": str(SETTLE_S),
    "monitor.band_m": str(BAND_M),
    "monitor.measure": "load",
    "monitor.pacing": "lockstep",
    "monitor.servo_rate_hz": "1000.0",
}


@dataclass
class Move:
    """A synthetic move (see the module docstring); times in s, distances in m."""

    law: str
    target: float
    duration_s: float = 0.8
    amplitude_m: float = 1e-3
    frequency_hz: float = 9.8
    damping_ratio: float = 0.05
    case: str = ""
    drop_measured: tuple[int, ...] = ()
    """Window sample indices missing from the measured stream."""
    next_after_s: float | None = None
    """The next move starts this long after this one (None: after its window and a pause)."""
    tamper: dict[str, Any] = field(default_factory=dict)
    """Report values the recording monitor got 'wrong' (replaced in the recorded report)."""


@dataclass
class Recording:
    path: Path
    moves: list[MoveStart]
    results: list[MoveResult]
    """What the recording monitor's tracker computed, in order."""


def lag_during(s: np.ndarray) -> np.ndarray:
    return 2e-4 * np.sin(np.pi * s)


def residual_error(tau: np.ndarray, move: Move) -> np.ndarray:
    w = 2 * math.pi * move.frequency_hz
    wd = w * math.sqrt(1 - move.damping_ratio**2)
    return move.amplitude_m * np.exp(-move.damping_ratio * w * tau) * np.cos(wd * tau)


def signals(move: Move, start: float, count: int) -> tuple[np.ndarray, np.ndarray]:
    """(reference, measured position) of the first ``count`` samples of a move from ``start``."""
    t = np.arange(count) * DT
    s = np.clip(t / move.duration_s, 0.0, 1.0)
    reference = start + (move.target - start) * (s - np.sin(2 * np.pi * s) / (2 * np.pi))
    error = np.where(t < move.duration_s, lag_during(s), residual_error(np.maximum(t - move.duration_s, 0.0), move))
    return reference, reference - error


def write_recording(
    path: Path,
    moves: list[Move],
    *,
    start: float = 0.0,
    monitor_data: dict[str, str] | None = MONITOR_DATA,
    idle_samples: int = 40,
    plant: str | None = "two_mass",
    writer_options: dict[str, Any] | None = None,
    joints: tuple[str, ...] = ("x",),
) -> Recording:
    """Record ``moves`` one after the other as the monitor would (module docstring).

    Every joint moves to the same target; joint j oscillates with (j + 1) times the amplitude.
    """
    tracker = MoveTracker(PERIOD_NS, settle_s=SETTLE_S, band_m=BAND_M, kv=KV)
    events: list[tuple[str, bytes, int]] = []
    results: list[MoveResult] = []
    starts: list[MoveStart] = []
    tampered: dict[tuple[int, str], dict[str, Any]] = {}
    log_ns = T0_NS + 5_000_000_000  # wall clock of the recorder, ahead of the stamps
    stamp = T0_NS
    position = start

    def record(topic: str, data: bytes) -> None:
        nonlocal log_ns
        log_ns += 300_000
        events.append((topic, data, log_ns))

    def publish(new: list[MoveResult]) -> None:
        if not new:
            return
        reports = []
        for result in new:
            report = result.to_report()
            extra = tampered.get((result.move.move_id, result.joint))
            if extra:
                report = Report(report.name, report.message, report.level, report.hardware_id, {**report.values, **extra})
            reports.append(report)
        results.extend(new)
        record(REPORT, serialize(reports_to_msg(reports, 0)))

    n = len(joints)

    def sample(k_stamp: int, ref: np.ndarray, pos: np.ndarray, measured: bool) -> None:
        record(SETPOINT, encode_setpoint(k_stamp, joints, ref, np.zeros(n), np.zeros(n)))
        publish(tracker.add_setpoint(Setpoint(k_stamp, joints, ref, np.zeros(n), np.zeros(n))))
        if measured:
            record(LOAD, encode_joint_state(k_stamp, joints, pos))
            publish(tracker.add_encoder(EncoderSample(k_stamp, joints, pos)))

    if plant is not None:
        axis = Report("flexaxis/axis", "running", "ok", "", {"received": 0, "model": plant})
        record(AXIS, serialize(reports_to_msg([axis], 0)))
    position = np.full(n, start)
    for k in range(idle_samples):
        sample(stamp, position, position, True)
        stamp += PERIOD_NS
    for move_id, move in enumerate(moves, start=1):
        extra = {"max_velocity": "2.0", "max_acceleration": "4.0", "max_jerk": "100.0"}
        event = MoveStart(move_id, move.law, stamp, move.duration_s, joints, np.full(n, move.target), move.case,
                          frequency_hz=9.8, damping_ratio=0.0132, extra=extra)
        starts.append(event)
        for joint in joints:
            tampered[(move_id, joint)] = move.tamper
        record(STATUS, serialize(reports_to_msg([event.to_report()], stamp)))
        publish(tracker.start(event))
        window = round((move.duration_s + SETTLE_S) / DT) + 1
        count = window + idle_samples if move.next_after_s is None else round(move.next_after_s / DT)
        per_joint = [signals(replace(move, amplitude_m=move.amplitude_m * (j + 1)), position[j], count) for j in range(n)]
        reference = np.array([r for r, _ in per_joint]).T
        measured = np.array([m for _, m in per_joint]).T
        for k in range(count):
            sample(stamp, reference[k], measured[k], k not in move.drop_measured)
            stamp += PERIOD_NS
        position = reference[-1].copy()
    publish(tracker.finish())

    with BagWriter(path, custom_data=monitor_data or None, **(writer_options or {})) as bag:
        for topic, type_name in TYPES.items():
            bag.add_topic(topic, type_name)
        for topic, payload, log_time in events:
            bag.write(topic, payload, log_time)
    return Recording(path, starts, results)
