"""Republish a recording on the graph, as ``ros2 bag play`` would (``flexaxis replay``).

The recorded CDR bytes are published as they are (``publisher.publish(bytes)``), in
the file's order, at the times :class:`~flexaxis_sim.replay.plan.ReplayClock` gives,
with the contract QoS: servo topics as the recorded pacing demands
(:func:`flexaxis_msgs_py.qos.servo_qos`; lockstep: reliable, keep-all, so a lockstep
monitor receives every sample), status topics reliable and transient-local, goals as
goals. A monitor listening sees the streams it would have seen live and measures the
moves again.

A monitor handles its subscriptions in no fixed order once it falls behind (it does
at a few thousand messages a second), so a move event sent soon after the last samples
of the previous move could reach it first and cut that move short. The recording shows
where the original monitor closed each move: its report on ``flexaxis/move_report``.
When a monitor is on the graph (someone publishes that topic), the player stops at each
recorded report until the live monitor has reported the same move (``report_timeout_s``
at most; after one timeout it stops waiting), then shifts its schedule by the wait.
(``wait_for_all_acked`` is no help here: Fast DDS acknowledges at its heartbeat period,
up to 3 s, and an acknowledged sample is not yet a handled one.) When sending as fast as
possible, a short pause (``event_gap_s``) is also left before and after each status
message, so that a move event is handled before the samples that follow it.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from flexaxis_msgs_py import qos
from flexaxis_msgs_py import topics as topic_names
from flexaxis_msgs_py.cdr import header_stamp_ns
from flexaxis_msgs_py.checks import ContractError
from flexaxis_msgs_py.convert import Report, reports_from_msg
from flexaxis_sim.bag.messages import deserialize_reports, message_class
from flexaxis_sim.bag.reader import BagError, BagReader
from flexaxis_sim.graph.peer_watch import PeerWatch
from flexaxis_sim.replay.plan import GOAL, SERVO, STATUS, ReplayClock, ReplayTopic, check_rate, report_key, report_keys

PROGRESS_WINDOW_S = 0.25
"""Recorded time the player may run ahead of the monitor's progress (a quarter of a best-effort queue at 1 kHz)."""
PROGRESS_STALL_S = 5.0
"""Progress standing still this long while the player waits on it: the pacing stops."""
PROGRESS_NUDGE_S = 0.25
"""Progress standing still this long while the player waits on it: one more window goes out. The progress is the
oldest of the streams' latest stamps, so a stream whose last samples have not reached the monitor holds it back
for as long as nothing more is sent (seen: a stream's last 50 samples arrived 5 s late, when the player sent on)."""
SPIN_EVERY = 100
"""Messages between two looks at the callbacks (progress, reports, the monitor's heartbeat) when nothing waits."""

OTHER_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


def topic_qos(topic: ReplayTopic, pacing: str) -> QoSProfile:
    """The publisher QoS of a replayed topic (module docstring)."""
    if topic.kind == SERVO:
        return qos.servo_qos(pacing)
    if topic.kind == STATUS:
        return qos.STATUS_QOS
    if topic.kind == GOAL:
        return qos.GOAL_QOS
    return OTHER_QOS


@dataclass
class PlayResult:
    """What a replay sent: messages per topic, wall time, and topics nobody listened to."""

    published: Counter[str] = field(default_factory=Counter)
    wall_s: float = 0.0
    unmatched: list[str] = field(default_factory=list)
    waited_s: float = 0.0
    """Time spent waiting for the live monitor's reports."""
    reports_awaited: int = 0
    report_timeouts: int = 0
    paced: bool = False
    """The monitor's progress paced the servo messages."""
    paced_s: float = 0.0
    """Time spent waiting for the monitor's progress."""
    pacing_stalled: bool = False
    """The progress stood still for PROGRESS_STALL_S: the rest went out unpaced."""
    nudges: int = 0
    """Times the progress stood still for PROGRESS_NUDGE_S and one more window went out."""

    @property
    def total(self) -> int:
        return sum(self.published.values())


class BagPlayer:
    """Publishers for the replayed topics of one bag on ``node``; :meth:`play` sends them.

    ``report_topic``: the recorded monitor report topic, whose messages mark where the
    player waits for the live monitor (module docstring); None: never wait.
    """

    def __init__(self, node: Node, bag: BagReader, topics: list[ReplayTopic], *, rate: float, pacing: str,
                 event_gap_s: float = 0.01, report_topic: str | None = None, report_timeout_s: float = 10.0) -> None:
        self.rate = check_rate(rate)
        if not (0 <= event_gap_s < 10):
            raise ValueError(f"event_gap_s must be in [0, 10) s, got {event_gap_s}")
        if not (0 <= report_timeout_s <= 3600):
            raise ValueError(f"report_timeout_s must be in [0, 3600] s, got {report_timeout_s}")
        self.node = node
        self.bag = bag
        self.topics = {t.name: t for t in topics}
        self.event_gap_s = event_gap_s
        self.report_timeout_s = report_timeout_s
        self.publishers = {
            t.name: node.create_publisher(message_class(t.type_name), t.name, topic_qos(t, pacing)) for t in topics
        }
        self.report_topic = report_topic if report_topic not in self.topics else None
        self.live_reports: Counter[tuple[str, str]] = Counter()
        self.live: list[Report] = []  # the live monitor's move reports, as received
        self.recorded: list[Report] = []  # the recorded monitor's move reports, as replayed past
        if self.report_topic is not None:
            node.create_subscription(DiagnosticArray, self.report_topic, self._on_report, qos.REPORT_QOS)
        self.progress_topic = node.resolve_topic_name(topic_names.MONITOR_PROGRESS)
        self.progress_ns: int | None = None  # the monitor's latest progress stamp
        self._progress_moved_s = time.monotonic()  # when it last changed
        self._nudged_ns = 0  # a stamp the player went on from without the monitor's word (PROGRESS_NUDGE_S)
        node.create_subscription(message_class("sensor_msgs/msg/JointState"), topic_names.MONITOR_PROGRESS,
                                 self._on_progress, qos.PROGRESS_QOS, raw=True)
        self.monitor_watch = PeerWatch(node, "monitor")
        self._executor = SingleThreadedExecutor(context=node.context)
        self._executor.add_node(node)

    def _on_report(self, msg: DiagnosticArray) -> None:
        try:
            reports = reports_from_msg(msg)
        except ContractError:
            return
        for report in reports:
            self.live_reports[report_key(report)] += 1
            self.live.append(report)

    def _on_progress(self, data: bytes) -> None:
        try:
            stamp = header_stamp_ns(data)
        except ContractError:
            return
        if stamp != self.progress_ns:
            self.progress_ns, self._progress_moved_s = stamp, time.monotonic()

    def _spin(self, seconds: float) -> None:
        """Handle callbacks for up to ``seconds``; raises NodeGone if the monitor died."""
        self._executor.spin_once(timeout_sec=seconds)
        self.monitor_watch()

    def _sleep(self, seconds: float) -> None:
        """Wait ``seconds``, handling callbacks meanwhile."""
        deadline = time.monotonic() + seconds
        while (left := deadline - time.monotonic()) > 0:
            self._spin(min(left, 0.05))

    def monitor_paces(self) -> bool:
        """True if a monitor publishes its progress (it will pace the replay)."""
        return self.node.count_publishers(self.progress_topic) > 0

    def _await_progress(self, stamp_ns: int, first_ns: int, result: PlayResult) -> float:
        """Wait until ``stamp_ns`` is within PROGRESS_WINDOW_S of the monitor's progress (or of where the player
        last went on without it, PROGRESS_NUDGE_S); returns the seconds waited."""
        window = round(PROGRESS_WINDOW_S * 1e9)
        start = time.monotonic()
        while stamp_ns - max(first_ns, self.progress_ns or first_ns, self._nudged_ns) > window:
            self._spin(0.002)
            now = time.monotonic()
            if now - self._progress_moved_s > PROGRESS_STALL_S:
                result.pacing_stalled = True
                break
            if now - max(start, self._progress_moved_s) > PROGRESS_NUDGE_S:
                self._nudged_ns = stamp_ns
                result.nudges += 1
                break
        return time.monotonic() - start

    def monitor_present(self) -> bool:
        """True if a node publishes the report topic (a monitor that will answer the barriers)."""
        return self.report_topic is not None and self.node.count_publishers(self.report_topic) > 0

    def wait_for_subscribers(self, timeout_s: float) -> list[str]:
        """Wait until every publisher has matched a subscriber; returns the topics still without one."""
        deadline = time.monotonic() + timeout_s
        while True:
            missing = [name for name, pub in self.publishers.items() if pub.get_subscription_count() == 0]
            if not missing or time.monotonic() >= deadline:
                return missing
            self._spin(0.02)

    def settle(self, seconds: float) -> None:
        """Let discovery finish (and latched reports arrive) before playing."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self._spin(min(0.05, max(0.0, deadline - time.monotonic())))

    def _await_reports(self, keys: set[tuple[str, str]], baseline: Counter[tuple[str, str]], result: PlayResult) -> float:
        """Wait until the live monitor reported ``keys`` anew; returns the seconds waited."""
        start = time.monotonic()
        deadline = start + self.report_timeout_s
        result.reports_awaited += 1
        while any(self.live_reports[k] <= baseline[k] for k in keys):
            if time.monotonic() >= deadline:
                result.report_timeouts += 1
                break
            self._spin(0.005)
        for key in keys:
            baseline[key] = max(baseline[key], self.live_reports[key])
        return time.monotonic() - start

    def play(self, *, stop: Any = None) -> PlayResult:
        """Send every message of the replayed topics; ``stop()`` returning True ends early."""
        result = PlayResult()
        clock: ReplayClock | None = None
        fast_events = self.rate == 0 and self.event_gap_s > 0
        use_reports = self.monitor_present()
        result.paced = self.monitor_paces()
        first_ns: int | None = None  # the first servo stamp sent
        baseline = Counter(self.live_reports)  # reports latched before the replay do not count
        self._progress_moved_s = time.monotonic()  # a progress standing still is counted from the first message
        pending: set[tuple[str, str]] = set()
        names = list(self.topics) + ([self.report_topic] if use_reports else [])
        start = time.monotonic()
        for message in self.bag.messages(names):
            if stop is not None and stop():
                break
            if message.topic == self.report_topic:
                if use_reports:
                    reports = _recorded_reports(message.data, message.type_name)
                    self.recorded += reports
                    pending |= report_keys(reports)
                continue
            if pending:
                waited = self._await_reports(pending, baseline, result)
                pending = set()
                result.waited_s += waited
                start += waited
                if result.report_timeouts:
                    use_reports = False  # the monitor does not answer as the recorded one did
            if clock is None:
                clock = ReplayClock(message.log_time_ns, self.rate)
            if result.paced and not result.pacing_stalled and self.topics[message.topic].kind == SERVO:
                try:
                    stamp = header_stamp_ns(message.data)
                except ContractError:
                    stamp = None
                if stamp is not None:
                    first_ns = stamp if first_ns is None else first_ns
                    waited = self._await_progress(stamp, first_ns, result)
                    result.paced_s += waited
                    start += waited
            delay = start + clock.due_s(message.log_time_ns) - time.monotonic()
            if delay > 0:
                self._sleep(delay)
            event = self.topics[message.topic].is_event
            if event and fast_events:
                self._sleep(self.event_gap_s)
            self.publishers[message.topic].publish(message.data)
            result.published[message.topic] += 1
            if event and fast_events:
                self._sleep(self.event_gap_s)
            elif result.total % SPIN_EVERY == 0:
                self._spin(0.0)
        if pending and use_reports:  # the last moves' reports come after their last samples
            result.waited_s += self._await_reports(pending, baseline, result)
        result.wall_s = time.monotonic() - start
        result.unmatched = [n for n, pub in self.publishers.items() if pub.get_subscription_count() == 0]
        return result

    def drain(self, timeout_s: float) -> bool:
        """Wait (at most ``timeout_s`` in all) until reliable subscribers acknowledged everything."""
        deadline = time.monotonic() + timeout_s
        done = True
        for pub in self.publishers.values():
            left = max(0.0, deadline - time.monotonic())
            done = pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))) and done
        return done

    def close(self) -> None:
        self._executor.shutdown(timeout_sec=1.0)


def _recorded_reports(data: bytes, type_name: str) -> list[Report]:
    try:
        return list(deserialize_reports(data, type_name))
    except (BagError, ContractError):
        return []
