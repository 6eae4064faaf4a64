"""The planner's retune loop, pure: a monitor's move report -> the decision for the joint it reports.

The node (``ros/node.py``) hears ``flexaxis/move_report``, asks :func:`decision_for_report`, and
for an ``applied`` decision sets the joint's mode through ``PlannerNode.set_joint_mode`` (the
validated parameter path); every decision of a retuning joint is said on ``flexaxis/planner_status``
(event ``retune``, :func:`status_values`).

A report is used only from the paired monitor, only for a move this planner planned, once per joint:

- ``publisher``: the topic has a publisher other than ``retune_monitor_node``
  (:func:`flexaxis_msgs_py.trust.publisher_refusal`; the node asks, once per message);
- ``unknown_move``: the move id is not in the planner's own :class:`MoveRecord` (not planned here, or
  older than the :data:`MOVES_KEPT` it keeps);
- ``start_stamp``, ``tuning``: the report's ``start_stamp_ns`` or ``tuned_frequency_hz`` /
  ``tuned_damping_ratio`` differ from what the planner recorded when it planned that move (the
  decision then uses the record's tuning, never the report's);
- ``used``: that joint's report of that move was already taken;
- ``identification``: the decision refused it (:func:`flexaxis_planner.retune.decide_retune`);
  ``range``: the mode is held at ``retune_max_from_nominal``.

Each refusal is counted by reason (:class:`RefusalCounts`, in the planner's heartbeat as
``retune_refused_<reason>``) and named in a ``retune`` status.

A goal from rest waits for the report of the move that just ended (:class:`ReportsDue`): with ``retune: apply``
a goal sent as soon as the report arrives would otherwise be planned with the modes before it whenever the goal
reaches the planner first. It waits until each retuning joint's report of that move is decided (then for the
design that brings, the node's own wait), at most ``retune_report_timeout_s`` after the move ended, and not at all
while no report can come (no monitor, or another publisher on the topic) or once ``retune`` is not ``apply``.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

from flexaxis_msgs_py.convert import Report
from flexaxis_msgs_py.mode_description import JointModes
from flexaxis_msgs_py.moves import MOVE_REPORT_NAME, parse_report_values
from flexaxis_msgs_py.runtime.parameters import Config
from flexaxis_planner.retune import RetuneDecision, RetuneSettings, decide_retune
from flexaxis_planner.ros.planner_params import joint_modes

RETUNE_EVENT = "retune"
REPORT_LATE_EVENT = "retune_report_late"
"""The status of a goal planned without the report it waited for (time-out, or no report can come)."""
MOVES_KEPT = 256
"""Moves the planner keeps its record of, for their reports (a report of an older move is refused)."""
REFUSALS = ("publisher", "unknown_move", "start_stamp", "tuning", "used", "identification", "range")
"""The reasons a report is not applied, each counted (module docstring)."""

FrequencyDamping = tuple[float, float]


@dataclass(frozen=True)
class PlannedMove:
    """What the planner planned a move with: its id, the stamp of its first setpoint, each joint's tuning."""

    move_id: int
    start_ns: int
    tunings: tuple[FrequencyDamping, ...]
    """Per joint, the mode its law was tuned to at its end point (NaN, NaN: no mode), as the monitor reports it."""
    retune: tuple[str, ...]
    """Per joint, ``retune`` when the move was planned."""


class MoveRecord:
    """The planner's own record of the last ``kept`` moves it planned, and the joints whose reports were used.

    Used on one thread, the node's executor: the tick path records a move when it announces it (a preemption's
    too: the planning worker only computes the plan, ``ros/plan_scheduler``), the report callback reads it."""

    def __init__(self, kept: int = MOVES_KEPT) -> None:
        if kept < 1:
            raise ValueError(f"kept must be >= 1, got {kept}")
        self.kept = kept
        self._moves: OrderedDict[int, PlannedMove] = OrderedDict()
        self._used: dict[int, set[int]] = {}

    def add(self, move: PlannedMove) -> None:
        """Record a move (a move id seen again replaces its record: a restarted count is a new move)."""
        self._moves.pop(move.move_id, None)
        self._used.pop(move.move_id, None)
        self._moves[move.move_id] = move
        while len(self._moves) > self.kept:
            old, _ = self._moves.popitem(last=False)
            self._used.pop(old, None)

    def get(self, move_id: int) -> PlannedMove | None:
        return self._moves.get(move_id)

    def use(self, move_id: int, joint: int) -> bool:
        """Mark joint ``joint``'s report of ``move_id`` used; False if it already was."""
        used = self._used.setdefault(move_id, set())
        if joint in used:
            return False
        used.add(joint)
        return True

    def __len__(self) -> int:
        return len(self._moves)


@dataclass(frozen=True)
class Refusal:
    """A report not used before any decision: ``code`` one of :data:`REFUSALS`, ``reason`` the text."""

    code: str
    reason: str
    joint: str = ""
    move_id: Any = -1


class RefusalCounts:
    """Refused reports, by reason (every reason of :data:`REFUSALS`, zero included)."""

    def __init__(self) -> None:
        self.counts = dict.fromkeys(REFUSALS, 0)

    def count(self, code: str) -> None:
        self.counts[code] += 1

    def as_values(self) -> dict[str, int]:
        return {f"retune_refused_{code}": n for code, n in self.counts.items()}


def tunings_of(joint_tunings: Sequence[Sequence[FrequencyDamping]], joints_count: int) -> tuple[FrequencyDamping, ...]:
    """Each joint's first tuned mode from a move's per-joint tunings (NaN, NaN where it has none)."""
    nan = (math.nan, math.nan)
    return tuple((float(t[0][0]), float(t[0][1])) if j < len(joint_tunings) and (t := joint_tunings[j]) else nan
                 for j in range(joints_count))


def _same(a: Any, b: float) -> bool:
    """Exactly the recorded value (both NaN counts as the same: a law without a mode)."""
    return isinstance(a, float) and (a == b or (math.isnan(a) and math.isnan(b)))


def check_report(record: MoveRecord, values: Mapping[str, Any], joint: int, name: str) -> PlannedMove | Refusal:
    """The recorded move a parsed report of joint number ``joint`` is about, or why it does not match it."""
    move_id = values.get("move_id")
    planned = record.get(move_id) if isinstance(move_id, int) and not isinstance(move_id, bool) else None
    if planned is None:
        return Refusal("unknown_move", f"move {str(move_id)[:40]} is not one this planner planned (or is older than "
                                       f"the {record.kept} it keeps)", name, move_id)
    if values.get("start_stamp_ns") != planned.start_ns:
        return Refusal("start_stamp", f"move {move_id} started at {planned.start_ns} ns, the report says "
                                      f"{str(values.get('start_stamp_ns'))[:40]}", name, move_id)
    tuned = planned.tunings[joint]
    reported = (values.get("tuned_frequency_hz"), values.get("tuned_damping_ratio"))
    if not (_same(reported[0], tuned[0]) and _same(reported[1], tuned[1])):
        return Refusal("tuning", f"move {move_id} was planned at {tuned[0]!r} Hz, damping {tuned[1]!r}; the report "
                                 f"says {str(reported[0])[:30]} Hz, {str(reported[1])[:30]}", name, move_id)
    return planned


def decision_for_report(config: Config, report: Report, record: MoveRecord, nominal: Sequence[JointModes]
                        ) -> tuple[RetuneDecision, dict[str, Any]] | Refusal | None:
    """The decision and the parsed report values, a :class:`Refusal`, or None for a report that is not this
    planner's to judge: of another kind or joint, of a joint whose retune is off now or was off when its move
    was planned (a report that arrives after ``retune`` was switched on, its move made untuned on purpose, is
    so never taken for one to learn from).

    ``record``: the planner's moves (a report that passes is marked used); ``nominal``: each joint's nominal modes.
    The publisher is the caller's to check (once per message, :func:`flexaxis_msgs_py.trust.publisher_refusal`).
    """
    joints = list(config["joints"])
    if report.name != MOVE_REPORT_NAME or report.hardware_id not in joints:
        return None
    index = joints.index(report.hardware_id)
    settings = RetuneSettings.from_config(config, index, len(joints))
    if settings.mode == "off":
        return None
    values = parse_report_values(report.values)
    found = check_report(record, values, index, report.hardware_id)
    if isinstance(found, Refusal):
        return found
    if found.retune[index] == "off":
        return None
    if not record.use(found.move_id, index):
        return Refusal("used", f"the report of move {found.move_id} on {report.hardware_id} was already used",
                       report.hardware_id, found.move_id)
    end = values.get("target_m")
    modes = joint_modes(config)[index]
    if not isinstance(end, float) or end != end:
        end = modes.table.position_m[0] if modes.table is not None else 0.0
        values["preempted"] = None  # a report without its target is not used (the decision refuses it)
    return decide_retune(settings, modes, end, found.tunings[index], values, nominal[index]), values


def refusal_code(decision: RetuneDecision) -> str | None:
    """The :data:`REFUSALS` code of a refused decision (``range``: held at retune_max_from_nominal), else None."""
    if decision.action != "refused":
        return None
    return "range" if "retune_max_from_nominal" in decision.reason else "identification"


def status_values(decision: RetuneDecision, values: dict[str, Any], handling_s: float) -> dict[str, Any]:
    """The values of the ``retune`` status: what was decided, from which report, before and after."""
    code = refusal_code(decision)
    return {
        "event": RETUNE_EVENT,
        "joint": decision.joint,
        "reported_move_id": values.get("move_id", -1),
        "decision": decision.action,
        "reason": decision.reason,
        **({"refusal": code} if code else {}),
        "frequency_hz_before": decision.previous[0],
        "damping_ratio_before": decision.previous[1],
        "frequency_hz_proposed": decision.proposed[0],
        "damping_ratio_proposed": decision.proposed[1],
        "step": decision.step,
        "table_index": -1 if decision.table_index is None else decision.table_index,
        "handling_s": handling_s,
    }


def refusal_values(refusal: Refusal, handling_s: float) -> dict[str, Any]:
    """The values of the ``retune`` status of a report refused before any decision."""
    return {"event": RETUNE_EVENT, "joint": refusal.joint, "reported_move_id": str(refusal.move_id)[:40],
            "decision": "refused", "refusal": refusal.code, "reason": refusal.reason, "handling_s": handling_s}


def reset_changes(config: Config, nominal: Sequence[JointModes]) -> dict[str, Any]:
    """The parameter changes that return every joint's modes to ``nominal`` (``~/reset_modes``)."""
    changes: dict[str, Any] = {}
    for joint, modes in zip(config["joints"], nominal):
        if modes.table is not None:
            changes[f"mode_table.{joint}.frequency_hz"] = [float(f) for f in modes.table.frequency_hz]
            changes[f"mode_table.{joint}.damping_ratio"] = [float(z) for z in modes.table.damping_ratio]
        else:
            changes[f"modes.{joint}.frequency_hz"] = [float(f) for f, _ in modes.modes]
            changes[f"modes.{joint}.damping_ratio"] = [float(z) for _, z in modes.modes]
    return changes


@dataclass(frozen=True)
class AwaitedReport:
    """The report a goal from rest waits for: of move ``move_id``, which ended at ``ended_ns`` (monotonic), for
    each joint of ``joints`` (numbers) that retuned with ``apply`` when the move was planned."""

    move_id: int
    joints: frozenset[int]
    ended_ns: int


@dataclass(frozen=True)
class ReportWait:
    """Whether a goal from rest waits now (``hold``); ``late``: why it goes without the report it waited for
    (for its status), or ""."""

    hold: bool
    late: str = ""
    move_id: int = -1
    waited_s: float = 0.0


GO = ReportWait(False)


class ReportsDue:
    """The report of the last move that ended at rest, while it is due (pure; the node's executor thread only).

    The node calls :meth:`ended` when a move it planned ends at rest (a preempted move's report is never applied,
    a stream segment retunes nothing: neither is awaited), :meth:`heard` when a joint's report of it is decided,
    :meth:`started` when a move begins, and asks :meth:`wait` before it takes a goal from rest."""

    def __init__(self) -> None:
        self.awaited: AwaitedReport | None = None

    def ended(self, move: PlannedMove | None, now_ns: int) -> None:
        """``move`` (the planner's record of it; None: not one it recorded) ended at rest at ``now_ns``."""
        joints = frozenset() if move is None else frozenset(j for j, mode in enumerate(move.retune) if mode == "apply")
        self.awaited = AwaitedReport(move.move_id, joints, now_ns) if move is not None and joints else None

    def heard(self, move_id: Any, joint: int) -> None:
        """Joint number ``joint``'s report of ``move_id`` was decided (applied, advised or refused)."""
        awaited = self.awaited
        if awaited is None or move_id != awaited.move_id:
            return
        rest = awaited.joints - {joint}
        self.awaited = replace(awaited, joints=rest) if rest else None

    def started(self) -> None:
        """A move begins: the reports of the one before hold no goal any more (a late one still retunes)."""
        self.awaited = None

    def wait(self, now_ns: int, settings: Sequence[RetuneSettings], no_report: str | None) -> ReportWait:
        """Whether a goal from rest waits at ``now_ns``: ``settings``, each joint's retune settings now;
        ``no_report``: why no report can come (no monitor, another publisher on the topic), or None.

        Once it goes without the report (time-out, no report can come, retune no longer ``apply``) the report is
        no longer awaited: the next goal does not wait for it either."""
        awaited = self.awaited
        if awaited is None:
            return GO
        timeout_s = settings[0].report_timeout_s if settings else 0.0
        if timeout_s == 0.0 or not any(settings[j].mode == "apply" for j in awaited.joints if j < len(settings)):
            self.awaited = None
            return GO
        waited_s = max(0, now_ns - awaited.ended_ns) / 1e9
        if no_report is None and waited_s < timeout_s:
            return ReportWait(True)
        self.awaited = None
        why = (f"no report can come: {no_report}" if no_report is not None
               else f"none within retune_report_timeout_s = {timeout_s:g} s of its end")
        return ReportWait(False, f"goal planned without the report of move {awaited.move_id} ({why}): "
                                 "with the modes the planner has", awaited.move_id, waited_s)
