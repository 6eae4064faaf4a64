"""The monitor node: measures every move and records every topic to a rosbag2 MCAP.

It subscribes to setpoints and measured positions (the flexaxis stream, or ``feedback_topic``) with
sensor-data (best-effort) QoS and hands every message, with the planner's and the axis's events,
to :class:`~flexaxis_sim.measure.monitor_core.MonitorCore` (the same core ``flexaxis analyze``
feeds from a recording; the bag records the core's settings), and publishes one
``diagnostic_msgs/DiagnosticArray`` per move on ``flexaxis/move_report``. Every
message it sees is written as received, as raw CDR, to a bag directory under
``output_dir`` (see :mod:`flexaxis_sim.bag.writer`); topics that appear later on the
graph are picked up once a second. SIGINT/SIGTERM finish the file cleanly.

It publishes its progress on ``flexaxis/monitor_progress`` (the latest stamp processed
on every servo topic, each ``PROGRESS_EVERY`` samples), so a lockstep planner, or a
replay, never runs further ahead of it than a bounded window: back-pressure instead of
a writer's history filling up or a best-effort reader dropping samples. A heartbeat on
``flexaxis/monitor_status`` (4 Hz, with an automatic liveliness lease) says it is
alive, with its loss counts, to watchers such as ``flexaxis move`` and ``flexaxis replay``. Report publishes are guarded
(:mod:`flexaxis_msgs_py.runtime.publish`). When the measurements stop while setpoints
still arrive (the axis died), the open move is reported at once with what arrived,
its lost samples named, instead of waiting for a window that will never fill.

In realtime pacing each move report also carries the planner's late ticks of that move
(:data:`~flexaxis_msgs_py.moves.OVERRUN_KEYS`, from its ``move_finished`` event: the report
waits for it, 4 s at most, as a status lost on the way comes again only at the writer's
next heartbeat) and the setpoints the axis bridged (``bridged_setpoints``, from its
``move_bridged`` event) when those came before the report (lockstep has no tick grid to be late against and loses
nothing, and its reports stay the same from run to run). The monitor takes the ``realtime.*`` options like the
other nodes; run it at a real-time priority below theirs (fifo 40 under 50), so it never
preempts them: left at SCHED_OTHER beside busy processes it starves and, measured, holds the
planner back (ticks 24 ms late).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from datetime import datetime
from pathlib import Path
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from flexaxis_msgs_py import message_cdr, qos, topics
from flexaxis_msgs_py.cdr import encode_joint_state, header_stamp_ns
from flexaxis_msgs_py.checks import ContractError, brief
from flexaxis_msgs_py.convert import Report, reports_from_msg, reports_to_msg
from flexaxis_msgs_py.moves import MONITOR_STATUS_NAME
from flexaxis_msgs_py.runtime.backlog import BatchedSubscription
from flexaxis_msgs_py.runtime.one_graph import OwnTopicsGuard, PublisherChange
from flexaxis_msgs_py.runtime.parameters import ParameterSet
from flexaxis_msgs_py.runtime.publish import GuardedPublisher, publish_values
from flexaxis_msgs_py.runtime.realtime import RealtimeSetup
from flexaxis_msgs_py.runtime.spin import run_node
from flexaxis_msgs_py.runtime.throttled_log import ThrottledLog
from flexaxis_msgs_py.trust import Endpoint, KnownParticipants, Throttle, check_node_name, full_node_name, publisher_refusal
from flexaxis_sim.bag.messages import message_class
from flexaxis_sim.bag.writer import BagWriter
from flexaxis_sim.measure.monitor_core import MonitorCore, MonitorSettings
from flexaxis_sim.measure.move_tracker import MoveResult
from flexaxis_sim.nodes.monitor_params import MONITOR_PARAMS

NOT_RECORDED = {"/rosout", "/parameter_events"}
SERVO_TOPICS = (topics.SETPOINT, topics.JOINT_STATES, topics.LOAD_STATES)
PROGRESS_EVERY = 48
"""Servo messages between two progress reports (16 ticks of three streams; the planner allows 1024 ticks ahead of it)."""
class MonitorNode(Node):
    """Measures and reports every move, and records every topic (module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("monitor", **kwargs)
        self._throttled_log = ThrottledLog(self.get_logger())  # lines on paths hit at servo rate
        self.params = ParameterSet(MONITOR_PARAMS)
        self.params.on_accepted = self._configure
        config = self.params.declare(self)
        self.realtime = RealtimeSetup(config, self.get_logger())
        feedback_topic = self.resolve_topic_name(config["feedback_topic"]) if config["feedback_topic"] else ""
        self._resolved = {"feedback_topic": feedback_topic}
        self.core = MonitorCore(MonitorSettings.from_config(config, **self._resolved), on_problem=self._on_problem,
                                on_refusal=self._on_refusal)
        self.reports_sent = 0
        self.node_rejected = 0  # messages a callback failed on outside the core
        self.planner_node = full_node_name(check_node_name("planner_node", config["planner_node"]), self.get_namespace())
        self._refusal_log = Throttle(1.0)

        name = config["bag_name"] or datetime.now().strftime("flexaxis_%Y%m%d_%H%M%S")
        self.bag = BagWriter(
            Path(config["output_dir"]) / name,
            max_bytes=config["max_bytes"] or None,
            max_duration_s=config["max_duration_s"] or None,
            background_flush=True,
        )
        self._record_settings()
        self.get_logger().info(f"recording to {self.bag.path}")
        self.report_topic = self.resolve_topic_name(topics.MOVE_REPORT)
        self.report_pub = GuardedPublisher(self.create_publisher(DiagnosticArray, topics.MOVE_REPORT, qos.REPORT_QOS), "report")
        self.progress_topic = self.resolve_topic_name(topics.MONITOR_PROGRESS)
        self.progress_pub = GuardedPublisher(self.create_publisher(JointState, topics.MONITOR_PROGRESS, qos.PROGRESS_QOS), "progress")
        self.status_topic = self.resolve_topic_name(topics.MONITOR_STATUS)
        self.status_pub = GuardedPublisher(self.create_publisher(DiagnosticArray, topics.MONITOR_STATUS, qos.LIVELY_STATUS_QOS), "status")
        self.one_graph = OwnTopicsGuard(self, [self.report_topic, self.progress_topic, self.status_topic], DiagnosticArray,
                                        self._on_other_publisher)
        self._servo_last: dict[str, int] = {}
        self._known_participants = KnownParticipants()  # the planner's, for its unnamed endpoints (trust)
        self._servo_count = 0
        self.bag.add_topic(self.report_topic, topics.TYPES[topics.MOVE_REPORT], qos.REPORT_QOS)
        self._recorded: dict[str, str] = {}
        self._added: set[str] = {self.report_topic, self.progress_topic, self.status_topic}
        self._recorders: dict[str, Any] = {}  # topic -> its recording subscription
        self.arrival_clock: Callable[[], int] = time.time_ns  # a message's arrival and log time, ns
        measured = topics.LOAD_STATES if config["measure"] == "load" else topics.JOINT_STATES
        handlers = {
            topics.SETPOINT: self._on_setpoint,
            measured: self._on_measured,
            topics.PLANNER_STATUS: self._on_planner_status,
            topics.AXIS_STATUS: self._on_axis_status,
        }
        if feedback_topic:  # a robot's JointState instead of the flexaxis streams
            del handlers[measured]
            self._subscribe(feedback_topic, "sensor_msgs/msg/JointState", qos.monitoring_qos(config["pacing"]), self._on_measured)
        for topic, type_name in topics.TYPES.items():
            if topic == topics.MOVE_REPORT:
                continue
            servo_qos = qos.monitoring_qos(config["pacing"])
            profile = servo_qos if topic in SERVO_TOPICS else self._contract_qos(topic)
            self._subscribe(self.resolve_topic_name(topic), type_name, profile, handlers.get(topic))
        self.create_timer(1.0, self._discover)
        self._recording_fault: str | None = None
        self.create_timer(1.0, self._watch_recording)
        self.create_timer(0.05, self._check_measurements)
        self.create_timer(topics.HEARTBEAT_PERIOD_S, self._heartbeat)
        self.realtime.gc.started()

    @staticmethod
    def _contract_qos(topic: str) -> QoSProfile:
        return qos.GOAL_QOS if topic == topics.GOAL else qos.STATUS_QOS

    @property
    def rejected(self) -> int:
        """Messages ignored: undecodable, breaking the contract, or failing a callback."""
        return self.core.rejected + self.node_rejected

    def _configure(self, config: dict[str, Any]) -> None:
        """A parameter change at run time: the core measures the later moves with it, the bag says so."""
        self.core.configure(MonitorSettings.from_config(config, **self._resolved))
        self._record_settings()

    def _record_settings(self) -> None:
        for key, value in self.core.settings.recorded().items():
            self.bag.set_custom_data(key, value)

    # --- recording ----------------------------------------------------------------------
    def _subscribe(self, topic: str, type_name: str, profile: QoSProfile, handler: Any = None) -> None:
        self._recorded[topic] = type_name

        servo = topic in {self.resolve_topic_name(t) for t in SERVO_TOPICS}

        def on_message(data: bytes) -> None:
            try:
                arrival_ns = self.arrival_clock()  # the message's log time in the bag: analyze feeds the core the same
                self._record(topic, type_name, data, arrival_ns)
                if handler is not None:
                    handler(data, arrival_ns)
                if servo:
                    self._progress(topic, data)
            except Exception as exc:  # noqa: BLE001 - any failure on one message is reported, never fatal
                self.node_rejected += 1
                self._reject(topic, exc)
            self.realtime.gc.after_tick()

        def on_error(exc: Exception) -> None:  # on_message catches everything; a last guard for a scheduled batch
            self.node_rejected += 1
            self._reject(topic, exc)

        batched = BatchedSubscription(self, message_class(type_name), topic, on_message, profile, qos.backlog_limit(profile),
                                      on_error)
        self._recorders[topic] = batched.subscription  # its callback takes what the reader holds into the backlog

    def _record(self, topic: str, type_name: str, data: bytes, log_time_ns: int) -> None:
        if topic not in self._added:
            offered = [info.qos_profile for info in self.get_publishers_info_by_topic(topic)]
            self.bag.add_topic(topic, type_name, offered or None)
            self._added.add(topic)
        self.bag.write(topic, data, log_time_ns)

    def _progress(self, topic: str, data: bytes) -> None:
        """Every PROGRESS_EVERY servo samples: the latest stamp seen on every servo topic."""
        try:
            self._servo_last[topic] = header_stamp_ns(data)
        except ContractError:
            return
        self._servo_count += 1
        if self._servo_count % PROGRESS_EVERY == 0:
            self.progress_pub.publish(encode_joint_state(min(self._servo_last.values()), (), []))

    def _discover(self) -> None:
        """Subscribe to topics that appeared on the graph since the last look (and collect between moves)."""
        if self.core.open_move is None:
            self.realtime.gc.between_moves()
        for topic, types in self.get_topic_names_and_types():
            hidden = any(token.startswith("_") for token in topic.split("/"))  # as `ros2 bag record -a`: e.g. a node's participant probe
            if topic in self._recorded or topic in NOT_RECORDED or topic in (self.report_topic, self.progress_topic, self.status_topic) or len(types) != 1 or hidden:
                continue
            infos = self.get_publishers_info_by_topic(topic)
            reliable = bool(infos) and all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
            latched = bool(infos) and all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
            profile = QoSProfile(
                depth=100,
                reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
            )
            try:
                self._subscribe(topic, types[0], profile)
            except (ImportError, AttributeError, ValueError) as exc:
                self._recorded[topic] = types[0]
                self.get_logger().warning(f"not recording {topic} ({types[0]}): {exc}")

    def _watch_recording(self) -> None:
        """Say when recording stops (disk full) and when it goes on; measuring never stops."""
        fault = self.bag.fault
        if fault != self._recording_fault:
            if fault is not None:
                self.get_logger().error(f"recording suspended: {fault}; moves are still measured and reported, "
                                        "recording resumes when space returns")
            else:
                self.get_logger().warning(f"recording resumed; {self.bag.dropped} message(s) not recorded so far")
            self._recording_fault = fault

    def _heartbeat(self) -> None:
        """On ``flexaxis/monitor_status``: alive (watchers, :mod:`flexaxis_sim.graph.liveness`), with what it lost so far."""
        self.one_graph.check()  # another node publishing the monitor's topics: named in an error status
        values: dict[str, Any] = {"event": "heartbeat", "reports_sent": self.reports_sent, "rejected": self.rejected,
                                  "recording_dropped": self.bag.dropped, **self.one_graph.values(),
                                  **publish_values([self.report_pub, self.progress_pub, self.status_pub])}
        values.update(self.core.as_values())
        lost = values["setpoint_lost"] + values["measured_lost"]
        refused = sum(self.core.events.counts.values())
        level = "error" if self._recording_fault or self.one_graph.watch.count else "warn" if lost or self.rejected or refused else "ok"
        message = "recording suspended" if self._recording_fault else "measuring" if self.core.open_move else "idle"
        self.status_pub.publish(reports_to_msg([Report(MONITOR_STATUS_NAME, message, level, "", values)]))

    def _on_other_publisher(self, change: PublisherChange) -> None:
        """Another node publishes (or stopped publishing) one of the monitor's topics: say so on its status."""
        self.status_pub.publish(reports_to_msg([Report(MONITOR_STATUS_NAME, change.message(), change.level, "", change.values())]))

    # --- measuring ----------------------------------------------------------------------
    def _check_measurements(self) -> None:
        """Reports whose wait is over go out (the core holds a realtime one for its planner's move_finished)."""
        self._publish([])

    def _on_setpoint(self, data: bytes, arrival_ns: int | None = None) -> None:
        """A setpoint; measurements silent meanwhile (the core's rule, on arrival times): the axis is gone, the open
        move is reported at once (the planner's move_finished comes only at T_f)."""
        results = self.core.setpoint(data, arrival_ns)
        silence = self.core.take_silence()
        if silence is not None:
            self.get_logger().error(
                f"no measurement for {silence.silent_s:.2f} s while setpoints arrive: the axis is gone"
                + (f"; reporting move {silence.move_id} with what arrived" if silence.move_id is not None else ""))
        self._publish(results, flush=silence is not None)

    def _on_measured(self, data: bytes, arrival_ns: int | None = None) -> None:
        """The flexaxis measured stream, or the feedback topic's JointState (the core resamples it)."""
        self._publish(self.core.measured(data, arrival_ns))

    def _on_planner_status(self, data: bytes, _arrival_ns: int | None = None) -> None:
        """The planner's events, checked by the core before any work (``measure/planner_events``); the publisher here."""
        self._publish(self.core.planner_status(data, self._decode_reports, self._publisher_refusal))

    def _publisher_refusal(self) -> str | None:
        """Why a planner status is not the planner's (another node publishes there), or None."""
        matched = self._recorders[self.resolve_topic_name(topics.PLANNER_STATUS)].get_publisher_count()
        refusal = publisher_refusal(self._endpoints_of(topics.PLANNER_STATUS), self.planner_node, self._known_participants,
                                    matched)
        return None if refusal is None else f"planner status not from {self.planner_node}: {refusal}"

    def _endpoints_of(self, topic: str) -> list[Endpoint]:
        """The publishers of ``topic`` as the graph names them."""
        return [Endpoint(i.node_name, i.node_namespace, tuple(i.endpoint_gid))
                for i in self.get_publishers_info_by_topic(self.resolve_topic_name(topic))]

    def _on_axis_status(self, data: bytes, _arrival_ns: int | None = None) -> None:
        try:
            reports = self._decode_reports(data)
        except ContractError as exc:
            self.node_rejected += 1
            self._reject("axis_status", exc)
            return
        self.core.axis_status(reports)

    @staticmethod
    def _decode_reports(data: bytes) -> list[Report]:
        return reports_from_msg(deserialize_message(data, DiagnosticArray))

    def _on_refusal(self, reason: str) -> None:
        """A planner event the core did not take: logged (throttled); counted and named in the heartbeat by the core."""
        if self._refusal_log.due(time.monotonic_ns()):
            self.get_logger().warning(reason)

    def _on_problem(self, kind: str, exc: Exception) -> None:
        self._reject(kind, exc)

    def _reject(self, what: str, exc: Exception) -> None:
        """A message ignored (counted by the core or in ``node_rejected``): logged, throttled."""
        self.last_rejection = brief(f"{what} message ignored: {type(exc).__name__}: {exc}")
        self._throttled_log.warning("rejected", self.last_rejection)

    def _publish(self, results: list[MoveResult], flush: bool = False) -> None:
        """The move reports due now (the core holds a realtime one for its planner's move_finished), sent and recorded."""
        if not results and not self.core.holding:
            return
        reports = self.core.reports(results, time.monotonic_ns(), flush)
        if not reports:
            return
        msg = reports_to_msg(reports, time.time_ns())
        self.report_pub.publish(msg)
        self.bag.write(self.report_topic, message_cdr.serialize(msg), time.time_ns())
        self.reports_sent += 1
        for report in reports:
            self.get_logger().info(report.message)

    def close(self) -> None:
        """Report the open move with what arrived, write the loss counts, finish the bag."""
        if self.bag.closed:
            return
        self._publish(self.core.finish(), flush=True)
        for name, check in (("setpoint", self.core.setpoint_check), ("measured", self.core.measured_check)):
            for key, value in check.as_values().items():
                self.bag.set_custom_data(f"{name}_{key}", str(value))
        self.bag.set_custom_data("monitor_rejected", str(self.rejected))
        self.bag.close()
        self.get_logger().info(f"bag closed: {self.bag.path}")
        self.realtime.gc.stop()


def main(argv: list[str] | None = None) -> int:
    return run_node(MonitorNode, prog="monitor", description="flexaxis monitor: move reports and MCAP recording", argv=argv,
                    parameters=MONITOR_PARAMS)


if __name__ == "__main__":
    import sys

    sys.exit(main())
