"""Recompute the monitor's move metrics from a recording (``flexaxis analyze``).

:func:`analyze_bag` reads a bag written by the monitor (a rosbag2 directory or one
``.mcap`` file) and feeds its setpoints, measured positions and planner events to the
monitor's own :class:`~flexaxis_sim.measure.move_tracker.MoveTracker`, in the order of the file,
which is the order the monitor handled them (it records a message, then handles it).
The same code on the same samples in the same order gives the same moves and metrics,
so each recomputed move is compared with the report the monitor recorded for it on
``flexaxis/move_report``; values agree when they are equal or within
:data:`MATCH_REL_TOL` relative (NaN matches NaN).

The tracker's settings (``settle_s``, ``band_m``, ``kv``, ``kfv``, the measured topic,
the servo rate) come from the bag's ``custom_data`` (``monitor.*``), or the monitor's
defaults when a bag lacks them. Parameters changed on a running monitor are not in the
bag: moves measured after such a change will not match.

A damaged bag (cut off, corrupt chunks, undecodable messages) is analysed as far as it
can be read, and ``Analysis.problems`` says what was wrong; an input that is not a
recording (:class:`~flexaxis_sim.bag.reader.BagError`) or holds no flexaxis servo topic
(:class:`AnalysisError`) raises, with the reason.
"""

from __future__ import annotations

import math
from array import array
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from flexaxis_msgs_py import topics as topic_names
from flexaxis_msgs_py.cdr import decode_joint_state, decode_setpoint
from flexaxis_msgs_py.convert import EncoderSample, Report, Setpoint, reports_from_msg
from flexaxis_msgs_py.moves import MOVE_REPORT_NAME, REPORT_KEYS, MoveStart, move_start_from_report
from flexaxis_msgs_py.checks import ContractError
from flexaxis_sim.bag.reader import Bag, BagError, deserialize, open_bag
from flexaxis_sim.measure.move_tracker import MoveResult, MoveTracker
from flexaxis_sim.measure.stream_check import StreamCheck

__all__ = [
    "MATCH_ABS_TOL",
    "MATCH_REL_TOL",
    "MONITOR_DEFAULTS",
    "Analysis",
    "AnalysisError",
    "MoveAnalysis",
    "MoveSamples",
    "TopicSet",
    "analyze_bag",
    "bag_custom_data",
    "compare_values",
    "declared_topics",
    "find_topics",
    "parse_report_values",
]

MATCH_REL_TOL = 1e-9
"""Relative tolerance of recomputed against reported metrics."""
MATCH_ABS_TOL = 1e-15
"""Absolute floor (m or s) for values at round-off level, e.g. a residual of 1e-12 m."""

MONITOR_DEFAULTS: dict[str, Any] = {
    "settle_s": 1.5,
    "band_m": 2e-4,
    "kv": 14.0,
    "kfv": 1.0,
    "measure": "load",
    "pacing": "realtime",
    "servo_rate_hz": 1000.0,
}
"""The monitor's parameter defaults (monitor_node.MONITOR_PARAMS), used when a bag lacks them."""

_FLOAT_SETTINGS = ("settle_s", "band_m", "kv", "kfv", "servo_rate_hz")
_INT_KEYS = frozenset(("move_id", "start_stamp_ns", "lost_setpoints", "lost_encoder"))
_BOOL_KEYS = frozenset(("settled", "preempted"))
_TEXT_KEYS = frozenset(("law", "case"))
_SUFFIXES = {
    "setpoint": topic_names.SETPOINT,
    "joint_states": topic_names.JOINT_STATES,
    "load_states": topic_names.LOAD_STATES,
    "planner_status": topic_names.PLANNER_STATUS,
    "move_report": topic_names.MOVE_REPORT,
    "axis_status": topic_names.AXIS_STATUS,
}


class AnalysisError(ValueError):
    """The recording holds nothing to analyse (no flexaxis setpoint or planner topic)."""


@dataclass(frozen=True)
class TopicSet:
    """The recorded topic names of one flexaxis graph (one namespace); None if not recorded."""

    namespace: str
    setpoint: str | None
    measured: str | None
    planner_status: str | None
    move_report: str | None
    axis_status: str | None

    @property
    def wanted(self) -> list[str]:
        return [t for t in (self.setpoint, self.measured, self.planner_status, self.move_report, self.axis_status) if t]


@dataclass
class MoveSamples:
    """One joint's samples of a move, as plotted: t (s from the move's first setpoint), m, m."""

    t: np.ndarray
    reference: np.ndarray
    position: np.ndarray


@dataclass
class MoveAnalysis:
    """One joint's move: recomputed metrics, the monitor's report of it, and its samples."""

    move: MoveStart
    joint: str
    values: dict[str, Any]
    """What :class:`MoveTracker` computes from the bag (the keys of a move report)."""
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
    """What :func:`analyze_bag` found in one recording."""

    path: Path
    files: list[Path]
    topics: TopicSet
    settings: dict[str, Any]
    """The tracker settings used (settle_s, band_m, kv, kfv, measure, pacing, servo_rate_hz)."""
    message_counts: dict[str, int]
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


# -- topics and settings ------------------------------------------------------------------------


def find_topics(names: Iterable[str], measure: str = "load") -> TopicSet:
    """The flexaxis topics among recorded ``names``, in one namespace.

    The namespace is the one of the monitor's ``flexaxis/move_report`` if recorded, else
    of the first ``flexaxis/setpoint`` (or ``flexaxis/planner_status``) in sorted order.
    ``measure`` picks load_states ("load") or joint_states ("encoder").
    """
    if measure not in ("load", "encoder"):
        raise ValueError(f"measure must be 'load' or 'encoder', got {measure!r}")
    names = sorted(set(names))
    prefixes: dict[str, list[str]] = {key: [] for key in _SUFFIXES}
    for name in names:
        for key, suffix in _SUFFIXES.items():
            if name == "/" + suffix or name.endswith("/" + suffix):
                prefixes[key].append(name[: len(name) - len(suffix)])
    for key in ("move_report", "setpoint", "planner_status"):
        if prefixes[key]:
            namespace = prefixes[key][0]
            break
    else:
        raise AnalysisError(
            "not a flexaxis recording: no topic ends in flexaxis/setpoint or flexaxis/planner_status "
            f"(topics: {names or 'none'})"
        )

    def pick(key: str) -> str | None:
        return namespace + _SUFFIXES[key] if namespace in prefixes[key] else None

    return TopicSet(
        namespace=namespace,
        setpoint=pick("setpoint"),
        measured=pick("load_states" if measure == "load" else "joint_states"),
        planner_status=pick("planner_status"),
        move_report=pick("move_report"),
        axis_status=pick("axis_status"),
    )


def _sibling_metadata(file: Path) -> dict[str, Any] | None:
    """The bag information of the metadata.yaml beside ``file`` if it lists that file."""
    try:
        loaded = yaml.safe_load((file.parent / "metadata.yaml").read_text(encoding="utf-8"))
        info = loaded["rosbag2_bagfile_information"]
        listed = [Path(str(p)).name for p in info["relative_file_paths"]]
    except (OSError, yaml.YAMLError, KeyError, TypeError):
        return None
    return info if isinstance(info, dict) and file.name in listed else None


def bag_custom_data(bag: Bag) -> dict[str, str]:
    """custom_data of metadata.yaml (the bag's, or the one beside a single .mcap of a bag directory),
    else of the last rosbag2 metadata record (written when a file is finished)."""
    metadata = bag.metadata if bag.metadata is not None or bag.path.is_dir() else _sibling_metadata(bag.path)
    if metadata is not None and isinstance(metadata.get("custom_data"), dict):
        return {str(k): str(v) for k, v in metadata["custom_data"].items()}
    for name, record in reversed(bag.metadata_records):
        if name != "rosbag2" or "serialized_metadata" not in record:
            continue
        try:
            info = yaml.safe_load(record["serialized_metadata"])
        except yaml.YAMLError:
            continue
        if isinstance(info, dict):
            info = info.get("rosbag2_bagfile_information", info)
        if isinstance(info, dict) and isinstance(info.get("custom_data"), dict):
            return {str(k): str(v) for k, v in info["custom_data"].items()}
    return {}


def _settings(custom: Mapping[str, str], overrides: Mapping[str, Any], notes: list[str]) -> dict[str, Any]:
    """The tracker settings: overrides, else monitor.* custom data, else the monitor defaults."""
    settings: dict[str, Any] = {}
    for name, default in MONITOR_DEFAULTS.items():
        if overrides.get(name) is not None:
            settings[name] = overrides[name]
            continue
        text = custom.get(f"monitor.{name}")
        if text is None:
            notes.append(f"the bag does not record monitor.{name}; using the monitor default {default!r}")
            settings[name] = default
            continue
        if name in _FLOAT_SETTINGS:
            try:
                value = float(text)
            except ValueError:
                value = math.nan
            if not (math.isfinite(value) and (value > 0 or (name == "kfv" and value >= 0))):
                notes.append(f"monitor.{name} = {text!r} is not a valid number; using the default {default!r}")
                value = default
            settings[name] = value
        else:
            settings[name] = text
    for name in ("settle_s", "band_m", "kv", "servo_rate_hz"):
        value = settings[name]
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    if not (math.isfinite(settings["kfv"]) and settings["kfv"] >= 0):
        raise ValueError(f"kfv must be a finite number >= 0, got {settings['kfv']!r}")
    if settings["measure"] not in ("load", "encoder"):
        notes.append(f"monitor.measure = {settings['measure']!r} is unknown; measuring the load")
        settings["measure"] = "load"
    return settings


# -- report values ------------------------------------------------------------------------------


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


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, bool) or isinstance(b, bool) or isinstance(a, str) or isinstance(b, str):
        return a == b
    try:
        x, y = float(a), float(b)
    except (TypeError, ValueError):
        return a == b
    if math.isnan(x) or math.isnan(y):
        return math.isnan(x) and math.isnan(y)
    return x == y or math.isclose(x, y, rel_tol=MATCH_REL_TOL, abs_tol=MATCH_ABS_TOL)


def compare_values(recomputed: Mapping[str, Any], reported: Mapping[str, Any],
                   keys: Sequence[str] = REPORT_KEYS) -> tuple[str, ...]:
    """The keys whose values differ (a key missing on one side differs)."""
    return tuple(k for k in keys if k not in recomputed or k not in reported or not _same(recomputed[k], reported[k]))


# -- sample collection --------------------------------------------------------------------------


class _Stream:
    """Every sample of one stream, per joint, in arrival order (for figures and distances)."""

    def __init__(self, period_ns: int) -> None:
        self.check = StreamCheck(period_ns)
        self.stamps: dict[str, array] = {}
        self.values: dict[str, array] = {}
        self.undecodable = 0
        self._sorted: dict[str, tuple[np.ndarray, np.ndarray]] = {}

    def add(self, stamp_ns: int, names: Sequence[str], position: np.ndarray) -> None:
        self.check.observe(stamp_ns)
        for name, value in zip(names, position.tolist()):
            if name not in self.stamps:
                self.stamps[name], self.values[name] = array("q"), array("d")
            self.stamps[name].append(stamp_ns)
            self.values[name].append(value)

    def series(self, joint: str) -> tuple[np.ndarray, np.ndarray]:
        """(stamps, values) of a joint, sorted by stamp, one value per stamp (the first received)."""
        if joint not in self._sorted:
            stamps = np.frombuffer(self.stamps.get(joint, array("q")), dtype=np.int64)
            values = np.frombuffer(self.values.get(joint, array("d")), dtype=float)
            unique, first = np.unique(stamps, return_index=True)
            self._sorted[joint] = (unique, values[first])
        return self._sorted[joint]


def _per_joint_value(text: Any, index: int) -> float:
    if text is None:
        return math.nan
    parts = str(text).split(",")
    try:
        return float(parts[index] if len(parts) > 1 else parts[0])
    except (ValueError, IndexError):
        return math.nan


# -- the analysis -------------------------------------------------------------------------------


def analyze_bag(
    path: str | Path,
    *,
    settle_s: float | None = None,
    band_m: float | None = None,
    kv: float | None = None,
    kfv: float | None = None,
    measure: str | None = None,
    keep_samples: bool = True,
) -> Analysis:
    """Read a recording and recompute every move the monitor measured (module docstring).

    ``settle_s``, ``band_m``, ``kv``, ``kfv``, ``measure``: override what the bag records.
    ``keep_samples``: keep each move's (t, reference, position) for figures.
    Raises BagError for an unreadable input, AnalysisError when it holds no flexaxis topic.
    """
    for name, value in (("settle_s", settle_s), ("band_m", band_m), ("kv", kv)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a finite number > 0, got {value}")
    if kfv is not None and not (math.isfinite(kfv) and kfv >= 0):
        raise ValueError(f"kfv must be a finite number >= 0, got {kfv}")
    if measure is not None and measure not in ("load", "encoder"):
        raise ValueError(f"measure must be 'load' or 'encoder', got {measure!r}")

    bag = open_bag(path)
    declared = declared_topics(bag)  # without metadata.yaml, one pass that also reads the metadata records
    notes: list[str] = []
    custom = bag_custom_data(bag)
    overrides = {"settle_s": settle_s, "band_m": band_m, "kv": kv, "kfv": kfv, "measure": measure}
    settings = _settings(custom, overrides, notes)
    try:
        topics = find_topics(declared, settings["measure"])
    except AnalysisError:
        if bag.problems:  # a damaged bag that lost its declarations: report what was read
            topics = TopicSet("/", None, None, None, None, None)
        else:
            raise
    if topics.measured is None and topics.setpoint is not None:
        other = "encoder" if settings["measure"] == "load" else "load"
        alternative = find_topics(declared, other).measured
        if alternative is not None:
            notes.append(f"no {settings['measure']} topic recorded; measuring {alternative} instead")
            settings["measure"] = other
            topics = find_topics(declared, other)
    return _run(bag, topics, settings, custom, notes, keep_samples)


def declared_topics(bag: Bag) -> dict[str, str]:
    """Topic name -> type name, from metadata.yaml, else from one pass over the Channel records.

    Without metadata.yaml, that pass also collects the files' metadata records
    (where :func:`bag_custom_data` finds the custom data of a single .mcap).
    """
    names: dict[str, str] = {}
    if bag.metadata is not None:
        for entry in bag.metadata.get("topics_with_message_count") or []:
            try:
                names[str(entry["topic_metadata"]["name"])] = str(entry["topic_metadata"]["type"])
            except (KeyError, TypeError):
                continue
    if not names or bag.metadata is None:
        for _ in bag.messages(()):
            pass
        names = {name: info.type_name for name, info in bag.topics.items()}
    return names


def _run(bag: Bag, topics: TopicSet, settings: dict[str, Any], custom: dict[str, str], notes: list[str],
         keep_samples: bool) -> Analysis:
    period_ns = round(1e9 / settings["servo_rate_hz"])
    tracker = MoveTracker(
        period_ns,
        settle_s=settings["settle_s"],
        band_m=settings["band_m"],
        metric_options={"kv": settings["kv"], "kfv": settings["kfv"]},
    )
    setpoints, measured = _Stream(period_ns), _Stream(period_ns)
    results: list[MoveResult] = []
    reports: list[tuple[str, dict[str, Any]]] = []
    counts: Counter[str] = Counter()
    extra_problems: list[str] = []
    bad_status = 0
    plant = "unknown"
    moves_started: list[MoveStart] = []

    def feed(call: Any, *args: Any) -> None:
        try:
            results.extend(call(*args))
        except ValueError as exc:  # a move whose samples the metrics refuse
            extra_problems.append(f"a move could not be measured: {exc}")

    for message in bag.messages(topics.wanted):
        counts[message.topic] += 1
        if message.topic == topics.setpoint:
            try:
                sample: Setpoint | EncoderSample = decode_setpoint(message.data)
            except ContractError:
                setpoints.undecodable += 1
                continue
            setpoints.add(sample.stamp_ns, sample.joint_names, sample.position)
            feed(tracker.add_setpoint, sample)
        elif message.topic == topics.measured:
            try:
                sample = decode_joint_state(message.data)
            except ContractError:
                measured.undecodable += 1
                continue
            measured.add(sample.stamp_ns, sample.joint_names, sample.position)
            feed(tracker.add_encoder, sample)
        else:
            statuses = _statuses(message.data, message.type_name)
            if statuses is None:
                bad_status += 1
                continue
            if message.topic == topics.planner_status:
                try:  # as the monitor does: a bad move event ends this message
                    for status in statuses:
                        move = move_start_from_report(status)
                        if move is not None:
                            moves_started.append(move)
                            feed(tracker.start, move)
                except ContractError as exc:
                    extra_problems.append(f"planner status ignored: {exc}")
            elif message.topic == topics.move_report:
                reports.extend((s.hardware_id, parse_report_values(s.values)) for s in statuses if s.name == MOVE_REPORT_NAME)
            elif message.topic == topics.axis_status:
                plant = next((str(s.values["model"]) for s in statuses if s.values.get("model")), plant)
    feed(tracker.finish)

    problems = list(bag.problems) + extra_problems
    for name, stream in (("setpoint", setpoints), ("measured position", measured)):
        if stream.undecodable:
            problems.append(f"{stream.undecodable} {name} messages could not be decoded and were skipped")
    if bad_status:
        problems.append(f"{bad_status} diagnostic messages could not be decoded and were skipped")
    for what, topic in (("setpoints", topics.setpoint), ("measured positions", topics.measured),
                        ("planner events", topics.planner_status)):
        if topic is None:
            notes.append(f"no {what} topic in the bag")
    if topics.move_report is None:
        notes.append("the bag holds no monitor move reports; nothing to compare with")

    analysis = Analysis(
        path=bag.path,
        files=list(bag.files),
        topics=topics,
        settings=settings,
        message_counts=dict(counts),
        problems=problems,
        notes=notes,
        plant=plant,
        custom_data=custom,
        streams=_stream_counts(setpoints, measured, custom),
    )
    analysis.moves, analysis.unmatched_reports = _moves(
        results, reports, setpoints, measured, moves_started, settings, period_ns, keep_samples
    )
    return analysis


def _statuses(data: bytes, type_name: str) -> list[Report] | None:
    try:
        return reports_from_msg(deserialize(data, type_name or "diagnostic_msgs/msg/DiagnosticArray"))
    except (BagError, ContractError, AttributeError, TypeError):
        return None


def _stream_counts(setpoints: _Stream, measured: _Stream, custom: Mapping[str, str]) -> dict[str, dict[str, dict[str, int]]]:
    out: dict[str, dict[str, dict[str, int]]] = {}
    for name, stream in (("setpoint", setpoints), ("measured", measured)):
        recorded = {}
        for key in ("received", "lost", "duplicates", "out_of_order"):
            text = custom.get(f"{name}_{key}")
            if text is not None and text.lstrip("-").isdigit():
                recorded[key] = int(text)
        out[name] = {"recomputed": stream.check.as_values(), "recorded": recorded}
    return out


def _moves(
    results: list[MoveResult],
    reports: list[tuple[str, dict[str, Any]]],
    setpoints: _Stream,
    measured: _Stream,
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
        samples = _samples(result.move, result.joint, setpoints, measured, settings, period_ns,
                           next_start.get(id(result.move)))
        first = _first_setpoint(setpoints, result.joint, result.move.start_ns)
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


def _first_setpoint(setpoints: _Stream, joint: str, start_ns: int) -> float:
    stamps, values = setpoints.series(joint)
    k = int(np.searchsorted(stamps, start_ns))
    return float(values[k]) if k < stamps.size else math.nan


def _samples(move: MoveStart, joint: str, setpoints: _Stream, measured: _Stream, settings: Mapping[str, Any],
             period_ns: int, next_start_ns: int | None) -> MoveSamples | None:
    """The move's window as the tracker cuts it (start to T_f + settle_s), up to the next move."""
    end_ns = move.start_ns + round((move.duration_s + settings["settle_s"]) / (period_ns * 1e-9)) * period_ns
    if next_start_ns is not None:
        end_ns = min(end_ns, next_start_ns - 1)
    s_stamps, s_values = setpoints.series(joint)
    m_stamps, m_values = measured.series(joint)
    both, i, k = np.intersect1d(s_stamps, m_stamps, assume_unique=True, return_indices=True)
    keep = (both >= move.start_ns) & (both <= end_ns)
    if not np.any(keep):
        return None
    return MoveSamples(
        t=(both[keep] - move.start_ns) * 1e-9,
        reference=s_values[i[keep]],
        position=m_values[k[keep]],
    )


# -- configuration ------------------------------------------------------------------------------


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
    events); kv, kfv, settle_s, band_m, measure, pacing, servo_rate_hz: the monitor's settings;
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
        "kfv": settings["kfv"],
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
