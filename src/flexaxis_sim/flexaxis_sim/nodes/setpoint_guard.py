"""What the axis accepts of a setpoint stream (pure, no ROS).

Stamps. A stamp continues the stream when it lies at most ``HORIZON_S`` after the last
accepted one: the gap is bridged by holding the last setpoint, at most horizon / dt steps.
A stamp beyond the horizon, ahead or behind, is a jump: refused once, and taken as the
stream's new start only when the next setpoint continues it by one period (a planner
restarted with another clock). A single forged stamp is refused and never stalls the axis.

Values. Positions must lie in the stroke widened by ``POSITION_MARGIN`` of its length on
each side, |velocity| and |acceleration| within ``LIMIT_MARGIN`` times the machine's limits:
a finite but absurd setpoint (1.7e308) is refused before it reaches the plant.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

HORIZON_S = 1.0
"""Longest stamp gap bridged by holding the last setpoint, s."""
POSITION_MARGIN = 0.1
"""Positions accepted beyond each end of the stroke, as a fraction of its length."""
LIMIT_MARGIN = 2.0
"""Velocity and acceleration accepted up to this multiple of the machine's limits."""


class StampVerdict(Enum):
    CONTINUES = "continues"
    RESTART = "restart"
    REFUSED = "refused"


@dataclass
class StampGate:
    """Admits stamps within ``horizon_ns`` of the last one; a jump only once confirmed."""

    period_ns: int
    horizon_ns: int
    jumps: int = 0
    _candidate_ns: int | None = field(default=None, repr=False)

    def admit(self, last_ns: int | None, stamp_ns: int) -> StampVerdict:
        if last_ns is None or -self.horizon_ns <= stamp_ns - last_ns <= self.horizon_ns:
            self._candidate_ns = None
            return StampVerdict.CONTINUES
        candidate, self._candidate_ns = self._candidate_ns, stamp_ns
        if candidate is not None and stamp_ns - candidate == self.period_ns:
            self._candidate_ns = None
            self.jumps += 1
            return StampVerdict.RESTART
        return StampVerdict.REFUSED

    def reason(self, last_ns: int, stamp_ns: int) -> str:
        return (
            f"setpoint stamp {(stamp_ns - last_ns) / 1e9:+.6g} s from the stream is beyond the "
            f"{self.horizon_ns / 1e9:g} s horizon; refused (a new start is taken when the next one continues it)"
        )


@dataclass(frozen=True)
class PhysicalBounds:
    """Per joint: the stroke [low, high] and the velocity and acceleration limits."""

    joints: tuple[str, ...]
    low: np.ndarray
    high: np.ndarray
    max_velocity: np.ndarray
    max_acceleration: np.ndarray

    @classmethod
    def of(cls, joints: Sequence[str], low: Sequence[float], high: Sequence[float],
           max_velocity: Sequence[float], max_acceleration: Sequence[float]) -> PhysicalBounds:
        """ValueError unless low < high on every joint."""
        lo, hi = np.asarray(low, float), np.asarray(high, float)
        for name, a, b in zip(joints, lo, hi):
            if not a < b:
                raise ValueError(f"min_position must be < max_position for joint {name!r}, got [{a:g}, {b:g}]")
        return cls(tuple(joints), lo, hi, np.asarray(max_velocity, float), np.asarray(max_acceleration, float))

    def violation(self, position: Sequence[float], velocity: Sequence[float], acceleration: Sequence[float]) -> str | None:
        """None if the setpoint is inside the bounds with their margins, else the reason (short)."""
        margin = POSITION_MARGIN * (self.high - self.low)
        checks = (
            ("position", np.asarray(position, float), self.low - margin, self.high + margin, "m"),
            ("velocity", np.asarray(velocity, float), -LIMIT_MARGIN * self.max_velocity, LIMIT_MARGIN * self.max_velocity, "m/s"),
            ("acceleration", np.asarray(acceleration, float), -LIMIT_MARGIN * self.max_acceleration,
             LIMIT_MARGIN * self.max_acceleration, "m/s^2"),
        )
        for what, values, low, high, unit in checks:
            bad = np.flatnonzero(~((values >= low) & (values <= high)))
            if bad.size:
                j = int(bad[0])
                return (f"setpoint {what} of joint {self.joints[j]!r} is {values[j]:.6g} {unit}, outside "
                        f"[{low[j]:.6g}, {high[j]:.6g}] {unit} (the machine's bounds with margin)")
        return None
