"""Cut setpoint and encoder streams into moves and measure each one (pure, no ROS).

The monitor node feeds it live; ``flexaxis analyze`` feeds it a recording, so both
compute the same numbers from the same samples. A move opens with the planner's
``move_started`` event and closes when the encoder reaches start + T_f + settle_s,
or when the next move starts (the move is then marked preempted). Samples are
matched by stamp; what the stamps show missing is counted, never interpolated.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexaxis_msgs_py.convert import EncoderSample, Report, Setpoint
from flexaxis_msgs_py.moves import MOVE_REPORT_NAME, MoveStart, path_report_values
from flexaxis_sim.measure.metrics import hold_time_s, move_metrics

NS = 1e-9
BACKLOG_NS = 30_000_000_000
"""How long samples are kept for a window that opens after they arrived."""
MAX_MODE_DAMPING = 0.3
"""An identified damping ratio at or above this is not a flexible axis's structural mode."""
LATE_GRACE_NS = 2_000_000_000
"""How far past a window's end one stream may run before the window closes without the other (realtime
pacing, where a stream may lose its last samples). Lockstep loses nothing: a window there closes only
when both streams have passed its end (``late_grace_ns=None``); a stream gone for good is the monitor's
wall-clock watch to notice, not the other stream's lead, which in lockstep is only scheduling."""


@dataclass(frozen=True)
class MoveResult:
    """The metrics of one joint's move, in SI units, times from the move's first setpoint."""

    move: MoveStart
    joint: str
    values: Mapping[str, Any]

    def to_report(self) -> Report:
        """The report; samples lost in the window are named as the reason, apart from settling."""
        settled = bool(self.values.get("settled", False))
        lost = {what: int(self.values.get(f"lost_{what}", 0) or 0) for what in ("setpoints", "encoder")}
        message = (
            f"move {self.move.move_id} ({self.move.law}) on {self.joint}: "
            f"residual {self.values['residual_vibration_m'] * 1e3:.4f} mm, "
            + (f"cycle time {self.values['cycle_time_s']:.4f} s" if settled
               else "settling not measurable" if any(lost.values()) else "not settled in the window")
        )
        if any(lost.values()):
            message += (f"; measurement incomplete: {lost['setpoints']} setpoint(s) and {lost['encoder']} "
                        "measurement(s) of the window lost on the way to the monitor")
        level = "ok" if settled and not self.values.get("preempted") and not any(lost.values()) else "warn"
        return Report(MOVE_REPORT_NAME, message, level, self.joint, dict(self.values))


@dataclass
class _Stream:
    """One incoming stream: its latest stamp, and its last BACKLOG_NS of samples.

    Samples may arrive before the move_started event that opens their window
    (separate topics, no fixed order), so the window is filled from the backlog.
    """

    last_ns: int = -1
    recent: deque[tuple[int, np.ndarray]] = field(default_factory=deque)


@dataclass
class _OpenMove:
    move: MoveStart
    end_ns: int
    setpoints: dict[int, np.ndarray] = field(default_factory=dict)
    encoder: dict[int, np.ndarray] = field(default_factory=dict)


def late_grace_for(pacing: str) -> int | None:
    """The tracker's ``late_grace_ns`` for a pacing: LATE_GRACE_NS in realtime, None (wait for both) in lockstep."""
    return None if pacing == "lockstep" else LATE_GRACE_NS


class MoveTracker:
    """Collects the samples of the open move and measures it when its window closes."""

    def __init__(
        self,
        period_ns: int,
        *,
        settle_s: float = 1.5,
        band_m: float = 2e-4,
        kv: float | None = None,
        late_grace_ns: int | None = LATE_GRACE_NS,
    ) -> None:
        if period_ns <= 0:
            raise ValueError(f"period_ns must be > 0, got {period_ns}")
        if not (math.isfinite(settle_s) and settle_s > 0):
            raise ValueError(f"settle_s must be finite and > 0, got {settle_s}")
        if not (math.isfinite(band_m) and band_m > 0):
            raise ValueError(f"band_m must be finite and > 0, got {band_m}")
        self.period_ns = period_ns
        self.settle_s = settle_s
        self.band_m = band_m
        self.kv = kv  # the position-loop gain whose lag pole the fit includes (None: only the identified ones)
        self.late_grace_ns = late_grace_ns
        self._open: _OpenMove | None = None
        self._setpoints = _Stream()
        self._measured = _Stream()

    @property
    def open_move(self) -> MoveStart | None:
        return None if self._open is None else self._open.move

    def start(self, move: MoveStart) -> list[MoveResult]:
        """Open ``move``; a move still open is closed as preempted and returned."""
        results = self._close(preempted=True, cut_ns=move.start_ns - self.period_ns) if self._open is not None else []
        end_ns = move.start_ns + round((move.duration_s + self.settle_s) / (self.period_ns * NS)) * self.period_ns
        self._open = _OpenMove(move, end_ns)
        for stream, store in ((self._setpoints, self._open.setpoints), (self._measured, self._open.encoder)):
            store.update((stamp, p) for stamp, p in stream.recent
                         if move.start_ns <= stamp <= end_ns and p.shape == (len(move.joint_names),))
        return results + self._close_if_done()

    def add_setpoint(self, sample: Setpoint) -> list[MoveResult]:
        """Add one setpoint; returns the results of a move whose window it closes."""
        return self._add(self._setpoints, "setpoints", sample.stamp_ns, sample.position)

    def add_encoder(self, sample: EncoderSample) -> list[MoveResult]:
        """Add one measured position; returns the results of a move whose window it closes."""
        return self._add(self._measured, "encoder", sample.stamp_ns, sample.position)

    def _add(self, stream: _Stream, store: str, stamp_ns: int, values: np.ndarray) -> list[MoveResult]:
        position = np.asarray(values, dtype=float)
        stream.last_ns = max(stream.last_ns, stamp_ns)
        stream.recent.append((stamp_ns, position))
        while stream.recent[0][0] < stamp_ns - BACKLOG_NS:
            stream.recent.popleft()
        if (self._open is not None and self._open.move.start_ns <= stamp_ns <= self._open.end_ns
                and position.shape == (len(self._open.move.joint_names),)):  # another width is not this move's
            getattr(self._open, store)[stamp_ns] = position
        return self._close_if_done()

    def _close_if_done(self) -> list[MoveResult]:
        """Close the open window once both streams have passed its end.

        The two streams arrive on separate subscriptions, in no fixed order; a stream
        that has lost its last samples is waited for by ``late_grace_ns`` at most (lockstep: until it comes).
        """
        if self._open is None:
            return []
        end = self._open.end_ns
        both_past = min(self._setpoints.last_ns, self._measured.last_ns) >= end
        one_far_past = (self.late_grace_ns is not None
                        and max(self._setpoints.last_ns, self._measured.last_ns) >= end + self.late_grace_ns)
        return self._close(preempted=False) if both_past or one_far_past else []

    def finish(self) -> list[MoveResult]:
        """Close the open move with what has arrived (end of a recording)."""
        return self._close(preempted=False) if self._open is not None else []

    def _expected(self, move: MoveStart, last_ns: int) -> int:
        """Grid stamps from the move's start to ``last_ns`` (none before the start)."""
        return max(0, (last_ns - move.start_ns) // self.period_ns + 1)

    def _close(self, preempted: bool, cut_ns: int | None = None) -> list[MoveResult]:
        """Measure the open move. A preempted move expects, per stream, only the samples up to
        the next move's start and up to the last sample of that stream that arrived: the rest
        of its window was never sent for it, or has not had the time to arrive."""
        open_move, self._open = self._open, None
        assert open_move is not None
        move = open_move.move
        if cut_ns is None:
            expected_setpoints = expected_encoder = self._expected(move, open_move.end_ns)
        else:
            end = min(open_move.end_ns, cut_ns)
            expected_setpoints = self._expected(move, min(end, self._setpoints.last_ns))
            expected_encoder = self._expected(move, min(end, self._measured.last_ns))
        stamps = np.array(sorted(set(open_move.setpoints) & set(open_move.encoder)), dtype=np.int64)
        results = []
        for j, joint in enumerate(move.joint_names):
            values: dict[str, Any] = {
                "move_id": move.move_id,
                "law": move.law,
                # Unlabelled moves of several joints are told apart by joint (e.g. side-by-side cases).
                "case": move.case or (joint if len(move.joint_names) > 1 else ""),
                "target_m": float(move.targets[j]),
                "start_stamp_ns": move.start_ns,
                "duration_s": move.duration_s,
                "lost_setpoints": max(0, int(expected_setpoints - len(open_move.setpoints))),
                "lost_encoder": max(0, int(expected_encoder - len(open_move.encoder))),
                "preempted": preempted,
            }
            values.update(self._measure(move, stamps, open_move, j))
            tuned_frequency_hz, tuned_damping = move.tuning_of(j)[0]  # the joint's mode at its end point
            values.update(tuned_frequency_hz=tuned_frequency_hz, tuned_damping_ratio=tuned_damping)
            values.update(path_report_values(move, j))  # a timed path: what its shaping cost
            results.append(MoveResult(move, joint, values))
        return results

    def _measure(self, move: MoveStart, stamps: np.ndarray, open_move: _OpenMove, j: int) -> dict[str, Any]:
        if stamps.size < 4:
            return {key: math.nan for key in _METRIC_KEYS} | {"settled": False}
        t = (stamps - move.start_ns) * NS
        reference = np.array([open_move.setpoints[s][j] for s in stamps])
        position = np.array([open_move.encoder[s][j] for s in stamps])
        return measure_move(t, reference, position, move, j, self.band_m, self.kv)


def measure_move(
    t: np.ndarray,
    reference: np.ndarray,
    position: np.ndarray,
    move: MoveStart,
    joint: int,
    band_m: float,
    kv: float | None = None,
) -> dict[str, Any]:
    """Metrics of one joint's move (times from its first setpoint).

    The mode is identified from the error after T_f. When the residual is too small
    to identify the mode (a law that cancels it), identification finds nothing or a
    heavily damped pole of the lag or the noise, not the lightly damped structural
    mode (damping ratio at or above ``MAX_MODE_DAMPING``); the fit then uses the
    mode the planner tuned the law to, and no identified mode is reported.
    The uncertainty reported (``identified_frequency_std_hz``, ``identified_damping_std``) is the
    standard deviation of the estimates over overlapping sub-windows of the free response.
    """
    target = float(move.targets[joint])
    tuned_frequency_hz, tuned_damping = move.tuning_of(joint)[0]  # the mode this joint's law was tuned to
    options = {"kv": kv, "hold_s": hold_time_s(tuned_frequency_hz)}  # the planner's mode period, ≥ 0.2 s
    metrics = move_metrics(t, reference, position, target, band=band_m, t_final=move.duration_s, **options)
    out = {key: float(getattr(metrics, key)) for key in _METRIC_KEYS}
    identified = metrics.mode_source == "identified" and metrics.identified_damping_ratio < MAX_MODE_DAMPING
    if not identified and math.isfinite(tuned_frequency_hz):
        fallback = move_metrics(
            t, reference, position, target, band=band_m, t_final=move.duration_s,
            frequency_hz=tuned_frequency_hz, damping_ratio=tuned_damping, **options,
        )
        out["residual_vibration_m"] = float(fallback.residual_vibration_m)
        out.update(dict.fromkeys(_IDENTIFIED_KEYS, math.nan))
    out["settled"] = metrics.settled and math.isfinite(out["cycle_time_s"])
    return out


_METRIC_KEYS = (
    "t_final_s",
    "residual_vibration_m",
    "max_error_after_m",
    "cycle_time_s",
    "settle_window_needed_s",
    "overshoot_m",
    "peak_following_error_m",
    "identified_frequency_hz",
    "identified_damping_ratio",
    "identified_frequency_std_hz",
    "identified_damping_std",
)
_IDENTIFIED_KEYS = _METRIC_KEYS[-4:]
"""The identified mode and its uncertainty (the spread over sub-windows, ``IdentifiedMode``): NaN when none is."""
