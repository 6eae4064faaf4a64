"""What ``flexaxis replay`` sends, with which QoS, and when (pure, no ROS).

A recorded message with log time t_i is sent ``(t_i - t_0) / rate`` seconds after the
first one (rate 2: twice as fast); rate 0 sends as fast as possible. Messages are
always sent in the order of the file (the order the monitor received them), never
reordered, even where log times step back.

By default the setpoints, the positions the recording monitor measured (load or motor
encoder) and the planner's status (whose ``move_started`` events cut the streams into
moves) of the recorded graph are replayed: what a monitor needs to measure the moves
again, and no more (a monitor falls behind at a few thousand messages a second). Goals are never
replayed unless asked for, since a running planner would act on them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from flexaxis_msgs_py import topics as topic_names
from flexaxis_msgs_py.checks import require_nonnegative
from flexaxis_msgs_py.convert import Report
from flexaxis_msgs_py.moves import MOVE_REPORT_NAME
from flexaxis_sim.bag.topics import find_topics, is_topic

__all__ = [
    "ReplayClock",
    "ReplayTopic",
    "check_rate",
    "replay_offsets_s",
    "replay_topics",
    "report_key",
    "report_keys",
    "topic_kind",
]

SERVO = "servo"
STATUS = "status"
GOAL = "goal"
OTHER = "other"
_KINDS = {
    topic_names.SETPOINT: SERVO,
    topic_names.JOINT_STATES: SERVO,
    topic_names.LOAD_STATES: SERVO,
    topic_names.PLANNER_STATUS: STATUS,
    topic_names.AXIS_STATUS: STATUS,
    topic_names.MOVE_REPORT: STATUS,
    topic_names.GOAL: GOAL,
}


@dataclass(frozen=True)
class ReplayTopic:
    """A recorded topic to republish: its name, ROS type and contract kind (servo, status, goal, other)."""

    name: str
    type_name: str
    kind: str

    @property
    def is_event(self) -> bool:
        """Not a servo-rate stream: a status (move events) or anything else sparse."""
        return self.kind != SERVO


def topic_kind(name: str) -> str:
    """'servo', 'status', 'goal' or 'other', from the flexaxis topic the name ends with."""
    for suffix, kind in _KINDS.items():
        if is_topic(name, suffix):
            return kind
    return OTHER


def check_rate(rate: float) -> float:
    """The replay rate: finite and >= 0 (0: as fast as possible)."""
    return require_nonnegative("rate", rate)


def replay_topics(recorded: Mapping[str, str], requested: Sequence[str] | None = None,
                  measure: str = "load") -> list[ReplayTopic]:
    """The topics to replay, from ``recorded`` (name -> type).

    ``requested`` names topics exactly as recorded or by their end (``flexaxis/setpoint``
    matches ``/gantry/flexaxis/setpoint``); None: the setpoints, the measured positions
    (``measure``: "load" or "encoder", what the recording monitor measured; both if it
    is not recorded) and the planner status of the recorded graph's namespace.
    ValueError names a topic that is not in the bag.
    """
    if requested is None:
        graph = find_topics(recorded, measure)
        names = [n for n in (graph.setpoint, graph.measured, graph.planner_status) if n is not None]
        if graph.measured is None:
            other = find_topics(recorded, "encoder" if measure == "load" else "load").measured
            names += [other] if other is not None else []
    else:
        names = []
        for request in requested:
            text = request.strip()
            matches = [n for n in recorded if n == text or n.endswith("/" + text.lstrip("/"))]
            if not text or not matches:
                raise ValueError(f"--topics: {request!r} is not a recorded topic; the bag has {sorted(recorded)}")
            if len(matches) > 1 and text not in recorded:
                raise ValueError(f"--topics: {request!r} matches several topics {sorted(matches)}; name one in full")
            names.append(text if text in recorded else matches[0])
    if not names:
        raise ValueError(f"the bag holds none of the topics to replay; it has {sorted(recorded)}")
    return [ReplayTopic(n, recorded[n], topic_kind(n)) for n in dict.fromkeys(names)]


@dataclass(frozen=True)
class ReplayClock:
    """Send times relative to the start of the replay, from log times (module docstring)."""

    first_log_ns: int
    rate: float

    def __post_init__(self) -> None:
        check_rate(self.rate)

    def due_s(self, log_time_ns: int) -> float:
        """Seconds after the start at which a message logged at ``log_time_ns`` is due (>= 0)."""
        if self.rate == 0:
            return 0.0
        return max(0, log_time_ns - self.first_log_ns) * 1e-9 / self.rate


def replay_offsets_s(log_times_ns: Sequence[int] | np.ndarray, rate: float) -> np.ndarray:
    """Send time of every message of a recording, s from the first, never earlier than the one before.

    (A log time that steps back is sent right after its predecessor: the file order is kept.)
    """
    stamps = np.asarray(log_times_ns, dtype=np.int64)
    if stamps.size == 0:
        return np.zeros(0)
    clock = ReplayClock(int(stamps[0]), check_rate(rate))
    due = np.array([clock.due_s(int(s)) for s in stamps])
    return np.maximum.accumulate(due)


def report_key(report: Report) -> tuple[str, str]:
    """(move_id, start_stamp_ns) of a move report, as text (how they travel)."""
    return (str(report.values.get("move_id")), str(report.values.get("start_stamp_ns")))


def report_keys(reports: Sequence[Report]) -> set[tuple[str, str]]:
    """The :func:`report_key` of each move report among ``reports``."""
    return {report_key(r) for r in reports if r.name == MOVE_REPORT_NAME}
