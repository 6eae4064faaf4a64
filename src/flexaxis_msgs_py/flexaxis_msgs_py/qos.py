"""QoS profiles of the flexaxis topics.

- Setpoints and encoder samples are RELIABLE with a history deep enough for a burst:
  a drive that misses a cycle is at fault, and a ros2_control or MoveIt consumer
  (reliable by default) must be able to connect.
- Goals are reliable; status and move reports are reliable and TRANSIENT_LOCAL so a
  late subscriber (``flexaxis move``) still gets the latest ones. The planner's and the
  monitor's status writers also offer an automatic liveliness lease (``LIVELY_STATUS_QOS``),
  so a watcher learns within the lease that such a node's process is gone.
- Monitoring subscriptions use sensor-data QoS (BEST_EFFORT): they may drop samples
  under load and must count what they lost from the stamps. Their history is deeper
  than rclpy's ``qos_profile_sensor_data`` (5) because samples arrive at 1 kHz.
- In ``lockstep`` pacing (simulation faster than real time) the servo topics are
  RELIABLE and KEEP_ALL for writers and readers alike: a slow reader holds the loop
  back instead of losing samples, so a lockstep run is complete and deterministic
  for every node, the monitor included. In ``realtime`` pacing a slow reader must
  never stall the servo loop, so writers keep only the last second (KEEP_LAST).
"""

from __future__ import annotations

from rclpy.duration import Duration
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)

from flexaxis_msgs_py.pacing import require_pacing

SERVO_HISTORY_DEPTH = 1000
"""One second of samples at 1 kHz."""

SETPOINT_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=SERVO_HISTORY_DEPTH,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
ENCODER_QOS = SETPOINT_QOS
GOAL_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
COMMAND_STREAM_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE
)
"""The planner's command-stream input (``stream_topic``): best effort, so any teleop or servo publisher matches;
100 deep (0.1 s of a 1 kHz stream), so a burst delivered late is still checked and counted whole; each tick takes
the latest good command only."""
REPORT_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
STATUS_QOS = REPORT_QOS
LOCKSTEP_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_ALL,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
"""Servo topics in lockstep pacing: nothing is dropped anywhere."""

PROGRESS_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
"""The monitor's progress: only the latest matters (depth 1 never blocks the writer), none is lost."""

DECLARATION_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
"""A node's declaration (the axis's limits): only the latest holds, and a late joiner gets it."""

LIVELINESS_LEASE_S = 0.5
"""Lease of the planner's and monitor's status writers: a participant that stops asserting its liveliness
(a killed process) is noticed this long after, however starved its Python thread is while it lives."""

LIVELY_STATUS_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
    liveliness=LivelinessPolicy.AUTOMATIC,
    liveliness_lease_duration=Duration(nanoseconds=round(LIVELINESS_LEASE_S * 1e9)),
)
"""STATUS_QOS with an automatic liveliness lease: the writer of a node that others watch (heartbeat on it)."""

LIVELINESS_WATCH_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
    liveliness=LivelinessPolicy.AUTOMATIC,
    liveliness_lease_duration=Duration(nanoseconds=round(LIVELINESS_LEASE_S * 1e9)),
)
"""A watcher's reader of a lively status topic: it requests the lease, so Fast DDS reports a lapse."""

MONITOR_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=SERVO_HISTORY_DEPTH,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)
"""Sensor-data (best-effort) QoS for monitoring subscribers."""


def servo_qos(pacing: str) -> QoSProfile:
    """QoS of setpoint and encoder publishers and of the drive-side subscribers."""
    return _by_pacing(pacing, SETPOINT_QOS)


def monitoring_qos(pacing: str) -> QoSProfile:
    """QoS of monitoring subscribers to the servo topics."""
    return _by_pacing(pacing, MONITOR_QOS)


def _by_pacing(pacing: str, realtime: QoSProfile) -> QoSProfile:
    return LOCKSTEP_QOS if require_pacing(pacing) == "lockstep" else realtime


def backlog_limit(profile: QoSProfile) -> int | None:
    """The bound of a :class:`~flexaxis_msgs_py.runtime.backlog.Backlog` that keeps what a reader of ``profile``
    keeps: its depth for KEEP_LAST, None (everything) for KEEP_ALL."""
    return profile.depth if profile.history == HistoryPolicy.KEEP_LAST else None
