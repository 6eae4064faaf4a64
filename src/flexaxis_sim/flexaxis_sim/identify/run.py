"""``flexaxis identify``'s core: a recording in, the modes of each joint out (pure, no ROS).

Where the moves come from:

- **the planner's events** when the recording holds them (a flexaxis recording): the
  monitor's own windows (``analysis.recompute``), and the free response is the error
  x_ref - x after T_f (:func:`~flexaxis_sim.measure.metrics.free_error`), exactly what
  the monitor identifies, so both give the same numbers; with ``--topic``/``--imu``/
  ``--field`` other than the monitor's, the events' windows cut that signal instead;
- **the data itself** otherwise (:mod:`.moves`): rest, motion, rest in the positions of
  the JointState topic; an Imu signal is cut by the moves of that topic's joints.

Each free response is resampled at its median period when the stamps jitter
(:func:`~flexaxis_sim.measure.identification.uniform_samples`), identified
(:mod:`.modes`), and the moves of a joint are combined into its modes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flexaxis_sim.bag.foreign import Recording, open_recording
from flexaxis_sim.bag.topics import NoFlexaxisTopicsError, find_topics
from flexaxis_sim.identify.modes import JointMode, MoveModes, combine_moves, identify_window
from flexaxis_sim.identify.moves import Detection, MoveWindow, find_moves
from flexaxis_sim.identify.signals import IMU, JOINT_STATE, Signals, pick_topic, read_imu, read_joint_states
from flexaxis_sim.measure.identification import uniform_samples
from flexaxis_sim.measure.metrics import free_error

__all__ = ["IdentifyOptions", "JointResult", "Identification", "NoMoveError", "identify_recording"]

NS = 1e-9


class NoMoveError(ValueError):
    """No joint of the recording moves (rest, motion, rest) in the chosen time range."""


@dataclass(frozen=True)
class IdentifyOptions:
    """What to read and how (the verb's options)."""

    topic: str | None = None
    joints: tuple[str, ...] = ()
    quantity: str = "position"
    imu: str | None = None
    axis: str = "x"
    t_from: float | None = None
    t_to: float | None = None
    order: int = 8
    max_modes: int = 3
    frequency_range_hz: tuple[float, float] = (0.1, math.inf)
    window_s: float = 2.0


@dataclass
class JointResult:
    """One joint (or Imu axis): its moves, each with the modes found, and the combined modes."""

    name: str
    moves: list[MoveModes] = field(default_factory=list)
    modes: list[JointMode] = field(default_factory=list)
    moved: bool = True
    cut_short: int = 0
    note: str = ""


@dataclass
class Identification:
    """The result of :func:`identify_recording`."""

    path: Path
    reader: str
    topic: str
    quantity: str
    moves_from: str  # "planner events" or "data"
    joints: dict[str, JointResult]
    problems: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def _check(options: IdentifyOptions) -> None:
    for name, value in (("--from", options.t_from), ("--to", options.t_to)):
        if value is not None and not (math.isfinite(value) and value >= 0):
            raise ValueError(f"{name} must be a finite time >= 0 s, got {value!r}")
    if options.t_from is not None and options.t_to is not None and not options.t_to > options.t_from:
        raise ValueError(f"--to must be > --from ({options.t_from:g} s), got {options.t_to:g} s")
    if not (isinstance(options.max_modes, int) and 1 <= options.max_modes <= 10):
        raise ValueError(f"--modes must be an integer in [1, 10], got {options.max_modes!r}")
    if not (math.isfinite(options.window_s) and 0.1 <= options.window_s <= 600):
        raise ValueError(f"--window must be in [0.1, 600] s, got {options.window_s!r}")


def identify_recording(path: str | Path, options: IdentifyOptions = IdentifyOptions()) -> Identification:
    """The modes of every joint of a recording (module docstring).

    ValueError (one line) when the input cannot be used: no such topic, a topic of another
    type, no message, no move found (:class:`NoMoveError`).
    """
    _check(options)
    recording = open_recording(path)
    if not recording.topics:
        raise ValueError(f"{path}: the recording holds no topic and no message")
    events = _planner_moves(recording)
    if events is not None and options.imu is None and options.topic is None and options.quantity == "position":
        return _from_monitor_windows(recording, options)
    return _from_signals(recording, options, events)


def _planner_moves(recording: Recording) -> list | None:
    """The planner's move events (MoveStart, in order) of a flexaxis recording; None without any."""
    try:
        topics = find_topics(recording.topics)
    except NoFlexaxisTopicsError:
        return None
    if topics.planner_status is None:
        return None
    from flexaxis_sim.analysis.recompute import analyze_bag

    try:
        analysis = analyze_bag(recording.path, keep_samples=False)
    except ValueError:  # not readable by the monitor's path (e.g. a copy in sqlite3)
        return None
    starts = {(m.move.move_id, m.move.start_ns): m.move for m in analysis.moves}
    return sorted(starts.values(), key=lambda move: move.start_ns) or None


def _in_range(start_s: float, options: IdentifyOptions) -> bool:
    return (options.t_from is None or start_s >= options.t_from) and (options.t_to is None or start_s <= options.t_to)


def _from_monitor_windows(recording: Recording, options: IdentifyOptions) -> Identification:
    from flexaxis_sim.analysis.recompute import analyze_bag

    analysis = analyze_bag(recording.path, keep_samples=True)
    settle_s = float(analysis.settings["settle_s"])
    origin = min(m.move.start_ns for m in analysis.moves) if analysis.moves else 0
    joints: dict[str, JointResult] = {}
    for moved in analysis.moves:
        if options.joints and moved.joint not in options.joints:
            continue
        result = joints.setdefault(moved.joint, JointResult(moved.joint))
        start_s = (moved.move.start_ns - origin) * NS
        if moved.samples is None or not _in_range(start_s, options):
            continue
        s = moved.samples
        # The window ends at T_f + settle_s already: cut nothing more, as the monitor does.
        tau, error, _, t_final_s = free_error(s.t, s.reference, s.position, moved.move.duration_s)
        window = MoveWindow(start_s, start_s + t_final_s, start_s + t_final_s, start_s + t_final_s + settle_s,
                            "planner", f"move {moved.move.move_id} ({moved.move.law})")
        if tau.size < 2:
            result.cut_short += 1
            continue
        ut, ue = uniform_samples(tau, error)
        move = MoveModes(window, ut, ue, float(moved.move.targets[moved.move.joint_names.index(moved.joint)]))
        result.moves.append(identify_window(move, order=options.order, max_modes=options.max_modes,
                                            frequency_range_hz=options.frequency_range_hz))
    topic = analysis.topics.measured or ""
    ident = Identification(recording.path, recording.reader, topic, "error x_ref - x after T_f", "planner events",
                           joints, list(recording.problems) + list(analysis.problems))
    return _finish(ident, options)


def _series_window(t: np.ndarray, values: np.ndarray, window: MoveWindow) -> tuple[np.ndarray, np.ndarray]:
    keep = (t >= window.free_start_s) & (t <= window.free_end_s)
    return t[keep], values[keep]


def _uniform_series(stamps_ns: np.ndarray, values: np.ndarray, origin_ns: int,
                    options: IdentifyOptions) -> tuple[np.ndarray, np.ndarray]:
    t = (stamps_ns - origin_ns) * NS
    keep = np.ones(t.size, dtype=bool)
    if options.t_from is not None:
        keep &= t >= options.t_from
    if options.t_to is not None:
        keep &= t <= options.t_to
    t, values = t[keep], values[keep]
    if t.size < 2:
        return t, values
    return uniform_samples(t, values)


def _from_signals(recording: Recording, options: IdentifyOptions, events: list | None) -> Identification:
    topic = None
    if options.imu is None or options.topic is not None or JOINT_STATE in recording.topics.values():
        topic = pick_topic(recording, options.topic, JOINT_STATE, "--topic")
    positions: Signals | None = None  # where the moves are found
    if options.imu is not None:
        signals = read_imu(recording, pick_topic(recording, options.imu, IMU, "--imu"), options.axis)
        if topic is not None:
            positions = read_joint_states(recording, topic, "position")
    else:
        assert topic is not None
        signals = read_joint_states(recording, topic, options.quantity, list(options.joints) or None)
        positions = signals if options.quantity == "position" else \
            read_joint_states(recording, topic, "position", list(signals.series) or None)
    if not signals.series:
        raise ValueError(f"{signals.topic}: no message with {signals.quantity} values was recorded")
    streams = [signals] + ([positions] if positions is not None and positions is not signals else [])
    origin = min(int(s[0][0]) for sig in streams for s in sig.series.values() if s[0].size)
    notes = []
    if signals.skipped:
        notes.append(f"{signals.skipped} samples of {signals.topic} were not finite or did not decode and were skipped")

    detections: dict[str, Detection] = {}
    if events is not None:
        moves_from = "planner events"
        windows = []
        for e in events:
            start = (e.start_ns - origin) * NS
            stop = start + e.duration_s
            windows.append(MoveWindow(start, stop, stop, stop + options.window_s, "planner", f"move {e.move_id} ({e.law})"))
        windows = [w for w in windows if _in_range(w.start_s, options)]
        detections = {name: Detection(windows, 0, bool(windows)) for name in signals.series}
    else:
        moves_from = "data"
        found = {}
        for name, (stamps, values) in (positions.series.items() if positions is not None else ()):
            found[name] = find_moves(*_uniform_series(stamps, values, origin, options), window_s=options.window_s)
        if options.imu is not None:
            if positions is None:
                raise ValueError(f"--imu {options.imu}: the recording holds no JointState topic whose moves would "
                                 "cut the acceleration, and no planner events")
            union = _union(list(found.values()), options.window_s)
            detections[f"imu_{options.axis}"] = Detection(union, sum(d.cut_short for d in found.values()), bool(union))
        else:
            detections = found

    joints: dict[str, JointResult] = {}
    for name, (stamps, values) in signals.series.items():
        detection = detections.get(name, Detection([], 0, False))
        result = JointResult(name, moved=detection.moved, cut_short=detection.cut_short)
        t, x = _uniform_series(stamps, values, origin, options)
        at = _uniform_series(*positions.series[name], origin, options) if positions and name in positions.series else None
        for window in detection.moves:
            wt, wx = _series_window(t, x, window)
            if wt.size < 24:
                result.cut_short += 1
                continue
            position = float(np.median(_series_window(*at, window)[1])) if at is not None else math.nan
            move = MoveModes(window, wt, wx, position)
            result.moves.append(identify_window(move, order=options.order, max_modes=options.max_modes,
                                                frequency_range_hz=options.frequency_range_hz))
        joints[name] = result
    ident = Identification(recording.path, recording.reader, signals.topic, signals.quantity, moves_from, joints,
                           list(recording.problems), notes)
    return _finish(ident, options)


def _union(detections: list[Detection], window_s: float) -> list[MoveWindow]:
    """The moves of several joints as one axis sees them: a motion of any joint, then rest of all."""
    spans = sorted((w.start_s, w.free_start_s) for d in detections for w in d.moves)
    merged: list[list[float]] = []
    for start, free in spans:
        if merged and start <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], free)
        else:
            merged.append([start, free])
    ends = {w.free_start_s: w.free_end_s for d in detections for w in d.moves}
    out = []
    for k, (start, free) in enumerate(merged):
        limit = merged[k + 1][0] if k + 1 < len(merged) else ends.get(free, free + window_s)
        out.append(MoveWindow(start, free, free, min(limit, free + window_s), "data", f"move {k + 1}"))
    return out


def _finish(ident: Identification, options: IdentifyOptions) -> Identification:
    """Combine each joint's moves; NoMoveError when no joint moved at all."""
    for result in ident.joints.values():
        found = [m for m in result.moves if m.modes]
        result.modes = combine_moves(result.moves, min_moves=max(1, math.ceil(0.5 * len(found))))
        if not result.moved and not result.moves:
            result.note = "does not move"
        elif not result.moves:
            result.note = "no complete move (every move was cut short)" if result.cut_short else "no move found"
        elif not found:
            below = [m for m in result.moves if m.note.startswith("below the noise")]
            result.note = ("no mode found in the free responses: " +
                           (below[0].note + (f" ({len(below)} of {len(result.moves)} moves)" if len(result.moves) > 1 else "")
                            if below else result.moves[0].note))
    if not any(r.moves for r in ident.joints.values()):
        span = "" if options.t_from is None and options.t_to is None else \
            f" between {options.t_from or 0:g} s and {options.t_to if options.t_to is not None else math.inf:g} s"
        raise NoMoveError(f"{ident.path}: no move (rest, motion, rest) found in {ident.topic}{span}")
    return ident
