"""``flexaxis identify BAG --sweep``'s core: a recorded excitation in, each joint's frequency response and modes out.

The input is the commanded position (a setpoint topic: the planner's ``flexaxis/setpoint`` or any
JointTrajectory or JointState topic), the output the measured position (a JointState topic). Both
are resampled by linear interpolation onto one grid, the setpoints' median period over the span
both cover (``--from``/``--to`` cut it), and analysed by :mod:`.response`; the laws are scored on
the response by :func:`.recommend.score_on_response`. Pure, no ROS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flexaxis_msgs_py.checks import require_in_range, require_positive, require_tolerance
from flexaxis_sim.bag.foreign import open_recording
from flexaxis_sim.identify.recommend import LawScore, score_on_response
from flexaxis_sim.identify.response import FrequencyResponse, ResponseMode, fit_modes, frequency_response
from flexaxis_sim.identify.signals import JOINT_STATE, SETPOINT_TYPES, pick_topic, read_joint_states, read_setpoints

__all__ = ["SweepOptions", "JointSweep", "SweepIdentification", "identify_sweep"]

NS = 1e-9
_SETPOINT_SUFFIX = "flexaxis/setpoint"


@dataclass(frozen=True)
class SweepOptions:
    """What to read and how (the verb's options)."""

    setpoint_topic: str | None = None
    topic: str | None = None
    joints: tuple[str, ...] = ()
    t_from: float | None = None
    t_to: float | None = None
    resolution_hz: float = 0.1
    band_hz: tuple[float, float] | None = None
    delay_s: float | None = None
    tolerance: float = 0.05
    margin: float = 0.8


@dataclass
class JointSweep:
    """One joint: its response, the modes in it, every law's score and the one recommended."""

    name: str
    period_s: float
    samples: int
    response: FrequencyResponse | None = None
    modes: list[ResponseMode] = field(default_factory=list)
    scores: list[LawScore] = field(default_factory=list)
    best: LawScore | None = None
    note: str = ""


@dataclass
class SweepIdentification:
    """The result of :func:`identify_sweep`."""

    path: Path
    reader: str
    setpoint_topic: str
    topic: str
    joints: dict[str, JointSweep]
    problems: list[str] = field(default_factory=list)


def _check(options: SweepOptions) -> None:
    for name, value in (("--from", options.t_from), ("--to", options.t_to)):
        if value is not None and not (math.isfinite(value) and value >= 0):
            raise ValueError(f"--from and --to must be finite times >= 0 s, got {name} {value!r}")
    if options.t_from is not None and options.t_to is not None and not options.t_to > options.t_from:
        raise ValueError(f"--to must be > --from ({options.t_from:g} s), got {options.t_to:g} s")
    require_positive("--resolution", options.resolution_hz)
    require_tolerance("--tolerance", options.tolerance)
    require_in_range("--margin", options.margin, 0.0, 1.0, low_inclusive=False)


def _setpoint_topic(topics: dict[str, str], asked: str | None) -> str:
    if asked is not None:
        for name in (asked, asked if asked.startswith("/") else "/" + asked):
            if name in topics:
                return name
        raise ValueError(f"--setpoint-topic {asked}: no such topic in the recording (topics: {sorted(topics) or 'none'})")
    found = sorted(n for n, kind in topics.items() if n.endswith(_SETPOINT_SUFFIX) and kind in SETPOINT_TYPES)
    if not found:
        raise ValueError("the recording holds no flexaxis/setpoint topic: name the commanded positions with "
                         f"--setpoint-topic (a {' or '.join(SETPOINT_TYPES)} topic; topics: {sorted(topics) or 'none'})")
    return found[0]


def _on_one_grid(setpoint: tuple[np.ndarray, np.ndarray], measured: tuple[np.ndarray, np.ndarray], origin: int,
                 options: SweepOptions) -> tuple[float, np.ndarray, np.ndarray]:
    """Setpoint and measurement interpolated onto the setpoints' median period over the span both cover."""
    ts, xs = (setpoint[0] - origin) * NS, setpoint[1]
    tm, xm = (measured[0] - origin) * NS, measured[1]
    if ts.size < 16 or tm.size < 16:
        raise ValueError(f"too few samples ({ts.size} setpoints, {tm.size} measurements)")
    period = float(np.median(np.diff(ts)))
    start = max(ts[0], tm[0], options.t_from if options.t_from is not None else -math.inf)
    stop = min(ts[-1], tm[-1], options.t_to if options.t_to is not None else math.inf)
    if not stop - start > 16 * period:
        raise ValueError(f"setpoints and measurements overlap over {max(stop - start, 0.0):.3g} s only")
    grid = start + period * np.arange(int((stop - start) / period) + 1)
    return period, np.interp(grid, ts, xs), np.interp(grid, tm, xm)


def identify_sweep(path: str | Path, options: SweepOptions = SweepOptions()) -> SweepIdentification:
    """Each joint's frequency response, modes and law scores from a recorded sweep (module docs).

    ValueError (one line) when the input cannot be used: no such topic, a topic of another type,
    no joint in both topics."""
    _check(options)
    recording = open_recording(path)
    setpoint_topic = _setpoint_topic(recording.topics, options.setpoint_topic)
    topic = pick_topic(recording, options.topic, JOINT_STATE, "--topic")
    joints = list(options.joints) or None
    setpoints = read_setpoints(recording, setpoint_topic, joints)
    measured = read_joint_states(recording, topic, "position", joints)
    names = [n for n in setpoints.series if n in measured.series]
    if not names:
        raise ValueError(f"no joint is in both {setpoint_topic} ({sorted(setpoints.series) or 'none'}) and {topic} "
                         f"({sorted(measured.series) or 'none'})")
    origin = min(int(s[0][0]) for sig in (setpoints, measured) for s in sig.series.values() if s[0].size)
    out: dict[str, JointSweep] = {}
    for name in names:
        try:
            period, u, y = _on_one_grid(setpoints.series[name], measured.series[name], origin, options)
        except ValueError as exc:
            out[name] = JointSweep(name, math.nan, 0, note=str(exc))
            continue
        result = JointSweep(name, period, u.size)
        try:
            result.response = frequency_response(u, y, period, resolution_hz=options.resolution_hz,
                                                 band_hz=options.band_hz, delay_s=options.delay_s)
        except ValueError as exc:
            result.note = str(exc)
            out[name] = result
            continue
        result.modes = fit_modes(result.response)
        if not result.modes:
            result.note = "no mode found in the response (no coherent peak in the band)"
        result.scores, result.best = score_on_response(result.response, result.modes, tolerance=options.tolerance,
                                                       margin=options.margin)
        out[name] = result
    return SweepIdentification(recording.path, recording.reader, setpoint_topic, topic, out, list(recording.problems))
