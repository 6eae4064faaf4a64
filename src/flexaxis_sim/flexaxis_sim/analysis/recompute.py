"""Recompute the monitor's move metrics from a recording (``flexaxis analyze``).

:func:`analyze_bag` reads a bag written by the monitor (a rosbag2 directory or one
``.mcap`` file) and feeds its setpoints, measured positions and planner and axis events to the
monitor's own core (:class:`~flexaxis_sim.measure.monitor_core.MonitorCore`), in the order of the
file, which is the order the monitor handled them (it records a message, then handles it).
The same code on the same messages in the same order gives the same moves and metrics,
so each recomputed move is compared with the report the monitor recorded for it on
``flexaxis/move_report`` (:func:`~flexaxis_sim.analysis.compare.compare_values`).

The core's settings (``settle_s``, ``band_m``, ``kv``, the measured stream or the feedback
topic, the joints, the pacing, the servo rate) come from the bag's ``custom_data``
(``monitor.*``), or the monitor's defaults when a bag lacks them
(:mod:`~flexaxis_sim.analysis.settings`). Parameters changed on a running monitor are
recorded when they change: the bag then holds the last ones, and moves measured before such
a change will not match. The planner events the monitor refused because another node
published them cannot be told apart in a bag (the publisher is not recorded).

A damaged bag (cut off, corrupt chunks, undecodable messages) is analysed as far as it
can be read, and ``Analysis.problems`` says what was wrong; an input that is not a
recording (:class:`~flexaxis_sim.bag.reader.BagError`) or holds no flexaxis servo topic
(:class:`~flexaxis_sim.bag.topics.NoFlexaxisTopicsError`) raises, with the reason.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

from flexaxis_msgs_py.checks import ContractError
from flexaxis_msgs_py.convert import EncoderSample, Report, Setpoint
from flexaxis_msgs_py.moves import MOVE_REPORT_NAME, MoveStart, parse_report_values
from flexaxis_sim.analysis.compare import compare_values
from flexaxis_sim.analysis.results import Analysis, MoveAnalysis
from flexaxis_sim.analysis.samples import SampleStream, move_samples
from flexaxis_sim.analysis.settings import NOMINAL_KFV, check_overrides, monitor_settings, plant_kfv, tracker_settings
from flexaxis_sim.bag.messages import deserialize_reports
from flexaxis_sim.bag.metadata import bag_custom_data, declared_topics
from flexaxis_sim.bag.reader import BagError, BagReader, open_bag
from flexaxis_sim.bag.topics import NoFlexaxisTopicsError, TopicSet, find_topics
from flexaxis_sim.measure.monitor_core import MonitorCore, MonitorSettings
from flexaxis_sim.measure.move_tracker import MoveResult

__all__ = ["analyze_bag"]

_STREAM_PROBLEMS = {"setpoint": "setpoint", "measured": "measured position", "feedback": "measured position"}
"""The core's undecodable-sample kinds, as the problems name them."""


def analyze_bag(
    path: str | Path,
    *,
    settle_s: float | None = None,
    band_m: float | None = None,
    kv: float | None = None,
    measure: str | None = None,
    keep_samples: bool = True,
) -> Analysis:
    """Read a recording and recompute every move the monitor measured (module docstring).

    ``settle_s``, ``band_m``, ``kv``, ``measure``: override what the bag records.
    ``keep_samples``: keep each move's (t, reference, position) for figures.
    Raises BagError for an unreadable input, NoFlexaxisTopicsError when it holds no flexaxis topic.
    """
    overrides = check_overrides(settle_s=settle_s, band_m=band_m, kv=kv, measure=measure)
    bag = open_bag(path)
    declared = declared_topics(bag)  # without metadata.yaml, one pass that also reads the metadata records
    notes: list[str] = []
    custom = bag_custom_data(bag)
    settings = tracker_settings(custom, overrides, notes)
    topics = _topics(declared, settings, notes, bool(bag.problems))
    analysis = _run(bag, topics, settings, custom, notes, keep_samples)
    analysis.bag_topics = dict(declared)
    return analysis


def _topics(declared: Mapping[str, str], settings: dict[str, Any], notes: list[str], damaged: bool) -> TopicSet:
    """The graph's topics; the measured one is the monitor's feedback topic when it had one."""
    try:
        topics = find_topics(declared, settings["measure"])
    except NoFlexaxisTopicsError:
        if damaged:  # a damaged bag that lost its declarations: report what was read
            return TopicSet("/", None, None, None, None, None)
        raise
    if settings["feedback_topic"]:
        return replace(topics, measured=settings["feedback_topic"] if settings["feedback_topic"] in declared else None)
    if topics.measured is None and topics.setpoint is not None:
        other = "encoder" if settings["measure"] == "load" else "load"
        alternative = find_topics(declared, other).measured
        if alternative is not None:
            notes.append(f"no {settings['measure']} topic recorded; measuring {alternative} instead")
            settings["measure"] = other
            topics = find_topics(declared, other)
    return topics


class _Recording:
    """What one pass over a bag gives beside the core's moves: samples, reports, counts, the plant, problems."""

    def __init__(self, settings: MonitorSettings) -> None:
        self.streams = {"setpoint": SampleStream(), "measured": SampleStream()}
        self.moves_started: list[MoveStart] = []
        self.core = MonitorCore(settings, on_problem=self.on_problem, on_sample=self.on_sample,
                                on_start=self.moves_started.append)
        self.results: list[MoveResult] = []
        self.reports: list[tuple[str, dict[str, Any]]] = []
        self.counts: Counter[str] = Counter()
        self.problems: list[str] = []
        self.bad_status = 0
        self.plant, self.kfv = "unknown", None

    def on_problem(self, kind: str, exc: Exception) -> None:
        if kind == "planner_status_undecodable":
            self.bad_status += 1
        elif kind == "planner_status":
            self.problems.append(f"planner status ignored: {exc}")
        elif kind == "move":
            self.problems.append(f"a move could not be measured: {exc}")

    def on_sample(self, stream: str, sample: Setpoint | EncoderSample) -> None:
        self.streams[stream].add(sample.stamp_ns, sample.joint_names, sample.position)

    def read(self, bag: BagReader, topics: TopicSet) -> None:
        """Every message in file order: the servo streams and planner events to the core, the rest kept."""
        core = self.core
        for message in bag.messages(topics.wanted):
            self.counts[message.topic] += 1
            if message.topic == topics.setpoint:
                self.results += core.setpoint(message.data, message.log_time_ns)
            elif message.topic == topics.measured:
                self.results += core.measured(message.data, message.log_time_ns)
            elif message.topic == topics.planner_status:
                self.results += core.planner_status(message.data, lambda data: deserialize_reports(data, message.type_name))
            else:
                statuses = _statuses(message.data, message.type_name)
                if statuses is None:
                    self.bad_status += 1
                elif message.topic == topics.move_report:
                    self.reports.extend((s.hardware_id, parse_report_values(s.values)) for s in statuses
                                        if s.name == MOVE_REPORT_NAME)
                elif message.topic == topics.axis_status:
                    core.axis_status(statuses)
                    self.plant = next((str(s.values["model"]) for s in statuses if s.values.get("model")), self.plant)
                    self.kfv = next((float(s.values["kfv"]) for s in statuses if _is_number(s.values.get("kfv"))), self.kfv)
        self.results += core.finish()

    def all_problems(self, bag: BagReader) -> list[str]:
        problems = list(bag.problems) + self.problems
        undecodable = Counter({name: 0 for name in ("setpoint", "measured position")})
        for kind, name in _STREAM_PROBLEMS.items():
            undecodable[name] += self.core.problems[kind]
        problems += [f"{count} {name} messages could not be decoded and were skipped" for name, count in undecodable.items() if count]
        if self.bad_status:
            problems.append(f"{self.bad_status} diagnostic messages could not be decoded and were skipped")
        return problems


def _run(bag: BagReader, topics: TopicSet, settings: dict[str, Any], custom: dict[str, str], notes: list[str],
         keep_samples: bool) -> Analysis:
    recording = _Recording(monitor_settings(settings))
    recording.read(bag, topics)
    measured_what = f"measured positions ({settings['feedback_topic']})" if settings["feedback_topic"] else "measured positions"
    for what, topic in (("setpoints", topics.setpoint), (measured_what, topics.measured),
                        ("planner events", topics.planner_status)):
        if topic is None:
            notes.append(f"no {what} topic in the bag")
    if topics.move_report is None:
        notes.append("the bag holds no monitor move reports; nothing to compare with")
    kfv = recording.kfv if recording.kfv is not None else plant_kfv(custom)
    if kfv is None:
        notes.append(f"neither the axis status nor the bag states the plant's kfv; stating the nominal axis's {NOMINAL_KFV!r}")
        kfv = NOMINAL_KFV
    analysis = Analysis(
        path=bag.path,
        files=list(bag.files),
        topics=topics,
        settings=settings,
        message_counts=dict(recording.counts),
        problems=recording.all_problems(bag),
        notes=notes,
        plant=recording.plant,
        plant_kfv=kfv,
        custom_data=custom,
        streams=_stream_counts(recording.core, custom),
    )
    analysis.moves, analysis.unmatched_reports = _moves(
        recording.results, recording.reports, recording.streams["setpoint"], recording.streams["measured"],
        recording.moves_started, settings, recording.core.settings.period_ns, keep_samples
    )
    return analysis


def _is_number(value: Any) -> bool:
    try:
        return math.isfinite(float(value)) and float(value) >= 0
    except (TypeError, ValueError):
        return False


def _statuses(data: bytes, type_name: str) -> list[Report] | None:
    """The statuses of a recorded status message; None if it does not decode."""
    try:
        return deserialize_reports(data, type_name)
    except (BagError, ContractError, AttributeError, TypeError):
        return None


def _stream_counts(core: MonitorCore, custom: Mapping[str, str]) -> dict[str, dict[str, dict[str, int]]]:
    out: dict[str, dict[str, dict[str, int]]] = {}
    for name, check in (("setpoint", core.setpoint_check), ("measured", core.measured_check)):
        recorded = {}
        for key in ("received", "lost", "duplicates", "out_of_order"):
            text = custom.get(f"{name}_{key}")
            if text is not None and text.lstrip("-").isdigit():
                recorded[key] = int(text)
        out[name] = {"recomputed": check.as_values(), "recorded": recorded}
    return out


def _moves(
    results: list[MoveResult],
    reports: list[tuple[str, dict[str, Any]]],
    setpoints: SampleStream,
    measured: SampleStream,
    started: list[MoveStart],
    settings: Mapping[str, Any],
    period_ns: int,
    keep_samples: bool,
) -> tuple[list[MoveAnalysis], list[dict[str, Any]]]:
    by_key = {(hw, v.get("move_id"), v.get("start_stamp_ns")): v for hw, v in reports}
    used: set[tuple[Any, ...]] = set()
    next_start = {id(m): n.start_ns for m, n in zip(started, started[1:])}
    moves = []
    for result in results:
        key = (result.joint, result.values["move_id"], result.values["start_stamp_ns"])
        monitor = by_key.get(key)
        if monitor is not None:
            used.add(key)
        j = result.move.joint_names.index(result.joint)
        samples = move_samples(result.move, result.joint, setpoints, measured, settings["settle_s"], period_ns,
                               next_start.get(id(result.move)))
        first = setpoints.first_from(result.joint, result.move.start_ns)
        distance = abs(float(result.move.targets[j]) - first) if math.isfinite(first) else math.nan
        moves.append(
            MoveAnalysis(
                move=result.move,
                joint=result.joint,
                values=dict(result.values),
                distance_m=distance,
                monitor=monitor,
                mismatches=compare_values(result.values, monitor) if monitor is not None else (),
                samples=samples if keep_samples else None,
            )
        )
    unmatched = [{"joint": hw, **v} for hw, v in reports if (hw, v.get("move_id"), v.get("start_stamp_ns")) not in used]
    return moves, unmatched
