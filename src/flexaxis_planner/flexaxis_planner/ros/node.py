"""The planner node: goals in, one setpoint per servo tick out.

Setpoint k carries stamp t0 + k·dt and the law's value at exactly that time, taken
from the tick index (:class:`~flexaxis_planner.streamer.SetpointStreamer`), never
from the wall clock. When each tick goes out is the pacer's decision
(:mod:`flexaxis_planner.ros.pacing`):

- ``realtime``: a wall-clock timer; late timer calls catch up on the ticks that are
  due, so stamps never drift from t0 + k·dt.
- ``lockstep``: during a move (and ``lockstep_hold_s`` after it) the next setpoint
  goes out when the encoder answers, with at most ``lockstep_window`` unanswered;
  when idle, holding ticks go out at the servo rate. The stream is the same as in
  realtime pacing, only faster, and deterministic. The monitor's progress
  (``flexaxis/monitor_progress``) bounds the ticks ahead of it too: a slow recorder
  holds the planner back (back-pressure) instead of failing a write anywhere.

The planner listens to the encoder's answers in both pacings: an axis silent for
``AXIS_SILENCE_S`` is reported at once (event ``axis_silent``, level error) and its
return too (``axis_back``); streaming goes on meanwhile.

Every publish is guarded (:mod:`flexaxis_msgs_py.runtime.publish`): a failed write is
retried, counted and reported in the heartbeat; the node goes on.

A goal during a move preempts it: the streamer replans the base profile from its
current state with Ruckig and keeps shaping, so position, velocity and acceleration
stay continuous. The plan is made in a worker thread, off the tick path
(:mod:`~flexaxis_planner.ros.plan_scheduler`): a preemption takes effect ``PREEMPT_LEAD_TICKS``
after its goal; in realtime pacing a move from rest begins at the first tick after its plan is
ready (the axis holds meanwhile), so that no law's planning time (an SI design, a time-optimal
programme) makes a tick late. Lockstep plans a move from rest inline, at the goal's tick, so that
runs stay deterministic. The worker only computes the plan from the request it is handed; the tick
path announces a preemption once its plan is ready (ahead of its tick), installs every plan on its
tick, records the move for the retune path and sends it to a trajectory controller: no state of the
node is written by one thread and read by another.

No parameter change holds the ticks: in realtime pacing a change is accepted or refused on set by the
checks that take no time (``check_planner_settings``), and its streamer (the law's filter: an SI design
takes seconds) is built in a design worker of its own and applied from the next move. A goal from rest that
arrives while a design runs waits for it (the axis held meanwhile), so it moves with the settings it was
sent after; a preempting goal keeps its move's settings. A design that fails is refused then (status
``parameter_rejected``, logged), the settings in use stay and the parameters are set back to them. Lockstep
checks and designs on set, in the callback, as it plans inline: deterministic, and no deadline to miss.

With ``retune: apply`` a goal from rest also waits for the monitor's report of the move that just ended
(:class:`~flexaxis_planner.ros.retune_reports.ReportsDue`), then for the design that report brings, so that it
moves with the mode the report retuned even when it reaches the planner before the report does; at most
``retune_report_timeout_s`` after that move's end, and not while no report can come (event ``retune_report_late``).

After each move, at rest, the heartbeat drops the LP solver's workspace and hands malloc's free memory back
(:mod:`flexaxis_msgs_py.runtime.allocator`): the plan worker's arena would keep the largest programme's.

Planner, axis and monitor each name another publisher of their own topics (a second graph on the domain)
in an error status from their heartbeat (:mod:`flexaxis_msgs_py.runtime.one_graph`).

Bad goals and parameter changes are refused with a reason that is
logged and published on ``flexaxis/planner_status``; streaming goes on. Goals are
coalesced: the subscription only keeps the latest, the servo timer takes it (one goal per
servo period at most, latest wins), and superseded goals are counted in the heartbeat
(``goals_superseded``), so that no goal rate can starve the ticks.
"""

from __future__ import annotations

import multiprocessing
import os
import time
from concurrent.futures import Future, ProcessPoolExecutor, ThreadPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from flexaxis_msgs_py import qos, topics
from flexaxis_msgs_py.axis_declaration import AXIS_LIMITS_NAME, UNITS, AxisDeclaration, every_limit_beyond, limits_beyond
from flexaxis_msgs_py.cdr import encode_setpoint, header_stamp_ns
from flexaxis_msgs_py.checks import ContractError, brief
from flexaxis_msgs_py.convert import PathGoal, Report, goal_from_msg, reports_from_msg, reports_to_msg
from flexaxis_msgs_py.moves import MOVE_FINISHED, PLANNER_STATUS_NAME, MoveStart, path_extra_values
from flexaxis_msgs_py.path_bounds import goal_size_refusal
from flexaxis_msgs_py.runtime.allocator import Trimmer, malloc_trim
from flexaxis_msgs_py.runtime.backlog import BatchedSubscription
from flexaxis_msgs_py.runtime.one_graph import OwnTopicsGuard
from flexaxis_msgs_py.runtime.parameters import Config, ParameterSet, per_joint
from flexaxis_msgs_py.runtime.publish import GuardedPublisher, publish_values
from flexaxis_msgs_py.runtime.realtime import RealtimeSetup
from flexaxis_msgs_py.runtime.silence import BACK, SILENT, SilenceWatch
from flexaxis_msgs_py.runtime.spin import run_node
from flexaxis_msgs_py.runtime.throttled_log import ThrottledLog
from flexaxis_msgs_py.stamps import NS_PER_S
from flexaxis_msgs_py.trust import Endpoint, KnownParticipants, Throttle, full_node_name, publisher_refusal
from flexaxis_planner.bases.highs_lp import release_solver
from flexaxis_planner.bases.timed_path import PathPoints
from flexaxis_planner.filters.shapers import import_designs
from flexaxis_planner.laws import Motion, path_law_refusal
from flexaxis_planner.ros.outputs import ControllerOutputs
from flexaxis_planner.ros.overruns import TickLateness
from flexaxis_planner.ros.pacing import RealtimePacing, ServoClock, make_pacing
from flexaxis_planner.ros.plan_scheduler import (
    GIL_SWITCH_INTERVAL_S,
    PLANNING_SWITCH_INTERVAL_S,
    Announcement,
    PlanScheduler,
    ScheduledMove,
    SwitchInterval,
)
from flexaxis_planner.ros.planner_params import (
    MODE_PARAMS_HELP,
    PLANNER_PARAMS,
    build_streamer,
    check_planner_config,
    check_planner_settings,
    designs_for,
    joint_modes,
    joint_params,
    retune_changes,
    retune_settings,
    stroke_of,
)
from flexaxis_planner.ros.retune_reports import (
    REPORT_LATE_EVENT,
    MoveRecord,
    PlannedMove,
    Refusal,
    RefusalCounts,
    ReportsDue,
    decision_for_report,
    refusal_code,
    refusal_values,
    reset_changes,
    status_values,
    tunings_of,
)
from flexaxis_planner.ros.stream_input import FINISHED, GOALS, RESUMED, STALE, STARTED, Segment, StreamInput, limit_extras
from flexaxis_planner.safe_stream import SafeStream
from flexaxis_planner.streamer import PlanInfo, SetpointStreamer

__all__ = ["PlannerNode", "main", "move_tunings", "AXIS_SILENCE_S", "AXIS_CHECK_PERIOD_S", "PREEMPT_LEAD_TICKS", "GIL_SWITCH_INTERVAL_S",
           "PLANNING_SWITCH_INTERVAL_S"]

AXIS_SILENCE_S = 0.3
"""An axis that answered and then stays silent this long is reported lost."""
AXIS_CHECK_PERIOD_S = 0.05
"""How often the planner asks whether the axis is silent (a silence is reported within AXIS_SILENCE_S plus this,
unless the check itself runs late: the event then says by how much, ``check_late_s``)."""
PREEMPT_LEAD_TICKS = 20
"""A preempting goal takes effect this many ticks after it arrives, planned meanwhile off the tick path."""
JTC_LEAD_TICKS = 20
"""With the joint_trajectory output in realtime pacing, a move from rest begins this many ticks after its plan is
ready, and its trajectory is sent at once, stamped with that first tick: sent on the first tick itself, it would
reach the controller after it (by the planner's lateness and the transport's), which then holds the start for the
ticks it missed and takes the trajectory where it stands, a step."""
DESIGN_NICENESS = 19
"""The design process yields the CPU to the servo loop (a design is never due by a tick)."""
REPORT_SOURCE_CHECK_S = 0.1
"""A goal waiting for a move report asks this often whether one can come (the monitor alone on the topic)."""
TIMER_MARGIN_NS = 50_000
"""Realtime pacing: the first timer call is this much after its tick's due time (a call a little early still sends it)."""
REBASE_CONFIRM_S = 0.02
"""A hold the axis declares is believed only once it has answered setpoints this long after the planner last
moved or last started where the axis holds: an axis running behind declares holds of the stream it is still
working through (in lockstep, which sends nothing at rest: once it has answered every setpoint sent)."""


@dataclass
class _Design:
    """Realtime pacing: accepted parameters whose streamer the design worker builds, at rest at ``start``."""

    config: Config
    start: np.ndarray
    future: Future


def _design_streamer(config: Config, start: np.ndarray, designer: ProcessPoolExecutor,
                     switch: SwitchInterval) -> tuple[SetpointStreamer, float]:
    """In the design worker: the configuration's streamer, the law's filter designed (the rest was checked on set),
    and the seconds it took.

    The shapers are designed in another process (``designer``: an SI design holds the interpreter in long
    numerical calls, which would make the ticks late however often this thread hands it back), then taken
    here, so that building the streamer designs nothing. Should that process fail, the design is made here,
    the interpreter handed back to the tick path every PLANNING_SWITCH_INTERVAL_S meanwhile (``switch``).
    It reads only its arguments (``config`` is never changed in place: a change is a new dict)."""
    began = time.perf_counter()
    try:
        import_designs(designer.submit(designs_for, config, start).result())
    except (BrokenProcessPool, OSError, RuntimeError):
        pass  # designed below, in this process
    with switch.planning():
        return build_streamer(config, start=start), time.perf_counter() - began


def _same_value(a: Any, b: Any) -> bool:
    """Parameter values equal, a list and an array of the same numbers included."""
    if isinstance(a, (str, bytes)) or isinstance(b, (str, bytes)) or a is None or b is None:
        return a == b
    if np.ndim(a) or np.ndim(b) or not isinstance(a, (int, float)):
        try:
            return list(a) == list(b)
        except TypeError:
            return False
    return a == b


def _same_config(a: Config, b: Config) -> bool:
    return a.keys() == b.keys() and all(_same_value(a[k], b[k]) for k in a)


class PlannerNode(Node):
    """Streams setpoints of the configured law, paced by :mod:`~flexaxis_planner.ros.pacing` (module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("planner", **kwargs)
        self._throttled_log = ThrottledLog(self.get_logger())  # lines on paths hit at servo rate
        self.axis_declared: AxisDeclaration | None = None  # the axis's stroke and limits (flexaxis/axis_limits)
        self._limits_refused: str | None = None
        self._design_pool: ThreadPoolExecutor | None = None  # realtime: parameter designs off the tick path
        self.params = ParameterSet(PLANNER_PARAMS, check=self._check_config)
        self.params.on_accepted = self._on_params_accepted
        self.params.on_rejected = lambda reason: self._status("error", f"parameter change rejected: {reason}", event="parameter_rejected", reason=reason)
        self.config = self.params.declare(self, more=joint_params)
        self.realtime = RealtimeSetup(self.config, self.get_logger())
        self.joints = tuple(self.config["joints"])
        self.lockstep = self.config["pacing"] == "lockstep"
        self.streamer = build_streamer(self.config)
        self.safe = SafeStream(self.streamer, self.streamer.envelope)  # the last check before each setpoint is sent
        self._streamer_origin = 0  # node tick of the streamer's tick 0 (a new streamer restarts at 0)
        self._pending: Config | None = None  # lockstep: accepted while moving, applied at the next goal from rest
        self._design: _Design | None = None  # realtime: the latest accepted parameters, designed in the worker
        self.move_id = 0
        self.tick = 0  # setpoints sent so far
        self._latest_goal: bytes | None = None  # the goal's CDR bytes: decoded only once its size is checked
        self._planned_moves = MoveRecord()  # the moves planned here: only their reports may retune, once each
        self._reports_due = ReportsDue()  # retune apply: the report a goal from rest waits for
        self._report_source = Throttle(REPORT_SOURCE_CHECK_S)  # how often a waiting goal asks the graph
        self._no_report: str | None = None  # why no report can come (the last answer), or None
        self._known_participants = KnownParticipants()  # the monitor's, for its unnamed endpoints (trust)
        self._retune_refusals = RefusalCounts()
        self._refusal_log = Throttle(1.0)
        self._reject_log = Throttle(1.0)
        self._superseded_log = Throttle(1.0)
        self._goals_rejected_unlogged = 0
        self._nominal_modes = joint_modes(self.config)  # the modes a learned one stays near; ~/reset_modes returns to
        self._accepted_modes = self._nominal_modes  # the modes of the latest accepted parameters
        self._retuning = False  # a parameter change of our own retune (it leaves the nominal modes as they are)
        self.goals_superseded = 0  # goals replaced by a later one before a servo tick took them
        self._switch = SwitchInterval()  # lowered while a worker plans or designs
        self._trimmer = Trimmer(self._release_native)  # once after each move (heartbeat)
        self._planner_pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="preempt")
        # moves planned off the tick path; with a trajectory controller, in realtime, a move from rest begins
        # JTC_LEAD_TICKS after its plan is ready, its trajectory sent then (it arrives before its first tick)
        lead = JTC_LEAD_TICKS if "joint_trajectory" in self.config["outputs"] and self.config["pacing"] == "realtime" else 0
        self.plans = PlanScheduler(self._planner_pool.submit, self._switch, start_lead_ticks=lead)
        self._jtc_sent_for: int | None = None  # the move whose trajectory went out ahead of its first tick
        if not self.lockstep:  # its own thread: a design never delays a preemption's plan
            self._design_pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="design")
            self._designer = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"),
                                                 initializer=os.nice, initargs=(DESIGN_NICENESS,))
        self.servo_clock = ServoClock.at_rate(self.get_clock().now().nanoseconds, self.config["servo_rate_hz"])
        self.pacer = make_pacing(self.config["pacing"], self.servo_clock, int(self.config["lockstep_window"]), time.monotonic_ns())
        self.lateness = TickLateness(self.servo_clock.period_ns)  # counted against the realtime grid only
        self._counted_move: int | None = None  # move whose late ticks are being counted
        self._timer_started = False  # the realtime grid is anchored at the first timer call (below)

        servo_qos = qos.servo_qos(self.config["pacing"])
        self.setpoint_pub = GuardedPublisher(self.create_publisher(JointTrajectory, topics.SETPOINT, servo_qos), "setpoint")
        self.stream_setpoints = "flexaxis" in self.config["outputs"]
        self.outputs = ControllerOutputs(self, self.config, self.config["pacing"])
        self.status_pub = GuardedPublisher(self.create_publisher(DiagnosticArray, topics.PLANNER_STATUS, qos.LIVELY_STATUS_QOS), "status")
        owned = [p.publisher.topic_name for p in (self.setpoint_pub, self.status_pub, *self.outputs.publishers)]
        self.one_graph = OwnTopicsGuard(self, owned, DiagnosticArray,
                                        lambda change: self._status(change.level, change.message(), **change.values()))
        self.create_subscription(JointTrajectory, topics.GOAL, self._on_goal, qos.GOAL_QOS, raw=True)
        self._report_sub = self.create_subscription(DiagnosticArray, topics.MOVE_REPORT, self._on_move_report, qos.STATUS_QOS)
        self.create_service(Trigger, "~/reset_modes", self._on_reset_modes)
        self.create_subscription(DiagnosticArray, topics.AXIS_LIMITS, self._on_axis_declaration, qos.DECLARATION_QOS)
        self._progress_sub = None
        self.axis_watch = SilenceWatch(round(AXIS_SILENCE_S * NS_PER_S))
        self._answered = -1  # highest tick the encoder answered
        self._rebased_tick: int | None = None  # the tick the planner last started where the axis holds
        self._moved_tick: int | None = None  # the last tick a goal's move was streamed
        if self.lockstep:
            self.create_subscription(JointState, topics.JOINT_STATES, self._on_encoder, servo_qos, raw=True)
            self._progress_sub = self.create_subscription(
                JointState, topics.MONITOR_PROGRESS, self._on_monitor_progress, qos.PROGRESS_QOS, raw=True
            )
        else:  # realtime: the answers pace nothing, they only say the axis is there
            answers_qos = qos.monitoring_qos("realtime")
            self.answers_sub = BatchedSubscription(
                self, JointState, topics.JOINT_STATES, self._on_answer, answers_qos, qos.backlog_limit(answers_qos),
                on_error=lambda exc: self.get_logger().error(f"an encoder answer failed: {type(exc).__name__}: {exc}"))
        self.create_timer(self.servo_clock.period_ns / NS_PER_S, self._on_timer)
        self.create_timer(topics.HEARTBEAT_PERIOD_S, self._heartbeat)
        self.create_timer(AXIS_CHECK_PERIOD_S, self._check_axis)
        self._last_check_ns: int | None = None
        self.stream: StreamInput | None = None  # input: a command stream (ros/stream_input), else goals
        self._stream_sub: BatchedSubscription | None = None
        self._stream_config: Config | None = None  # the configuration the stream input was built for
        self._sync_input()
        self._status("warn" if self.realtime.report.warnings else "ok",
                     f"streaming {self.config['law']} at {self.config['servo_rate_hz']:g} Hz ({self.config['pacing']})",
                     event="started", **self.realtime.values())
        self.realtime.gc.started()

    # --- servo ticks --------------------------------------------------------------------
    def _emit(self, count: int) -> None:
        """Send the next ``count`` ticks, each stamped t0 + k·dt; in realtime pacing each tick's lateness is counted."""
        for _ in range(count):
            if self.stream is not None:  # input: a command stream, through its own last check
                position, velocity, acceleration = self._stream_tick()
            else:
                if self.plans.move is not None and self.plans.has_work(self.streamer.tick):
                    self._scheduled_plans()
                position, velocity, acceleration = self.safe.step()
                if self.streamer.is_moving:
                    self._moved_tick = self.tick
            stamp = self.servo_clock.stamp_ns(self.tick)
            if self.safe.trips:
                self._setpoint_withheld(stamp)
            if self.stream_setpoints:
                self.setpoint_pub.publish(encode_setpoint(stamp, self.joints, position, velocity, acceleration))
            self.outputs.tick(position)
            if self._timer_started and isinstance(self.pacer, RealtimePacing):
                self.lateness.sent(self.tick, time.monotonic_ns(), self.pacer.wall0_ns)
            self.tick += 1
            if self._counted_move is not None and self.stream is None and not self.streamer.is_moving:
                self._reports_due.ended(self._planned_moves.get(self._counted_move), time.monotonic_ns())
                self._move_finished()
        if count:
            self.realtime.gc.after_tick()

    def _setpoint_withheld(self, stamp_ns: int) -> None:
        """The last check withheld a setpoint (SafeStream): the axis is being stopped; say so, as an error."""
        for trip in self.safe.take_trips():
            message = f"setpoint withheld, the axis is stopped within its limits: {trip.reason}"
            self.get_logger().error(message)
            self._status("error", message, event="setpoint_withheld", reason=trip.reason,
                         setpoints_withheld=self.safe.trips_total)
        if self.streamer.motion is not None:  # a trajectory controller is sent the stop too
            self._jtc_move(self.streamer.motion, self.servo_clock.period_ns / NS_PER_S, stamp_ns)

    def _jtc_move(self, motion: Motion, from_s: float, stamp_ns: int) -> None:
        refused = self.outputs.move(motion, from_s, stamp_ns, self.streamer.envelope)
        if refused is not None:
            self.get_logger().error(refused)
            self._status("error", refused, event="trajectory_withheld", reason=refused)

    def _move_begins(self, move_id: int) -> None:
        """Late ticks count for ``move_id`` from now; a move still counting was preempted: it is finished."""
        if self._counted_move is not None:
            self._move_finished()
        self._reports_due.started()
        self.lateness.new_move()
        self._counted_move = move_id

    def _move_finished(self) -> None:
        """The ``move_finished`` event with the move's late ticks (:data:`~flexaxis_msgs_py.moves.OVERRUN_KEYS`)."""
        move_id, self._counted_move = self._counted_move, None
        counts = self.lateness.move
        level = "warn" if counts.overruns else "ok"
        self._status(level, f"move {move_id} finished, {counts.overruns} late tick(s)", event=MOVE_FINISHED,
                     finished_move_id=move_id, **counts.as_values())

    def _on_timer(self) -> None:
        now = time.monotonic_ns()
        if not self._timer_started and isinstance(self.pacer, RealtimePacing):
            # The grid in phase with the timer: the next tick due now (less a margin for a call a little
            # early), so a tick is late by how late its timer call is, and start-up's delay is no overrun.
            # Its stamp is now too: stamps from the node's construction would lag the clock by its start-up
            # (about 0.1 s), and a controller taking the stamps as times (JTC's header.stamp) would start late.
            period = self.servo_clock.period_ns
            self.pacer.wall0_ns = now - TIMER_MARGIN_NS - self.tick * period
            ros_now = self.get_clock().now().nanoseconds - (time.monotonic_ns() - now)  # the ROS time at `now`
            self.servo_clock = ServoClock(ros_now - TIMER_MARGIN_NS - self.tick * period, period)
        self._timer_started = True
        if self._design is not None:
            self._take_design()
        if self._stream_config is not self.config:
            self._sync_input()
        if self._latest_goal is not None and not self._waits_for_design() and not self._waits_for_report():
            # at most one goal per servo period
            msg, self._latest_goal = self._latest_goal, None
            self._handle_goal(msg)
        self._emit(self.pacer.on_timer(self.tick, time.monotonic_ns()))

    def _on_encoder(self, data: bytes) -> None:
        try:
            stamp = header_stamp_ns(data)
        except ContractError:
            return
        self._on_answer(data)
        self._emit(self.pacer.on_ack(stamp, self.tick, time.monotonic_ns()))

    def _on_answer(self, data: bytes) -> None:
        try:
            self._answered = max(self._answered, self.servo_clock.tick_of(header_stamp_ns(data)))
        except ContractError:
            return
        self._heard_axis(time.monotonic_ns())

    def _heard_axis(self, now: int) -> None:
        if self.axis_watch.heard(now) == BACK:
            self.get_logger().info("the axis answers again")
            self._status("ok", "the axis answers again", event="axis_back")

    def _check_axis(self) -> None:
        """An axis is silent when ticks it has not answered wait longer than AXIS_SILENCE_S."""
        self._start_where_the_axis_holds()
        now = time.monotonic_ns()
        previous, self._last_check_ns = self._last_check_ns, now
        if self.axis_watch.last_ns is not None and self._answered >= self.tick - 1:
            self._heard_axis(now)  # every tick sent is answered (lockstep held back by the monitor): not silent
        elif self.axis_watch.check(now) == SILENT:
            # how much later than its period this check ran (a starved process): the report's delay that is not
            # the silence rule's
            late_s = 0.0 if previous is None else max(0.0, (now - previous) / NS_PER_S - AXIS_CHECK_PERIOD_S)
            message = f"no encoder answer for {self.axis_watch.silent_for_s(now):.2f} s: the axis is gone or stalled"
            self.get_logger().error(message)
            self._status("error", message, event="axis_silent", check_late_s=round(late_s, 4))

    def _on_monitor_progress(self, data: bytes) -> None:
        try:
            stamp = header_stamp_ns(data)
        except ContractError:
            return
        self._emit(self.pacer.on_consumer_ack("monitor", stamp, self.tick, time.monotonic_ns()))

    def _heartbeat(self) -> None:
        if self._progress_sub is not None and self.count_publishers(topics.MONITOR_PROGRESS) == 0:
            self.pacer.forget("monitor")  # the monitor left: it holds nothing back
        if not self.streamer.is_moving:
            self.realtime.gc.between_moves()
        self._trimmer.idle(not self._in_motion(), self.move_id)
        self.one_graph.check()  # another node publishing this planner's topics: named in an error status
        level = "error" if self.axis_watch.silent or self.one_graph.watch.count else "warn" if self.setpoint_pub.dropped else "ok"
        values = {**publish_values([self.setpoint_pub, self.status_pub, *self.outputs.publishers]), **self.one_graph.values(),
                  "axis_silent": self.axis_watch.silent, "axis_heard": self.axis_watch.last_ns is not None,
                  "pacing": self.config["pacing"],
                  **self.lateness.total.as_values(), **self.realtime.values(),
                  "goals_superseded": self.goals_superseded, "setpoints_withheld": self.safe.trips_total,
                  **self._retune_refusals.as_values(), **(self.stream.values() if self.stream is not None else {"input": GOALS})}
        if self.outputs.publishers:  # the ros2_control controllers' side (the least matched of them)
            values["controller_subscribers"] = min(p.get_subscription_count() for p in self.outputs.publishers)
        if self.lockstep:
            values["waited_on_consumers"] = self.pacer.waited_on_consumers
        self._status(level, "moving" if self.streamer.is_moving else "idle", event="heartbeat", **values)

    @staticmethod
    def _release_native() -> None:
        """At rest after a move: the LP solver's workspace dropped and the plan worker's freed memory trimmed
        (runtime/allocator: without it the worker's arena keeps its high-water mark, the largest programme's)."""
        release_solver()
        malloc_trim()

    # --- the command-stream input (ros/stream_input) ---------------------------------------------
    def _in_motion(self) -> bool:
        return self.streamer.is_moving or self.plans.busy or (self.stream is not None and self.stream.moving)

    def _sync_input(self) -> None:
        """The input the configuration names, switched or rebuilt (new settings) only at rest, from where the
        output rests; one that cannot be built is refused (logged, in the status) and the input in use stays."""
        if self.stream is not None and self.stream.moving:
            return  # new settings apply once the segment is back at rest
        kind = self.config["input"]
        held = self.stream.held_position if self.stream is not None else np.asarray(self.streamer.goal, dtype=float)
        if kind == GOALS:
            self._stream_config = self.config
            if self.stream is not None:
                self.stream = None
                self._replace_streamer(self.config, start=held)
                self.safe.held_at(held)
                self._status("ok", "input: goals", event="input_changed", input=GOALS)
            return
        if self.plans.busy or self.streamer.is_moving:
            return  # a goal's move first (a change of input while it runs is refused: _check_config)
        self._stream_config = self.config
        try:
            stream = StreamInput(kind, self.joints, build_streamer(self.config, start=held), held,
                                 self.config["stream_timeout_s"])
        except ValueError as exc:
            reason = brief(str(exc))
            self.get_logger().error(f"command stream not used: {reason}")
            self._status("error", f"command stream not used: {reason}", event="input_refused", reason=reason)
            return
        was = None if self.stream is None else self.stream.kind
        self.stream = stream
        if was != kind:
            if self._stream_sub is not None:
                self.destroy_subscription(self._stream_sub.subscription)
            msg_type = Float64MultiArray if kind == "stream_forward_command" else JointTrajectory
            self._stream_sub = BatchedSubscription(
                self, msg_type, self.config["stream_topic"], self._on_stream_command, qos.COMMAND_STREAM_QOS,
                qos.backlog_limit(qos.COMMAND_STREAM_QOS), raw=False,
                on_error=lambda exc: self.get_logger().error(f"a stream command failed: {type(exc).__name__}: {exc}"))
            self._status("ok", f"input: {kind} on {self.config['stream_topic']}", event="input_changed", input=kind)

    def _on_stream_command(self, msg: Any) -> None:
        """A command of the stream: kept for the next tick (bounded work), or refused (counted, logged throttled)."""
        if self.stream is None:
            return
        refused = self.stream.offer(msg)
        if refused is not None:
            self._throttled_log.warning("stream", f"stream command refused ({refused[0]}): {refused[1]}; "
                                        f"refused so far: {self.stream.refused}")

    def _stream_tick(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One tick of the stream input: its setpoint, its withheld setpoints and its segments as moves."""
        assert self.stream is not None
        setpoint, events, segment = self.stream.step(self.tick)
        for trip in self.stream.safe.take_trips():
            message = f"setpoint withheld, the axis is stopped within its limits: {trip.reason}"
            self.get_logger().error(message)
            self._status("error", message, event="setpoint_withheld", reason=trip.reason,
                         setpoints_withheld=self.stream.safe.trips_total)
        for event in events:
            if event == STARTED:
                self.move_id += 1
                self._move_begins(self.move_id)
            elif event == FINISHED and segment is not None:
                self._announce_segment(segment)
                self._move_finished()
            elif event == STALE:
                self._status("warn", f"command stream stale: no command for {self.config['stream_timeout_s']:g} s; "
                             "holding the last one", event="stream_stale", **self.stream.values())
            elif event == RESUMED:
                self._status("ok", "command stream resumed", event="stream_resumed", **self.stream.values())
        return setpoint

    def _announce_segment(self, segment: Segment) -> None:
        """A stream segment back at rest, as a move: its move_started (start on its first setpoint off rest)."""
        assert self.stream is not None
        start_ns = self.servo_clock.stamp_ns(segment.start_tick)
        duration = (segment.end_tick - segment.start_tick) * self.servo_clock.period_ns / NS_PER_S
        tunings = move_tunings(self.stream.metadata, len(self.joints))
        first = tunings[0][0] if tunings and tunings[0] else (float("nan"), float("nan"))
        move = MoveStart(self.move_id, self.config["law"], start_ns, duration, self.joints, segment.targets,
                         self.config["case"], frequency_hz=first[0], damping_ratio=first[1], joint_tunings=tunings,
                         extra={**limit_extras(self.config, self.joints), "input": self.stream.kind})
        self.status_pub.publish(reports_to_msg([move.to_report()], start_ns))
        self.get_logger().info(f"move {self.move_id}: stream segment to {[round(float(x), 6) for x in segment.targets]} m, "
                               f"{duration:.4f} s")

    # --- goals ----------------------------------------------------------------------------
    def _on_goal(self, data: bytes) -> None:
        """Keep the latest goal (its bytes) for the next servo tick; one not taken yet is superseded (counted)."""
        if self._latest_goal is not None:
            self.goals_superseded += 1
            if self._superseded_log.due(time.monotonic_ns()):  # not rclpy's throttle: it inspects frames every call
                self.get_logger().warning(f"{self.goals_superseded} goal(s) superseded by later ones before they were taken")
        self._latest_goal = data

    def _handle_goal(self, data: bytes) -> None:
        try:  # echoed in the answer so a client can match it (the header comes first: read before decoding)
            goal_stamp = header_stamp_ns(data)
        except ContractError:
            goal_stamp = 0
        try:
            if self.stream is not None:
                raise ValueError(f"input is {self.stream.kind}: goals are refused while the planner takes a command "
                                 "stream (set input to goals, at rest)")
            too_large = goal_size_refusal(len(data), len(self.joints))
            if too_large is not None:
                raise ValueError(too_large)
            try:
                msg = deserialize_message(data, JointTrajectory)
            except Exception as exc:  # rclpy raises its own types for malformed CDR
                raise ValueError(f"goal message could not be decoded: {type(exc).__name__}") from None
            goal = goal_from_msg(msg, expected_joints=self.joints)
            beyond = self._beyond_axis(self.config)
            if beyond is not None:
                raise ValueError(f"{beyond}; set it within the axis's declaration")
            targets = self._path_of(goal) if isinstance(goal, PathGoal) else self._targets_of(goal.joint_names, goal.positions)
            if self.lockstep and self.setpoint_pub.get_subscription_count() == 0:
                raise ValueError("pacing is lockstep but no axis subscribes to the setpoints")
            if self.plans.busy:  # one is being planned: this goal follows it (latest wins)
                self._queue_goal(targets, goal_stamp)
                return
            if self._pending is not None and not self.streamer.is_moving:
                self.config, self._pending = self._pending, None
                self._replace_streamer(self.config)
            released = self._start_goal(targets, goal_stamp)
        except ValueError as exc:  # ContractError included
            self._reject_goal(str(exc), goal_stamp)
            return
        self._emit(released)

    def _targets_of(self, names: tuple[str, ...], positions: np.ndarray) -> np.ndarray:
        """A point goal's targets for every joint (the joints it does not name keep theirs), inside the stroke."""
        targets = np.array(self.streamer.goal, dtype=float)
        for name, value in zip(names, positions):
            targets[self.joints.index(name)] = value
        low, high = stroke_of(self.config, self.joints)
        for j, name in enumerate(self.joints):
            if not low[j] <= targets[j] <= high[j]:
                raise ValueError(
                    f"target of joint {name!r} is {targets[j]:g} m, outside the stroke [{low[j]:g}, {high[j]:g}] m"
                )
        return targets

    def _path_of(self, goal: PathGoal) -> PathPoints:
        """A timed path's points in the node's joint order; a law that cannot shape it is refused at once
        (its points, the stroke and the limits are checked when it is planned, naming the point at fault)."""
        moving = self.streamer.is_moving or self.plans.busy  # a replacement keeps the move's law, else the next one's
        refusal = path_law_refusal(self.streamer.law if moving else self.upcoming_config["law"])
        if refusal is not None:
            raise ValueError(refusal)
        order = [goal.joint_names.index(j) for j in self.joints]
        fields = [None if f is None else f[:, order] for f in (goal.velocities, goal.accelerations)]
        return PathPoints(goal.times_s, goal.positions[:, order], *fields)

    def _start_goal(self, goal: np.ndarray | PathPoints, goal_stamp: int) -> int:
        """Plan a goal (a point goal's targets or a timed path) off the tick path (a preemption when there is time;
        realtime, from rest), else at once; returns ticks to release."""
        path = goal if isinstance(goal, PathPoints) else None
        targets = path.end if path is not None else goal
        deviation_m = float(self.config["max_path_deviation"])
        if self.streamer.is_moving:
            at_tick = self.streamer.tick + PREEMPT_LEAD_TICKS
            preemption = (self.streamer.preemption(targets, at_tick) if path is None
                          else self.streamer.path_preemption(path, at_tick, deviation_m))
            if preemption is not None:
                self.move_id += 1
                self.plans.preempt(preemption, self.streamer.law, ScheduledMove(self.move_id, targets, goal_stamp, at_tick))
                return 0
        elif isinstance(self.pacer, RealtimePacing):  # lockstep plans a move from rest inline: deterministic
            start = self.streamer.start_request(targets) if path is None else self.streamer.path_start(path, deviation_m)
            if start is not None:
                self.move_id += 1
                self.plans.start(start, ScheduledMove(self.move_id, targets, goal_stamp, None))
                return 0
        info = self.streamer.set_goal(targets) if path is None else self.streamer.set_path(path, deviation_m)
        self.move_id += 1
        return self._begin(self.move_id, info, targets, goal_stamp)

    def _begin(self, move_id: int, info: PlanInfo, targets: np.ndarray, goal_stamp: int) -> int:
        """A move planned from rest begins (announced, counted, paced); returns ticks to release."""
        self._move_begins(move_id)
        self._announce(move_id, info, targets, goal_stamp, max(info.start_tick, self.streamer.tick), self.streamer.motion)
        end_tick = self._streamer_origin + info.end_tick
        return self.pacer.on_move(end_tick, self.config["lockstep_hold_s"], self.tick, time.monotonic_ns())

    def _reject_goal(self, reason: str, goal_stamp: int) -> None:
        """Every rejection is published (the goal's stamp echoed); the log says at most one a second, with the
        count since (a log line costs about 2 ms of the tick path: rclpy inspects the caller's frames)."""
        reason = brief(reason)
        self._goals_rejected_unlogged += 1
        if self._reject_log.due(time.monotonic_ns()):
            more = self._goals_rejected_unlogged - 1
            self.get_logger().warning(f"goal rejected: {reason}" + (f" (and {more} more since the last line)" if more else ""))
            self._goals_rejected_unlogged = 0
        self._status("error", f"goal rejected: {reason}", event="goal_rejected", reason=reason, goal_stamp_ns=goal_stamp)

    def _announce(self, move_id: int, info: PlanInfo, targets: np.ndarray, goal_stamp: int, first: int,
                  motion: Motion | None = None) -> None:
        """Publish the move_started event of a move whose first new sample is streamer tick ``first``
        (and the move, from that tick, to a trajectory controller)."""
        start_ns = self.servo_clock.stamp_ns(self._streamer_origin + first)
        duration = info.duration_s - (first - info.start_tick) * self.servo_clock.period_ns / NS_PER_S
        if motion is not None and not (self._jtc_sent_for == move_id and first == info.start_tick):
            self._jtc_move(motion, info.duration_s - duration, start_ns)  # (a move begun on its lead was sent then)
        tunings = move_tunings(info.metadata, len(self.joints))
        first = tunings[0][0] if tunings and tunings[0] else (float("nan"), float("nan"))
        extra: dict[str, str | float | int] = {
            name: ",".join(repr(float(v)) for v in per_joint(self.config[name], self.joints, name))
            for name in ("max_velocity", "max_acceleration", "max_jerk")
        }
        path = info.metadata.get("timed_path")
        if path is not None:
            extra.update(path_extra_values(path["points"], path["deviation_m"], path["deviation_joint_space_m"],
                                           max(path["points_passed_m"]), path["added_s"], path["mean_delay_s"]))
        move = MoveStart(
            move_id, self.config["law"], start_ns, duration, self.joints, targets, self.config["case"],
            frequency_hz=first[0], damping_ratio=first[1], joint_tunings=tunings, extra=extra,
        )
        self._planned_moves.add(PlannedMove(move_id, start_ns, tunings_of(tunings, len(self.joints)),
                                            tuple(s.mode for s in retune_settings(self.config))))
        report = move.to_report()
        self.status_pub.publish(reports_to_msg([replace(report, values={**report.values, "goal_stamp_ns": goal_stamp})], start_ns))
        what = f"timed path of {path['points']} points" if path is not None else "move"
        self.get_logger().info(f"{what} {move_id}: {self.config['law']} to {[round(float(x), 6) for x in targets]} m, "
                               f"T_f = {duration:.4f} s")

    # --- plans made off the tick path (ros/plan_scheduler) ------------------------------------------
    def _scheduled_plans(self) -> None:
        """On the tick path while a plan is in flight: a preemption announced once its plan is ready, any plan
        installed on its tick."""
        ready = self.plans.announcement()
        if ready is not None:
            self._announce_preemption(ready)
        early = self.plans.start_announcement(self.streamer.tick)
        if early is not None and early[0].samples is not None and self.plans.move is not None:
            planned, first = early
            self._jtc_sent_for = self.plans.move.move_id
            self._jtc_move(planned.motion, 0.0, self.servo_clock.stamp_ns(self._streamer_origin + first))
        if self.plans.due(self.streamer.tick):
            self._take_plan()

    def _announce_preemption(self, ready: Announcement) -> None:
        move = ready.move
        assert move.at_tick is not None
        self._announce(move.move_id, ready.info, move.targets, move.goal_stamp, move.at_tick, ready.motion)

    def _take_plan(self) -> None:
        """Begin the planned move (a preemption waits for its plan only if the plan is late), then plan the goal
        queued behind it."""
        taken = self.plans.take()
        move = taken.move
        if taken.announcement is not None:
            self._announce_preemption(taken.announcement)
        try:
            if taken.error is not None:
                raise taken.error
            if move.at_tick is None:
                self._begin(move.move_id, self.streamer.start(taken.planned), move.targets, move.goal_stamp)
            else:
                info = self.streamer.install(taken.planned)
                self._move_begins(move.move_id)
                self.pacer.on_move(self._streamer_origin + info.end_tick, self.config["lockstep_hold_s"], self.tick,
                                   time.monotonic_ns())
        except ValueError as exc:
            if self._jtc_sent_for == move.move_id:  # its trajectory went out ahead: the controller holds instead
                self.outputs.hold(self.safe.last[0], self.servo_clock.stamp_ns(self._streamer_origin + self.streamer.tick))
            self._reject_goal(str(exc), move.goal_stamp)
        queued = self.plans.take_queued()
        if queued is not None:
            try:
                self._start_goal(*queued)
            except ValueError as exc:
                self._reject_goal(str(exc), queued[1])

    def _queue_goal(self, targets: np.ndarray | PathPoints, goal_stamp: int) -> None:
        superseded = self.plans.queue(targets, goal_stamp)
        if superseded is not None:
            self._reject_goal("superseded by a later goal before it took effect", superseded)

    def close(self) -> None:
        """Stop the planning and design workers (run_node calls this on shutdown)."""
        self._planner_pool.shutdown(wait=False, cancel_futures=True)
        if self._design_pool is not None:
            self._design_pool.shutdown(wait=False, cancel_futures=True)
            self._designer.shutdown(wait=False, cancel_futures=True)
        self.realtime.gc.stop()

    # --- retune from the monitor's reports ----------------------------------------------------
    def _on_move_report(self, msg: DiagnosticArray) -> None:
        """Each report of a retuning joint: only from the paired monitor, of a move planned here, once
        (``ros/retune_reports``); decide, apply through set_joint_mode, say it; every refusal counted."""
        started = time.perf_counter()
        settings = retune_settings(self.config)
        if all(s.mode == "off" for s in settings):
            return
        monitor = full_node_name(settings[0].monitor_node, self.get_namespace())
        publishers = self._report_publishers()
        not_monitor = publisher_refusal(publishers, monitor, self._known_participants, self._report_sub.get_publisher_count())
        if not_monitor is not None:  # one refusal per message: nothing in it is read
            self._refuse(Refusal("publisher", f"move report not from {monitor}: {not_monitor}"), started)
            return
        try:
            reports = reports_from_msg(msg)
        except ContractError as exc:
            self._throttled_log.warning("report", f"move report not used: {brief(str(exc))}")
            return
        for report in reports:
            started = time.perf_counter()
            try:
                found = decision_for_report(self.config, report, self._planned_moves, self._nominal_modes)
                if found is None:
                    continue
                if isinstance(found, Refusal):
                    self._refuse(found, started)
                    continue
                decision, values = found
                refused = None
                if decision.changes:
                    refused = self.set_joint_mode(decision.joint, *decision.proposed,
                                                  position_m=values.get("target_m"))
                self._reports_due.heard(values.get("move_id"), self.joints.index(decision.joint))
            except (ValueError, TypeError, KeyError) as exc:  # a malformed report, a configuration it does not fit
                reason = brief(str(exc))
                self.get_logger().warning(f"move report of {report.hardware_id!r} not used for retune: {reason}")
                self._status("warn", f"move report not used for retune: {reason}", event="retune",
                             joint=report.hardware_id, decision="refused", reason=reason)
                continue
            code = refusal_code(decision)
            if code is not None:
                self._retune_refusals.count(code)
            text = decision.status_text() if refused is None else f"retune {decision.joint}: the change was refused: {refused}"
            level = "ok" if decision.action in ("applied", "advised") and refused is None else "warn"
            if level == "ok":
                self.get_logger().info(text)
            else:
                self.get_logger().warning(text)
            self._status(level, text, **status_values(decision, values, time.perf_counter() - started),
                         **({"set_refused": refused} if refused else {}))

    def _report_publishers(self) -> list[Endpoint]:
        """The publishers of flexaxis/move_report as the graph names them."""
        return [Endpoint(i.node_name, i.node_namespace, tuple(i.endpoint_gid))
                for i in self.get_publishers_info_by_topic(self.resolve_topic_name(topics.MOVE_REPORT))]

    def _refuse(self, refusal: Refusal, started: float) -> None:
        """A report not used: counted by reason, logged (throttled), named in a ``retune`` status."""
        self._retune_refusals.count(refusal.code)
        text = brief(f"move report refused ({refusal.code}): {refusal.reason}")
        if self._refusal_log.due(time.monotonic_ns()):
            self.get_logger().warning(text)
        self._status("warn", text, **refusal_values(refusal, time.perf_counter() - started))

    # --- parameters and status ---------------------------------------------------------------
    def set_joint_mode(self, joint: str, frequency_hz: float, damping_ratio: float,
                       position_m: float | None = None) -> str | None:
        """Set joint ``joint``'s first mode (or, with a mode_table, its entry nearest ``position_m``).

        The one way to retune: the node sets its own parameters (``retune_changes``), atomically,
        so the change is validated, refused, logged and reported exactly as an outside
        ``ros2 param set``, and applies from the next move. Returns the refusal's reason, or None.
        """
        try:
            changes = retune_changes(self.config, joint, frequency_hz, damping_ratio, position_m)
        except ValueError as exc:
            reason = brief(str(exc))
            self.get_logger().warning(f"mode change refused: {reason}")
            self._status("error", f"parameter change rejected: {reason}", event="parameter_rejected", reason=reason)
            return reason
        return self._set_own_modes(changes)

    def _set_own_modes(self, changes: dict[str, Any]) -> str | None:
        """Set mode parameters as a retune (the nominal modes stay); the refusal's reason, or None."""
        from rclpy.parameter import Parameter

        self._retuning = True
        try:
            result = self.set_parameters_atomically([Parameter(k, value=v) for k, v in changes.items()])
        finally:
            self._retuning = False
        return None if result.successful else result.reason

    def _on_reset_modes(self, _request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        """``~/reset_modes``: every joint's modes back to the nominal ones (from the next move)."""
        refused = self._set_own_modes(reset_changes(self.config, self._nominal_modes))
        response.success = refused is None
        response.message = "modes reset to nominal" if refused is None else f"modes not reset: {refused}"
        self._status("ok" if refused is None else "error", response.message, event="modes_reset",
                     **({"reason": refused} if refused else {}))
        return response

    def _check_config(self, config: Config) -> None:
        """At start and in lockstep every rule, the design included; in realtime the rules that take no time
        (the design follows in the design worker: :meth:`_on_params_accepted`)."""
        (check_planner_config if self._design_pool is None else check_planner_settings)(config)
        self._check_beyond_axis(config)
        current = getattr(self, "config", None)
        if current is not None and config["input"] != current["input"] and self._in_motion():
            raise ValueError(f"input can change only at rest, from {current['input']!r} to {config['input']!r}: "
                             "the axis is moving")

    def _on_params_accepted(self, candidate: Config) -> None:
        modes = joint_modes(candidate)
        if not self._retuning and modes != self._accepted_modes:  # an operator's new modes: the nominal ones now
            self._nominal_modes = modes
        self._accepted_modes = modes
        if self._design_pool is not None:
            self._design_off_path(candidate)
        elif self.streamer.is_moving or self.plans.busy:
            self._pending = candidate
            self._status("ok", "parameters accepted; they apply from the next move", event="parameters_pending")
        else:
            self.config = candidate
            self._replace_streamer(candidate)
            self._status("ok", "parameters accepted", event="parameters_applied")

    # --- parameter designs off the tick path (realtime pacing) ---------------------------------
    def _design_off_path(self, candidate: Config) -> None:
        """Realtime: the accepted parameters' streamer is built (its filter designed) in the design worker;
        the latest change replaces one still designing. A change back to the settings in use cancels it."""
        if _same_config(candidate, self.config):
            self._design = None  # e.g. the values restored after a refused design
            return
        self._submit_design(candidate)
        self._status("ok", "parameters accepted; designed off the tick path, they apply from the next move",
                     event="parameters_pending")

    def _submit_design(self, config: Config) -> None:
        assert self._design_pool is not None
        start = self.streamer.goal  # where the streamer rests once the move in progress, if any, ends
        self._design = _Design(config, start, self._design_pool.submit(_design_streamer, config, start, self._designer,
                                                                       self._switch))

    @property
    def upcoming_config(self) -> Config:
        """The settings of the next move from rest: the latest accepted, applied or not yet."""
        return self._design.config if self._design is not None else self._pending or self.config

    def _waits_for_design(self) -> bool:
        """A goal from rest waits while the settings it is to use are designed (a preemption does not: the
        move it preempts keeps its settings)."""
        return self._design is not None and not self.streamer.is_moving and not self.plans.busy

    def _waits_for_report(self) -> bool:
        """Retune apply: a goal from rest waits for the report of the move that just ended (``ReportsDue``), at
        most ``retune_report_timeout_s``; going without it is said (event ``retune_report_late``)."""
        if self._reports_due.awaited is None or self.streamer.is_moving or self.plans.busy:
            return False
        settings = retune_settings(self.config)
        now = time.monotonic_ns()
        if self._report_source.due(now):  # a graph query: not on every tick of the wait
            monitor = full_node_name(settings[0].monitor_node, self.get_namespace())
            self._no_report = publisher_refusal(self._report_publishers(), monitor, self._known_participants)
        verdict = self._reports_due.wait(now, settings, self._no_report)
        if verdict.late:
            self.get_logger().warning(verdict.late)
            self._status("warn", verdict.late, event=REPORT_LATE_EVENT, reported_move_id=verdict.move_id,
                         waited_s=verdict.waited_s)
        return verdict.hold

    def _take_design(self) -> None:
        """On the tick path: apply a finished design once idle (from where the streamer rests), or refuse it."""
        design = self._design
        assert design is not None
        if not design.future.done() or self.streamer.is_moving or self.plans.busy:
            return
        self._design = None
        try:
            streamer, design_s = design.future.result()
        except Exception as exc:  # ValueError names the parameter; anything else is a combination the core cannot use
            reason = brief(str(exc) if isinstance(exc, ValueError) else
                           f"this combination of parameters cannot be used ({type(exc).__name__}: {exc})")
            self._refuse_design(design.config, reason)
            return
        if not np.array_equal(design.start, self.streamer.goal):  # designed before the last move ended elsewhere
            self._submit_design(design.config)
            return
        self.config = design.config
        self._use_streamer(streamer)
        self._status("ok", f"parameters applied (designed off the tick path in {design_s:.3f} s)",
                     event="parameters_applied", design_s=design_s)

    def _refuse_design(self, refused: Config, reason: str) -> None:
        """The design failed: say so, keep the settings in use and put the parameters back to them."""
        from rclpy.parameter import Parameter

        self.params.rejections.append(reason)
        self.get_logger().warning(f"parameter change rejected: {reason}")
        self._status("error", f"parameter change rejected: {reason}", event="parameter_rejected", reason=reason)
        restore = [Parameter(name, value=self.config[name]) for name in refused
                   if self.config.get(name) is not None and not _same_value(refused[name], self.config[name])]
        if restore:
            self.set_parameters(restore)  # back through the checks: the settings in use pass, nothing is designed

    def _replace_streamer(self, config: Config, start: np.ndarray | None = None) -> None:
        """A streamer for ``config``, at rest at ``start`` (default: where the current one holds; only while idle)."""
        self._use_streamer(build_streamer(config, start=self.streamer.goal if start is None else start))

    def _use_streamer(self, streamer: SetpointStreamer) -> None:
        """Stream from ``streamer`` (at rest where the current one holds) from this tick on, behind the last check."""
        self.streamer = streamer
        self.safe.streamer, self.safe.envelope = streamer, streamer.envelope
        self._streamer_origin = self.tick

    # --- the axis's declaration: its limits, where it holds --------------------------------------
    def _on_axis_declaration(self, msg: DiagnosticArray) -> None:
        """The axis's stroke and limits (latched): a configuration beyond them is refused, at once and on every change."""
        try:
            found = [AxisDeclaration.from_report(r) for r in reports_from_msg(msg) if r.name == AXIS_LIMITS_NAME]
        except ContractError as exc:
            self._throttled_log.warning("declaration", f"axis declaration not used: {brief(str(exc))}")
            return
        if not found:
            return
        self.axis_declared = found[-1]
        beyond = self._beyond_axis(self.config)
        if beyond is not None and beyond != self._limits_refused:
            self.get_logger().error(f"limits refused: {beyond}")
            self._status("error", f"limits refused: {beyond}", event="limits_refused", reason=beyond)
        self._limits_refused = beyond

    def _beyond_axis(self, config: Config) -> str | None:
        """The first stroke end or limit of ``config`` beyond the axis's declaration (one line), or None."""
        if self.axis_declared is None:
            return None
        values = {name: per_joint(config[name], self.joints, name) for name in UNITS}
        return limits_beyond(self.axis_declared, self.joints, values)

    def _check_beyond_axis(self, config: Config) -> None:
        """A parameter change setting a stroke end or limit beyond the axis's declaration is refused (one line)."""
        if self.axis_declared is None:
            return
        values = {name: per_joint(config[name], self.joints, name) for name in UNITS}
        for name, line in every_limit_beyond(self.axis_declared, self.joints, values):
            if name not in self.config or config[name] != self.config[name]:  # a change beyond it (not one left over)
                raise ValueError(line)

    def _start_where_the_axis_holds(self) -> None:
        """Idle, and the axis holds elsewhere (a restarted planner, a stream it refused): the streamer starts there.
        Only a hold the axis declared after answering what the planner sent since it last moved or last started
        there (:meth:`_hold_is_current`): a hold declared while it still worked through the stream before (an axis
        seconds behind) is not the one it keeps, and following it would step the setpoints between two holds."""
        declared = self.axis_declared
        if self.stream is not None:  # a stream starts where the planner holds (README, "Command streams")
            return
        if not self._hold_is_current():
            return
        if declared is None or declared.held_position is None or self.streamer.is_moving or self.plans.busy \
                or self._latest_goal is not None or not set(self.joints) <= set(declared.joints):
            return
        held = np.array([declared.held_position[declared.joints.index(j)] for j in self.joints])
        if np.array_equal(held, np.asarray(self.streamer.goal, dtype=float)):
            return
        try:
            self._replace_streamer(self.config, start=held)
        except ValueError as exc:
            self._throttled_log.error("start_at_axis", f"cannot start where the axis holds: {brief(str(exc))}")
            return
        self.safe.held_at(held)  # the last check continues from where the axis is, not from the setpoints it refused
        self._rebased_tick = self.tick
        message = f"the axis holds at {[round(float(x), 9) for x in held]} m: streaming from there"
        self.get_logger().warning(message)
        self._status("warn", message, event="start_at_axis")

    def _hold_is_current(self) -> bool:
        """The axis has answered :data:`REBASE_CONFIRM_S` of setpoints sent after the planner last moved or last
        started where it holds (in lockstep: every setpoint sent, as nothing more is sent at rest); a planner
        that has done neither yet (a restarted one) takes the hold at once."""
        since = max((t for t in (self._rebased_tick, self._moved_tick) if t is not None), default=None)
        if since is None:
            return True
        wanted = since + self.servo_clock.ticks_in(REBASE_CONFIRM_S)
        if self.lockstep:
            wanted = min(wanted, self.tick - 1)
        return self._answered >= wanted

    def _status(self, level: str, message: str, **values: Any) -> None:
        values = {
            "law": self.config["law"],
            "moving": bool(getattr(self, "streamer", None) and self.streamer.is_moving)
            or bool(getattr(self, "stream", None) and self.stream.moving),
            "tick": getattr(self, "tick", 0),
            "move_id": getattr(self, "move_id", 0),
            "setpoint_subscribers": self.setpoint_pub.get_subscription_count() if hasattr(self, "setpoint_pub") else 0,
            **values,
        }
        self.status_pub.publish(reports_to_msg([Report(PLANNER_STATUS_NAME, message, level, "", values)]))


def move_tunings(metadata: dict[str, Any], joints_count: int) -> tuple[tuple[tuple[float, float], ...], ...]:
    """Every joint's tuned modes (frequency_hz, damping_ratio) from a motion's metadata."""
    if "joint_modes" in metadata:
        return tuple(tuple((float(f), float(z)) for f, z in modes) for modes in metadata["joint_modes"])
    shared = tuple((float(f), float(z)) for f, z in metadata.get("modes", ()))
    return (shared,) * joints_count if shared else ()


def main(argv: list[str] | None = None) -> int:
    return run_node(PlannerNode, prog="planner", description="flexaxis planner: shaped or jerk-limited setpoints at servo rate", argv=argv,
                    parameters=PLANNER_PARAMS + MODE_PARAMS_HELP)


if __name__ == "__main__":
    import sys

    sys.exit(main())
