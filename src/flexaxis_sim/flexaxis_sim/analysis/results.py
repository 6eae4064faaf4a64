"""What an analysis found: :class:`Analysis` of a recording, :class:`MoveAnalysis` per joint move,
and the run's configuration they state (:func:`run_config`)."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from flexaxis_msgs_py.moves import MoveStart
from flexaxis_sim.analysis.samples import MoveSamples
from flexaxis_sim.bag.topics import TopicSet

__all__ = ["Analysis", "MoveAnalysis", "most_common", "run_config"]


@dataclass
class MoveAnalysis:
    """One joint's move: recomputed metrics, the monitor's report of it, and its samples."""

    move: MoveStart
    joint: str
    values: dict[str, Any]
    """What :class:`~flexaxis_sim.measure.move_tracker.MoveTracker` computes from the bag (the keys of a move report)."""
    distance_m: float
    """|target - first setpoint position| (NaN if no setpoint of the move was recorded)."""
    monitor: dict[str, Any] | None = None
    """The monitor's recorded report of this move, parsed (None if it is not in the bag)."""
    mismatches: tuple[str, ...] = ()
    samples: MoveSamples | None = None

    @property
    def law(self) -> str:
        return str(self.values.get("law", self.move.law))

    @property
    def case(self) -> str:
        """The move's case as reported (the tracker labels unlabelled multi-joint moves by joint)."""
        return str(self.values.get("case", self.move.case))

    @property
    def matches_monitor(self) -> bool | None:
        """True if every reported value agrees, False if one does not, None if nothing was reported."""
        return None if self.monitor is None else not self.mismatches

    def limit(self, name: str) -> float:
        """A planner limit of this joint from the move event (``max_velocity`` ...), NaN if absent."""
        return _per_joint_value(self.move.extra.get(name), self.move.joint_names.index(self.joint))


@dataclass
class Analysis:
    """What :func:`~flexaxis_sim.analysis.recompute.analyze_bag` found in one recording."""

    path: Path
    files: list[Path]
    topics: TopicSet
    settings: dict[str, Any]
    """The tracker settings used (``analysis.settings.TRACKER_SETTINGS``)."""
    message_counts: dict[str, int]
    """Messages read per analysed topic."""
    bag_topics: dict[str, str] = field(default_factory=dict)
    """Every topic the bag declares (name -> type), analysed or not."""
    moves: list[MoveAnalysis] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    """What was wrong with the recording (truncation, corrupt data, undecodable messages)."""
    notes: list[str] = field(default_factory=list)
    """Assumptions made (defaults for missing settings, topic choices)."""
    unmatched_reports: list[dict[str, Any]] = field(default_factory=list)
    """Monitor reports of moves the recomputation did not produce."""
    streams: dict[str, dict[str, dict[str, int]]] = field(default_factory=dict)
    """Per stream ('setpoint', 'measured'): counts 'recomputed' from the stamps and 'recorded' by the monitor."""
    plant: str = "unknown"
    plant_kfv: float | None = None
    """The plant's velocity feedforward: the axis's status, else an older monitor's ``monitor.kfv``."""
    custom_data: dict[str, str] = field(default_factory=dict)

    @property
    def complete(self) -> bool:
        """True if the recording was read without any problem."""
        return not self.problems

    @property
    def config(self) -> dict[str, Any]:
        """The run's configuration as summary.json states it (see :func:`run_config`)."""
        return run_config(self)

    @property
    def compared(self) -> list[MoveAnalysis]:
        return [m for m in self.moves if m.monitor is not None]

    @property
    def mismatched(self) -> list[MoveAnalysis]:
        return [m for m in self.moves if m.matches_monitor is False]


def _per_joint_value(text: Any, index: int) -> float:
    if text is None:
        return math.nan
    parts = str(text).split(",")
    try:
        return float(parts[index] if len(parts) > 1 else parts[0])
    except (ValueError, IndexError):
        return math.nan


def most_common(values: Iterable[Any]) -> Any:
    """The most frequent value (ties: the first seen; NaNs count as one value); None if empty."""
    keyed: dict[Any, list[Any]] = {}
    for value in values:
        key = "nan" if isinstance(value, float) and math.isnan(value) else value
        keyed.setdefault(key, []).append(value)
    if not keyed:
        return None
    return max(keyed.values(), key=len)[0]


def run_config(analysis: Analysis) -> dict[str, Any]:
    """The configuration of the recorded run (summary.json's ``config``).

    frequency_hz and damping_ratio: the mode the planner tuned its laws to (from the move
    events); kv, settle_s, band_m, measure, pacing, servo_rate_hz: the monitor's settings; kfv: the plant's
    velocity feedforward (``Analysis.plant_kfv``);
    distance_m: |target - first setpoint| (rounded to 1 nm to count equal moves);
    max_velocity, max_acceleration, max_jerk: the planner's limits from the move events;
    plant: the axis model from flexaxis/axis_status, or "unknown". Values that differ between
    moves are given as the most common one (the moves carry their own).
    """
    moves = analysis.moves
    settings = analysis.settings
    distance = most_common(round(m.distance_m, 9) for m in moves if math.isfinite(m.distance_m))
    return {
        "frequency_hz": most_common(float(m.move.frequency_hz) for m in moves),
        "damping_ratio": most_common(float(m.move.damping_ratio) for m in moves),
        "kv": settings["kv"],
        "kfv": analysis.plant_kfv,
        "distance_m": distance,
        "max_velocity": most_common(m.limit("max_velocity") for m in moves),
        "max_acceleration": most_common(m.limit("max_acceleration") for m in moves),
        "max_jerk": most_common(m.limit("max_jerk") for m in moves),
        "plant": analysis.plant,
        "settle_s": settings["settle_s"],
        "band_m": settings["band_m"],
        "measure": settings["measure"],
        "pacing": settings["pacing"],
        "servo_rate_hz": settings["servo_rate_hz"],
        "laws": list(dict.fromkeys(m.law for m in moves)),
        "cases": list(dict.fromkeys(m.case for m in moves)),
        "joints": list(dict.fromkeys(m.joint for m in moves)),
    }
