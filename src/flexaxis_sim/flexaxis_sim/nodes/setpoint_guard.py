"""What the axis accepts of a setpoint stream (pure, no ROS).

Stamps. A stamp continues the stream when it lies on the servo grid of the last accepted
one (a whole number of periods away) and at most ``HORIZON_S`` from it: a gap is bridged by
the straight line to the next setpoint (nodes/drive_guard.py), at most horizon / dt steps. Any other stamp (beyond the horizon,
or off the grid) is refused, and taken as the stream's new start only when the next
setpoint continues it by one period (a planner restarted with another clock). A single
forged stamp is refused and never stalls the axis; a second publisher interleaving its
setpoints with the stream's never continues its own, and is refused throughout.

Values. Positions must lie in the stroke widened by ``POSITION_MARGIN`` of its length on
each side, |velocity| and |acceleration| within ``LIMIT_MARGIN`` times the machine's limits:
a finite but absurd setpoint (1.7e308) is refused before it reaches the plant.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from flexaxis_msgs_py.bounds import JointBounds

HORIZON_S = 1.0
"""Longest stamp gap bridged (the straight line to the next setpoint), s."""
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
        step = 0 if last_ns is None else stamp_ns - last_ns
        if -self.horizon_ns <= step <= self.horizon_ns and step % self.period_ns == 0:
            self._candidate_ns = None
            return StampVerdict.CONTINUES
        candidate, self._candidate_ns = self._candidate_ns, stamp_ns
        if candidate is not None and stamp_ns - candidate == self.period_ns:
            self._candidate_ns = None
            self.jumps += 1
            return StampVerdict.RESTART
        return StampVerdict.REFUSED

    def reason(self, last_ns: int, stamp_ns: int) -> str:
        step = stamp_ns - last_ns
        what = (f"beyond the {self.horizon_ns / 1e9:g} s horizon" if abs(step) > self.horizon_ns
                else f"off the stream's {self.period_ns} ns servo grid (another publisher?)")
        return (f"setpoint stamp {step / 1e9:+.6g} s from the stream is {what}; refused (a new start is "
                "taken when the next one continues it)")


@dataclass(frozen=True)
class PhysicalBounds(JointBounds):
    """The machine's stroke and limits per joint (:class:`~flexaxis_msgs_py.bounds.JointBounds`), as the axis accepts
    setpoints: with the margins POSITION_MARGIN and LIMIT_MARGIN."""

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
