"""The monitor's measurement, fed message by message (pure, no ROS): one core for the node and ``analyze``.

:class:`MonitorCore` takes the recorded bytes of the servo streams (setpoints, and the measured
positions: the flexaxis encoder or load stream, or any JointState named by ``feedback_topic``,
resampled onto the setpoint stamps by :class:`~flexaxis_sim.measure.feedback.FeedbackResampler`),
the planner's events and the axis's, and returns the moves they finish
(:class:`~flexaxis_sim.measure.move_tracker.MoveResult`). It decodes the streams, counts their
losses (:class:`~flexaxis_sim.measure.stream_check.StreamCheck`), passes the planner's events
through :class:`~flexaxis_sim.measure.planner_events.PlannerEventGate` (the publisher check, which
needs the graph, is the node's: it hands its verdict in) and cuts the moves with
:class:`~flexaxis_sim.measure.move_tracker.MoveTracker`.

The monitor node feeds it from its subscriptions, ``flexaxis analyze`` from the bag in file order
(the order the monitor handled the messages: it records a message, then hands it over, with the
message's log time as its arrival), so both give the same moves by construction, the axis gone
included: measurements silent for :data:`MEASURE_SILENCE_S` of arrivals while setpoints still arrive
close the open move with what came (:meth:`MonitorCore.take_silence` says when). What the node needs to say about a message it could not use
goes to ``on_problem(kind, error)`` (kinds: :data:`PROBLEM_KINDS`); the core counts them too.

:class:`MonitorSettings` is what the measurement depends on, checked once; the monitor records it
in its bag (:meth:`MonitorSettings.recorded`, custom data ``monitor.<name>``) so ``analyze`` feeds
the core the same way.
"""

from __future__ import annotations

from collections import Counter, deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

from flexaxis_msgs_py.cdr import decode_joint_state, decode_setpoint
from flexaxis_msgs_py.checks import ContractError, brief, require_choice, require_positive
from flexaxis_msgs_py.convert import EncoderSample, Report, Setpoint
from flexaxis_msgs_py.moves import MOVE_FINISHED, OVERRUN_KEYS, MoveStart, move_start_from_report
from flexaxis_msgs_py.pacing import PACINGS
from flexaxis_msgs_py.runtime.silence import SILENT, SilenceWatch
from flexaxis_sim.measure.feedback import FeedbackResampler
from flexaxis_sim.measure.move_tracker import MoveResult, MoveTracker, late_grace_for
from flexaxis_sim.measure.planner_events import PlannerEventGate
from flexaxis_sim.measure.stream_check import StreamCheck

__all__ = ["MEASURES", "MEASURE_SILENCE_S", "MonitorCore", "MonitorSettings", "PROBLEM_KINDS", "Silence", "parse_joints"]

MEASURES = ("load", "encoder")
PROBLEM_KINDS = ("setpoint", "measured", "feedback", "planner_status_undecodable", "planner_status", "axis_status",
                 "move")
"""What ``on_problem`` names: an undecodable setpoint, flexaxis measurement or feedback JointState; a planner
status that does not decode, or whose move event breaks the contract; an axis status without its facts; a
move whose samples the metrics refuse."""
RECORDED = ("kv", "settle_s", "band_m", "measure", "pacing", "servo_rate_hz", "feedback_topic", "joints")
"""The settings a bag records, in this order (``nodes/monitor_params.RECORDED_SETTINGS``)."""
MEASURE_SILENCE_S = {"realtime": 0.3, "lockstep": 10.0}
"""Measurements silent this long (between arrivals) while setpoints still arrive: the axis is gone, the open
move is reported. Lockstep waits longer: there a starved axis only slows the loop down (the planner nudges a
stalled loop every 0.2 s), and a move closed early would differ from run to run; beside two CPU hogs and the
demo's three graphs an axis went 3.1 s without an answer and was alive."""


@dataclass(frozen=True)
class Silence:
    """The measurements fell silent: for how long at the setpoint that noticed it, and the move reported for it."""

    silent_s: float
    move_id: int | None


FACTS_KEPT = 16
"""Moves whose facts from the other nodes (late ticks, bridged setpoints) are kept for their report."""
REPORT_HOLD_NS = 4_000_000_000
"""How long (wall time) a realtime move report waits for the planner's move_finished of its move: a reliable
status lost on the way is sent again at the writer's next heartbeat (Fast DDS's period: 3 s)."""


def parse_joints(value: Any) -> tuple[str, ...] | None:
    """The ``joints`` setting: None for [''] or '' (the setpoint stream's), else the names (ValueError otherwise)."""
    names = [value] if isinstance(value, str) else list(value or [""])
    if names == [""]:
        return None
    if not all(isinstance(n, str) and n for n in names):
        raise ValueError(f"joints must be a list of joint names, got {str(value)[:80]}")
    return tuple(names)


@dataclass(frozen=True)
class MonitorSettings:
    """What the monitor's measurement depends on (SI units), checked once, at construction.

    measure: the flexaxis stream measured ('load': load_states, 'encoder': joint_states);
    feedback_topic: a JointState topic measured instead (resolved name, '' for none); joints: the
    joints measured, None for the setpoint stream's; pacing: 'realtime' (a late stream is waited for
    2 s at most, reports carry the other nodes' facts) or 'lockstep'.
    """

    servo_rate_hz: float = 1000.0
    settle_s: float = 1.5
    band_m: float = 2e-4
    kv: float = 14.0
    measure: str = "load"
    pacing: str = "realtime"
    feedback_topic: str = ""
    joints: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        for name in ("servo_rate_hz", "settle_s", "band_m", "kv"):
            object.__setattr__(self, name, require_positive(name, getattr(self, name)))
        require_choice("measure", self.measure, MEASURES)
        require_choice("pacing", self.pacing, PACINGS)
        if not isinstance(self.feedback_topic, str):
            raise ValueError(f"feedback_topic must be a topic name or '', got {self.feedback_topic!r}")
        object.__setattr__(self, "joints", parse_joints(self.joints))

    @property
    def period_ns(self) -> int:
        return round(1e9 / self.servo_rate_hz)

    @classmethod
    def from_config(cls, config: Mapping[str, Any], **resolved: Any) -> MonitorSettings:
        """From the monitor's parameters (``resolved``: values the node resolves, e.g. the feedback topic's name)."""
        names = [n for n in cls.__dataclass_fields__ if n in config or n in resolved]
        return cls(**{n: resolved.get(n, config.get(n)) for n in names})

    def recorded(self) -> dict[str, str]:
        """The bag's custom data that says how the moves were measured (``monitor.<name>``: text)."""
        return {f"monitor.{n}": ",".join(self.joints or ()) if n == "joints" else str(getattr(self, n)) for n in RECORDED}


class MonitorCore:
    """The monitor's measurement (module docstring): messages in, finished moves out."""

    def __init__(self, settings: MonitorSettings,
                 on_problem: Callable[[str, Exception], None] | None = None,
                 on_sample: Callable[[str, Setpoint | EncoderSample], None] | None = None,
                 on_refusal: Callable[[str], None] | None = None,
                 on_start: Callable[[MoveStart], None] | None = None) -> None:
        self.settings = settings
        period_ns = settings.period_ns
        self.setpoint_check = StreamCheck(period_ns)
        self.last_setpoint_ns: int | None = None
        self.measured_check = StreamCheck(period_ns)
        self.tracker = MoveTracker(period_ns, settle_s=settings.settle_s, band_m=settings.band_m, kv=settings.kv,
                                   late_grace_ns=late_grace_for(settings.pacing))
        self.feedback = FeedbackResampler(period_ns) if settings.feedback_topic else None
        self.events = PlannerEventGate(settings.joints)
        self.problems: Counter[str] = Counter()
        self.last_event_refusal = ""
        self._on_problem = on_problem
        self._on_sample = on_sample  # analyze keeps the samples for its figures
        self._on_refusal = on_refusal  # a planner event not taken: the node logs it
        self._on_start = on_start  # a move taken: analyze cuts its figure's samples at the next one
        self._facts: dict[int, dict[str, str]] = {}
        self._held: deque[tuple[MoveResult, int]] = deque()  # realtime reports waiting for their move_finished
        self._idle_after = -1  # move id of the last planner status saying it stands still, since the last move_started
        self._measurements = SilenceWatch(round(MEASURE_SILENCE_S[settings.pacing] * 1e9))  # on arrival times
        self._silence: Silence | None = None  # the last silence noticed, until taken

    @property
    def open_move(self) -> MoveStart | None:
        return self.tracker.open_move

    @property
    def rejected(self) -> int:
        return sum(self.problems.values())

    @property
    def holding(self) -> bool:
        """Move reports are waiting for the planner's move_finished (:meth:`reports`)."""
        return bool(self._held)

    def configure(self, settings: MonitorSettings) -> None:
        """New measurement settings at run time (settle_s, band_m, kv: the moves opened from now on)."""
        fixed = ("servo_rate_hz", "measure", "pacing", "feedback_topic", "joints")
        changed = [n for n in fixed if getattr(settings, n) != getattr(self.settings, n)]
        if changed:
            raise ValueError(f"{', '.join(changed)} cannot change while the monitor runs")
        self.settings = settings
        self.tracker.settle_s, self.tracker.band_m, self.tracker.kv = settings.settle_s, settings.band_m, settings.kv

    # --- the servo streams --------------------------------------------------------------
    def setpoint(self, data: bytes, arrival_ns: int | None = None) -> list[MoveResult]:
        """One ``flexaxis/setpoint`` message (CDR), arrived at ``arrival_ns`` (the recording's clock; None: unknown).
        Measurements silent for :data:`MEASURE_SILENCE_S` of arrivals by then: the open move is closed with what
        came (:meth:`take_silence`)."""
        results = self._setpoint(data)
        if arrival_ns is not None and self._measurements.check(arrival_ns) == SILENT:
            move = self.open_move
            self._silence = Silence(self._measurements.silent_for_s(arrival_ns), None if move is None else move.move_id)
            results += self.finish()
        return results

    def take_silence(self) -> Silence | None:
        """The silence :meth:`setpoint` noticed since the last call (its moves are among what it returned), or None."""
        silence, self._silence = self._silence, None
        return silence

    def _setpoint(self, data: bytes) -> list[MoveResult]:
        sample = self._decode(decode_setpoint, data, "setpoint")
        if sample is None:
            return []
        if self.feedback is not None and self.feedback.phase_ns is None:
            self.feedback.set_grid(sample.stamp_ns, sample.joint_names)
        self.events.saw_joints(sample.joint_names)
        self.setpoint_check.observe(sample.stamp_ns)
        self.last_setpoint_ns = sample.stamp_ns  # the latest received, in order or not (a restarted planner's grid)
        self._sample("setpoint", sample)
        return self._guarded(self.tracker.add_setpoint, sample)

    def measured(self, data: bytes, arrival_ns: int | None = None) -> list[MoveResult]:
        """One measured-position message (CDR JointState): the flexaxis stream, or the feedback topic; arrived at
        ``arrival_ns`` (the recording's clock; None: unknown)."""
        if arrival_ns is not None:
            self._measurements.heard(arrival_ns)
        if self.feedback is None:
            sample = self._decode(decode_joint_state, data, "measured")
            return [] if sample is None else self._measurement(sample)
        decoded = self._decode(decode_joint_state, data, "feedback")
        if decoded is None:
            return []
        try:
            samples = self.feedback.add(decoded)
        except ValueError as exc:  # a JointState without the setpoint joints
            self._problem("feedback", exc)
            return []
        return [result for sample in samples for result in self._measurement(sample)]

    def _measurement(self, sample: EncoderSample) -> list[MoveResult]:
        self.measured_check.observe(sample.stamp_ns)
        self._sample("measured", sample)
        return self._guarded(self.tracker.add_encoder, sample)

    # --- the other nodes' events --------------------------------------------------------
    def planner_status(self, data: bytes, decode: Callable[[bytes], list[Report]],
                       publisher_refusal: Callable[[], str | None] | None = None) -> list[MoveResult]:
        """One ``flexaxis/planner_status`` message: checked (size, then ``publisher_refusal()``, the node's
        graph check), decoded with ``decode`` (raising on bytes that are not statuses), its events taken."""
        too_big = self.events.size_refusal(len(data))
        if too_big is not None:
            self._refuse("size", too_big)
            return []
        not_planner = publisher_refusal() if publisher_refusal is not None else None
        if not_planner is not None:
            self._refuse("publisher", not_planner)
            return []
        self.events.taken += 1
        try:
            reports = decode(data)
        except Exception as exc:  # noqa: BLE001 - bytes that are not a status array: one message lost
            self._problem("planner_status_undecodable", exc)
            return []
        results: list[MoveResult] = []
        try:  # a bad move event ends this message, as it always did
            for report in reports:
                move = move_start_from_report(report)
                if move is not None:
                    refused = self.events.start_refusal(move, self.last_setpoint_ns, self.setpoint_check.period_ns)
                    if refused is not None:
                        self._refuse(*refused)
                        continue
                    if self._on_start is not None:
                        self._on_start(move)
                    self._idle_after = -1
                    results += self._guarded(self.tracker.start, move)
                elif report.values.get("event") == MOVE_FINISHED:
                    refusal = self.events.finished_refusal(report.values, self._awaiting_finish())
                    if refusal is not None:
                        self._refuse(*refusal)
                        continue
                    self._remember(report.values.get("finished_move_id"),
                                   {k: report.values[k] for k in OVERRUN_KEYS if k in report.values})
                if report.values.get("moving") == "false":
                    self._idle_after = max(self._idle_after, _int_or(report.values.get("move_id"), -1))
        except ContractError as exc:
            self._problem("planner_status", exc)
        return results

    def axis_status(self, reports: Sequence[Report]) -> None:
        """The axis's statuses: the setpoints it bridged in a move (``move_bridged``), for that move's report."""
        try:
            for report in reports:
                if report.values.get("event") == "move_bridged":
                    self._remember(report.values.get("bridged_move_id"),
                                   {"bridged_setpoints": report.values["bridged_setpoints"]})
        except KeyError as exc:
            self._problem("axis_status", exc)

    def finish(self) -> list[MoveResult]:
        """Close the open move with what has arrived (the end of a recording, the axis gone)."""
        return self._guarded(self.tracker.finish)

    # --- what goes out -------------------------------------------------------------------
    def reports(self, results: Sequence[MoveResult], now_ns: int, flush: bool = False) -> list[Report]:
        """The move reports due at ``now_ns`` (monotonic), ``results`` added to those waiting, in order.

        In realtime pacing a report carries the facts the other nodes sent of its move, and waits for the planner's
        move_finished (its late ticks) until a later planner status says the planner stands still (statuses come in
        order), REPORT_HOLD_NS at most, or ``flush`` (the axis gone, the end of the run). Other pacings report at once,
        without facts."""
        if self.settings.pacing != "realtime":
            return [r.to_report() for r in results]
        self._held.extend((r, now_ns + REPORT_HOLD_NS) for r in results)
        due: list[Report] = []
        while self._held and (flush or now_ns >= self._held[0][1] or self._finished(self._held[0][0].move)):
            report = self._held.popleft()[0].to_report()
            facts = self._facts.get(int(report.values.get("move_id", -1)), {})
            due.append(replace(report, values={**report.values, **facts}))
        return due

    def _finished(self, move: MoveStart) -> bool:
        """The planner's move_finished of ``move`` was taken, or cannot come any more."""
        return "late_ticks" in self._facts.get(move.move_id, {}) or self._idle_after >= move.move_id

    def _awaiting_finish(self) -> list[MoveStart]:
        """The moves a move_finished may be of: the one being measured, and those whose report waits for it."""
        held = [result.move for result, _ in self._held]
        return ([] if self.open_move is None else [self.open_move]) + held

    def as_values(self) -> dict[str, Any]:
        """The loss counts of both streams and the planner events taken and refused (the heartbeat's)."""
        values: dict[str, Any] = {}
        for name, check in (("setpoint", self.setpoint_check), ("measured", self.measured_check)):
            values.update({f"{name}_{key}": value for key, value in check.as_values().items()})
        values.update(self.events.as_values())
        if self.last_event_refusal:
            values["last_event_refusal"] = self.last_event_refusal
        return values

    # --- internals -------------------------------------------------------------------------
    def _decode(self, decode: Callable[[bytes], Any], data: bytes, kind: str) -> Any:
        try:
            return decode(data)
        except ContractError as exc:
            self._problem(kind, exc)
            return None

    def _sample(self, stream: str, sample: Setpoint | EncoderSample) -> None:
        if self._on_sample is not None:
            self._on_sample(stream, sample)

    def _guarded(self, call: Callable[..., list[MoveResult]], *args: Any) -> list[MoveResult]:
        try:
            return call(*args)
        except ValueError as exc:  # a move whose samples the metrics refuse
            self._problem("move", exc)
            return []

    def _problem(self, kind: str, exc: Exception) -> None:
        self.problems[kind] += 1
        if self._on_problem is not None:
            self._on_problem(kind, exc)

    def _refuse(self, code: str, reason: str) -> None:
        self.events.refuse(code)
        self.last_event_refusal = brief(f"planner event refused ({code}): {reason}")
        if self._on_refusal is not None:
            self._on_refusal(self.last_event_refusal)

    def _remember(self, move_id: Any, facts: Mapping[str, Any]) -> None:
        """Facts of a move from the other nodes, added to its report (the last FACTS_KEPT moves kept)."""
        try:
            key = int(move_id)
        except (TypeError, ValueError):
            return
        self._facts[key] = {**self._facts.get(key, {}), **{k: str(v) for k, v in facts.items()}}
        while len(self._facts) > FACTS_KEPT:
            self._facts.pop(next(iter(self._facts)))


def _int_or(value: Any, default: int) -> int:
    try:
        return int(str(value))
    except ValueError:
        return default
