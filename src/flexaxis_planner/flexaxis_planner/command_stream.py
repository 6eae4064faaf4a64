"""A stream of position commands (teleoperation, a servo loop) as a base: held, limited, shaped. Pure numpy.

Commands arrive at any rate (typically 100-1000 Hz) and are taken at the next servo tick:

1. **Hold** (a first-order hold, one command period late): on command c_n the input x ramps from where it
   is to c_n over T̂, the last interval between two commands (1 tick to ``MAX_HOLD_S``), then holds. The ramp
   is never faster than the commands' own speed |c_n − c_{n−1}|/T̂ plus the speed that still stops on c_n:
   catching up a lag of a stream that holds cannot overshoot c_n (a stream that repeats its last command, as
   teleoperation does, would otherwise ring around it, each ramp aimed from where the last one overshot). A
   stream that stays within the limits is thus the commands' linear interpolation, one period late; at the
   servo rate, the commands themselves one tick late.
2. **Limits** (a bounded-acceleration tracker): during a ramp x's velocity aims at the ramp's slope; once
   the ramp has ended (the stream stopped, or a command is late) at the speed from which it still stops on
   the command in whole ticks, v ≤ a·dt·n with a·dt²·n(n+1)/2 ≤ |c − x| (and never past it in one tick).
   Always: |v| ≤ v_max, and the speed from which it stops inside the stroke the same way; the velocity
   changes by at most a_max·dt a tick, and x integrates it (x_k = x_{k−1} + v_k·dt, v_k = v_{k−1} + a_k·dt),
   so x's v and a are exactly its backward differences. A stream that stops faster than a_max allows is
   overshot by x's stopping distance, inside the stroke, then rejoined at rest without overshoot. A
   positive filter keeps the output within these peaks.
3. **Shaping**: each joint's p, v and a through its filter's FIR (:mod:`~flexaxis_planner.filters.stream`),
   its delay line holding the start at rest: the output lags x by the filter's mean delay, and has settled
   one filter length after x stops.

A command that is not finite, has the wrong length or lies outside the stroke is refused (the reason
returned and counted by kind); x keeps tracking the last good one. No command for ``stale_after_s``:
:meth:`CommandStream.stale` (for the status); the output settles where the last command put it.
"""

from __future__ import annotations

from collections.abc import Sequence

import math

import numpy as np

from flexaxis_msgs_py.checks import require_positive
from flexaxis_planner.envelope import POSITION_TOLERANCE_M, Envelope
from flexaxis_planner.filters.stream import StreamingFilter

__all__ = ["CommandStream", "COMMAND_REFUSALS", "MAX_HOLD_S"]

MAX_HOLD_S = 0.1
"""The longest ramp one command starts, s: a stream slower than 10 Hz is followed as steps, at the limits."""
COMMAND_REFUSALS = ("malformed", "not_finite", "out_of_stroke")
SNAP_M = 1e-12
"""x within this of its command, at a speed that covers no more in a tick, is put on it at rest (round-off)."""


class CommandStream:
    """Commands in (:meth:`command`), one shaped setpoint (p, v, a) out per servo tick (:meth:`step`)."""

    def __init__(self, envelope: Envelope, dt: float, taps: Sequence[np.ndarray], start: Sequence[float],
                 stale_after_s: float = 0.5) -> None:
        self.envelope = envelope
        self.dt = require_positive("dt", dt)
        self.stale_after_ticks = max(1, round(require_positive("stale_after_s", stale_after_s) / self.dt))
        joints = len(envelope.joints)
        if len(taps) != joints:
            raise ValueError(f"taps must give one FIR per joint ({joints}), got {len(taps)}")
        held = np.asarray(start, dtype=float)
        if held.shape != (joints,) or envelope.violation(np.stack([held, 0 * held, 0 * held])[None], None):
            raise ValueError(f"start must be one position per joint inside the stroke, got {held.tolist()}")
        self.position, self.velocity, self.acceleration = held.copy(), np.zeros(joints), np.zeros(joints)
        self.target, self.slope, self.speed = held.copy(), np.zeros(joints), np.zeros(joints)
        self._bounds = list(zip(envelope.low.tolist(), envelope.high.tolist(), envelope.max_velocity.tolist(),
                                envelope.max_acceleration.tolist()))
        self.ramp_end = 0  # the tick at which x's ramp to the target ends
        self.filters = [[StreamingFilter(np.asarray(t, dtype=float), initial=value) for value in (held[j], 0.0, 0.0)]
                        for j, t in enumerate(taps)]
        self.tick = 0
        self.accepted = 0
        self.refused = dict.fromkeys(COMMAND_REFUSALS, 0)
        self._arrivals: list[int] = []

    # --- commands ------------------------------------------------------------------------
    def check(self, positions: Sequence[float]) -> np.ndarray | tuple[str, str]:
        """A command as one float per joint, or (kind, reason) of its refusal (kinds: :data:`COMMAND_REFUSALS`);
        nothing counted. The size is judged before any value is read: bounded work whatever the message. Plain
        floats: a few joints, checked for every message of a stream."""
        joints = self.envelope.joints
        if not hasattr(positions, "__len__"):
            return "malformed", "a command must be one number per joint"
        if len(positions) != len(joints):
            return "malformed", f"a command has {len(positions)} value(s), the stream {len(joints)} joint(s)"
        try:
            values = [float(x) for x in positions]
        except (TypeError, ValueError):
            return "malformed", "a command must be one number per joint"
        if not all(map(math.isfinite, values)):
            return "not_finite", "a command must be finite"
        for j, (x, (low, high, _, _)) in enumerate(zip(values, self._bounds)):
            if not low - POSITION_TOLERANCE_M <= x <= high + POSITION_TOLERANCE_M:
                return "out_of_stroke", (f"command {x:.6g} m of joint {joints[j]!r} is outside the "
                                         f"stroke [{low:g}, {high:g}] m")
        return np.array(values)

    def command(self, positions: Sequence[float]) -> str | None:
        """Take a command (one position per joint) at the current tick; the reason it is refused, or None."""
        checked = self.check(positions)
        if isinstance(checked, tuple):
            return self._refuse(*checked)
        self.take(checked)
        return None

    def take(self, values: np.ndarray) -> None:
        """Take a command :meth:`check` returned (one float per joint) at the current tick, unchecked again."""
        self._arrivals = (self._arrivals + [self.tick])[-2:]
        span = self._arrivals[1] - self._arrivals[0] if len(self._arrivals) == 2 else 1
        span = min(max(span, 1), max(1, round(MAX_HOLD_S / self.dt)))
        self.speed = np.abs(values - self.target) / (span * self.dt)  # the commands' own speed
        self.target = values
        self.slope = (values - self.position) / (span * self.dt)
        self.ramp_end = self.tick + span
        self.accepted += 1

    def _refuse(self, code: str, reason: str) -> str:
        self.refused[code] += 1
        return reason

    def stale(self) -> bool:
        """No command for ``stale_after_s`` (or none yet)."""
        return not self._arrivals or self.tick - self._arrivals[-1] >= self.stale_after_ticks

    # --- servo ticks ---------------------------------------------------------------------
    def _stoppable(self, distance: float, a_dt: float) -> float:
        """The largest speed from which x stops within ``distance`` at a_max (``a_dt`` = a_max·dt) in whole ticks:
        braking a·dt a tick from v = a·dt·n + r covers dt·((n+1)·r + a·dt·n(n+1)/2), which is ``distance`` for
        the n with a·dt²·n(n+1)/2 ≤ distance and r = the rest spread over the n + 1 ticks."""
        dt = self.dt
        n = math.floor((math.sqrt(1.0 + 8.0 * distance / (a_dt * dt)) - 1.0) / 2.0)
        rest = (distance - a_dt * dt * n * (n + 1) / 2.0) / (dt * (n + 1))
        return a_dt * n + max(rest, 0.0)

    def step(self) -> np.ndarray:
        """Advance one servo tick: (3, J) shaped p, v, a. Plain floats per joint: a tick of a few joints, where
        numpy's overhead per call would be its cost."""
        dt, ramping = self.dt, self.tick < self.ramp_end
        last_tick = self.tick + 1 >= self.ramp_end
        out = np.empty((3, len(self.filters)))
        for j, (low, high, v_max, a_max) in enumerate(self._bounds):
            x, v, target = float(self.position[j]), float(self.velocity[j]), float(self.target[j])
            a_dt = a_max * dt
            error = target - x
            distance = abs(error)
            if ramping:  # faster than the commands only by a speed that still stops on this one
                cap = float(self.speed[j]) + self._stoppable(distance, a_dt)
                desired = min(max(float(self.slope[j]), -cap), cap)
            else:  # at rest on the command, at the speed that still stops on it
                desired = ((error > 0) - (error < 0)) * min(distance / dt, self._stoppable(distance, a_dt))
            room = high - x if desired > 0 else x - low  # to the stroke's end ahead
            bound = min(v_max, self._stoppable(max(room, 0.0), a_dt))
            desired = min(max(desired, -bound), bound)
            acceleration = min(max((desired - v) / dt, -a_max), a_max)
            v = v + acceleration * dt
            x = x + v * dt
            if last_tick and abs(target - x) <= SNAP_M and abs(v) <= SNAP_M / dt:
                x, v = target, 0.0  # round-off's last ulps: exactly on it
            self.position[j], self.velocity[j], self.acceleration[j] = x, v, acceleration
            fields = self.filters[j]
            out[0, j], out[1, j], out[2, j] = fields[0].push(x), fields[1].push(v), fields[2].push(acceleration)
        self.tick += 1
        return out

    @property
    def held(self) -> bool:
        """x is at its command and at rest."""
        return self.position.tolist() == self.target.tolist() and not any(self.velocity.tolist())

