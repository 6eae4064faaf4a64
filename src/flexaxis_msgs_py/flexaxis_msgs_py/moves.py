"""Move events of the contract: the planner announces each move, the monitor reports it.

The planner publishes a ``flexaxis/planner`` status with ``event=move_started`` on
``flexaxis/planner_status`` when it accepts a goal. It names the move, the law, the
stamp of the move's first setpoint, the reference duration T_f and the targets,
so that a monitor (or a bag analysis) can cut the setpoint stream into moves.
It also says what each joint was tuned to: ``tuning.<joint>.frequency_hz`` and
``tuning.<joint>.damping_ratio``, every mode of that joint (comma separated, the
joint's mode at its end point first); ``frequency_hz``/``damping_ratio`` stay the
first joint's first mode, for readers of the older event.
A timed path (a goal of timed points) is one move: its event says, in ``extra.path_*`` values
(:data:`PATH_EXTRA_KEYS`), how many points it has, the largest deviation between the shaped and the given
path per joint and in joint space, the largest distance by which it passes a point, the time the filter
added and each joint's filter mean delay; its report
carries the joint's :data:`PATH_REPORT_KEYS` (:func:`path_report_values`), a point move's none.
The monitor answers with one ``flexaxis/move`` status per joint on
``flexaxis/move_report``, whose values carry :data:`REPORT_KEYS` (as text on the wire;
:func:`parse_report_values` reads them back).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexaxis_msgs_py.checks import ContractError, brief, finite_vector, joint_names
from flexaxis_msgs_py.convert import Report

PLANNER_STATUS_NAME = "flexaxis/planner"
MONITOR_STATUS_NAME = "flexaxis/monitor"
MOVE_REPORT_NAME = "flexaxis/move"
MOVE_STARTED = "move_started"
MOVE_FINISHED = "move_finished"
"""Planner status event when a move's last tick went out (or a later goal preempted it), with :data:`OVERRUN_KEYS`."""
OVERRUN_KEYS = ("late_ticks", "stalled_ticks", "worst_lateness_s")
"""Realtime pacing's late ticks (by more than a period; by more than 5 ms) and the worst lateness, in s:
per move in ``move_finished`` and in the move report, over the node's life in every heartbeat."""
MAX_MOVE_DURATION_S = 600.0
"""Longest move a move_started event may announce, s (its window is held in memory by a monitor)."""

REPORT_KEYS = (
    "move_id",
    "law",
    "case",
    "target_m",
    "start_stamp_ns",
    "duration_s",
    "t_final_s",
    "residual_vibration_m",
    "max_error_after_m",
    "cycle_time_s",
    "settled",
    "settle_window_needed_s",
    "overshoot_m",
    "peak_following_error_m",
    "identified_frequency_hz",
    "identified_damping_ratio",
    "lost_setpoints",
    "lost_encoder",
    "preempted",
    "identified_frequency_std_hz",
    "identified_damping_std",
    "tuned_frequency_hz",
    "tuned_damping_ratio",
)
"""Values of every move report (per joint); times in s from the move's first setpoint."""
ADDED_REPORT_KEYS = frozenset(("identified_frequency_std_hz", "identified_damping_std", "tuned_frequency_hz",
                               "tuned_damping_ratio"))
"""Keys of :data:`REPORT_KEYS` that reports recorded before they existed lack: an analysis compares
them only where the recorded report has them (an old bag is still read and checked)."""

PATH_EXTRA_KEYS = ("path_points", "path_deviation_m", "path_deviation_joint_space_m", "path_points_passed_m",
                   "path_added_s", "path_mean_delay_s")
"""A timed path's facts in its move_started ``extra`` values (per joint comma separated: the deviation, the delay)."""
PATH_REPORT_KEYS = ("path_deviation_m", "path_deviation_joint_space_m", "path_added_s")
"""What a timed path's report adds, per joint: the joint's largest deviation from the given path (m), the joint-space
one (m) and the time the filter added (s); a point move's report has none of them."""

COUNT_KEYS = frozenset(("lost_setpoints", "lost_encoder", "late_ticks", "stalled_ticks", "bridged_setpoints"))
"""The counts a move report carries (the monitor's losses, the planner's late ticks, the axis's bridged
setpoints): integers wherever they are read."""
# The report values that are not floats (on the wire every value is text):
_INT_KEYS = frozenset(("move_id", "start_stamp_ns")) | COUNT_KEYS
_BOOL_KEYS = frozenset(("settled", "preempted"))
_TEXT_KEYS = frozenset(("law", "case"))


@dataclass(frozen=True)
class MoveStart:
    """A move the planner has started: its first setpoint has stamp ``start_ns``."""

    move_id: int
    law: str
    start_ns: int
    duration_s: float
    joint_names: tuple[str, ...]
    targets: np.ndarray
    case: str = ""
    frequency_hz: float = float("nan")
    damping_ratio: float = float("nan")
    """The mode the planner tuned the law to (NaN if the law has none)."""
    extra: Mapping[str, str | float | int] = field(default_factory=dict)
    """More planner facts, e.g. the limits (``max_velocity`` ... per joint, comma separated)."""
    joint_tunings: tuple[tuple[tuple[float, float], ...], ...] = ()
    """Per joint, every mode (frequency_hz, damping_ratio) its filter was tuned to; empty: ``frequency_hz`` for all."""

    def tuning_of(self, joint: int) -> tuple[tuple[float, float], ...]:
        """The modes joint ``joint`` was tuned to (the event's one mode when it gives none per joint)."""
        if self.joint_tunings:
            return self.joint_tunings[joint]
        return ((float(self.frequency_hz), float(self.damping_ratio)),)

    def to_report(self, message: str = "") -> Report:
        values: dict[str, str | float | int] = {
            "event": MOVE_STARTED,
            "move_id": self.move_id,
            "law": self.law,
            "case": self.case,
            "start_stamp_ns": self.start_ns,
            "duration_s": float(self.duration_s),
            "joints": ",".join(self.joint_names),
            "targets_m": ",".join(repr(float(x)) for x in self.targets),
            "frequency_hz": float(self.frequency_hz),
            "damping_ratio": float(self.damping_ratio),
            **{f"extra.{k}": v for k, v in self.extra.items()},
        }
        for name, modes in zip(self.joint_names, self.joint_tunings):
            values[f"tuning.{name}.frequency_hz"] = ",".join(repr(float(f)) for f, _ in modes)
            values[f"tuning.{name}.damping_ratio"] = ",".join(repr(float(z)) for _, z in modes)
        return Report(PLANNER_STATUS_NAME, message or f"move {self.move_id} started", "ok", "", values)


def move_start_from_report(report: Report) -> MoveStart | None:
    """The move a planner status announces, or None for other statuses."""
    if report.name != PLANNER_STATUS_NAME or report.values.get("event") != MOVE_STARTED:
        return None
    try:
        names = joint_names("joints", str(report.values["joints"]).split(","))
        targets = finite_vector("targets_m", [float(x) for x in str(report.values["targets_m"]).split(",")], len(names))
        duration = float(report.values["duration_s"])
        if not 0 <= duration <= MAX_MOVE_DURATION_S:  # a monitor keeps a move's samples for its whole window
            raise ContractError(f"duration_s must be in [0, {MAX_MOVE_DURATION_S:g}] s, got {duration:g}")
        return MoveStart(
            move_id=int(report.values["move_id"]),
            law=str(report.values["law"]),
            start_ns=int(report.values["start_stamp_ns"]),
            duration_s=duration,
            joint_names=names,
            targets=targets,
            case=str(report.values.get("case", "")),
            frequency_hz=float(report.values.get("frequency_hz", "nan")),
            damping_ratio=float(report.values.get("damping_ratio", "nan")),
            extra={k[6:]: v for k, v in report.values.items() if k.startswith("extra.")},
            joint_tunings=_joint_tunings(report.values, names),
        )
    except KeyError as exc:
        raise ContractError(brief(f"move_started status lacks value {exc.args[0]!r}")) from None
    except ContractError:
        raise
    except (ValueError, TypeError, OverflowError) as exc:  # float("abc"), int("1.5"), a wrong count...
        raise ContractError(f"move_started status has a malformed value: {brief(str(exc), 120)}") from None


def _joint_tunings(values: Mapping[str, Any], names: tuple[str, ...]) -> tuple[tuple[tuple[float, float], ...], ...]:
    """The per-joint tuning of a move_started event (empty when it gives none: an older planner)."""
    if not any(f"tuning.{n}.frequency_hz" in values for n in names):
        return ()
    out = []
    for n in names:
        f_key, z_key = f"tuning.{n}.frequency_hz", f"tuning.{n}.damping_ratio"
        freqs = finite_vector(f_key, [float(x) for x in str(values[f_key]).split(",")])
        damps = finite_vector(z_key, [float(x) for x in str(values[z_key]).split(",")], len(freqs))
        out.append(tuple((float(f), float(z)) for f, z in zip(freqs, damps)))
    return tuple(out)


def parse_report_values(values: Mapping[str, Any]) -> dict[str, Any]:
    """A move report's string values as Python values (int, bool, str, float; 'nan' -> NaN)."""
    out: dict[str, Any] = {}
    for key, raw in values.items():
        text = str(raw)
        try:
            if key in _INT_KEYS:
                out[key] = int(text)
            elif key in _BOOL_KEYS:
                out[key] = text.lower() == "true"
            elif key in _TEXT_KEYS:
                out[key] = text
            else:
                out[key] = float(text)
        except ValueError:
            out[key] = text
    return out


def path_extra_values(points: int, deviation_m: Sequence[float], deviation_joint_space_m: float,
                      points_passed_m: float, added_s: float, mean_delay_s: Sequence[float]) -> dict[str, str | float | int]:
    """A timed path's :data:`PATH_EXTRA_KEYS` for its move_started ``extra`` (per joint values comma separated;
    ``points_passed_m``: the largest joint-space distance by which the shaped path passes one of the points)."""
    return {
        "path_points": int(points),
        "path_deviation_m": ",".join(repr(float(x)) for x in deviation_m),
        "path_deviation_joint_space_m": float(deviation_joint_space_m),
        "path_points_passed_m": float(points_passed_m),
        "path_added_s": float(added_s),
        "path_mean_delay_s": ",".join(repr(float(x)) for x in mean_delay_s),
    }


def path_report_values(move: MoveStart, joint: int) -> dict[str, float]:
    """Joint ``joint``'s :data:`PATH_REPORT_KEYS` from a timed path's event; empty for a point move (or an event
    whose path values are malformed: the report says nothing rather than something wrong)."""
    extra = move.extra
    if "path_deviation_m" not in extra:
        return {}
    try:
        per_joint = [float(x) for x in str(extra["path_deviation_m"]).split(",")]
        return {"path_deviation_m": per_joint[joint],
                "path_deviation_joint_space_m": float(extra["path_deviation_joint_space_m"]),
                "path_added_s": float(extra["path_added_s"])}
    except (KeyError, IndexError, ValueError):
        return {}
