"""Rest-to-rest bang-bang acceleration bases (trapezoidal velocity), sized for minimum duration.

A base accelerates at ±a for ``plateau_s`` (T1), coasts for ``coast_s`` (T2) and
decelerates for T1: duration 2T1 + T2, distance D = a·T1·(T1 + T2), peak velocity a·T1.

``spacing_s`` W ≥ 0 asks for T1 ≥ W and T2 ≥ W. With W = 0 this is the time-optimal
bang-bang in acceleration (triangular when v_max is not reached). With W = T_j it is the
base of the jerk law: convolved with a box of width T_j it gives the 7-segment profile
T1 = T_a + T_j, T2 = T_v + T_j, T_f = 4T_j + 2T_a + T_v, whose jerk phases all last T_j
(ARCHITECTURE.md, "The one idea"). On short moves the constraint lowers the acceleration instead of shortening
the jerk phases, so the box still cancels the mode.

Minimum duration: with peak velocity v, T(v) = max(v/a, W) + D/v, decreasing in v up to
the constraint T2 ≥ W. Hence v = min(v_max, v_W) with
v_W = a(−W + √(W² + 4D/a))/2 when D ≥ 2aW² (T1 = v/a), else v_W = D/(2W) (T1 = W, a = v/W).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from flexaxis_planner.bases.knots import KnotProfile

__all__ = ["BangBang", "size_bangbang", "stretch_bangbang"]


@dataclass(frozen=True)
class BangBang:
    """A rest-to-rest bang-bang acceleration profile along ``sign`` (±1)."""

    acceleration: float
    plateau_s: float
    coast_s: float
    sign: float = 1.0

    @property
    def duration_s(self) -> float:
        return 2.0 * self.plateau_s + self.coast_s

    @property
    def peak_velocity(self) -> float:
        return self.acceleration * self.plateau_s

    @property
    def distance(self) -> float:
        return self.sign * self.acceleration * self.plateau_s * (self.plateau_s + self.coast_s)

    def switch_times(self) -> list[float]:
        t1, t2 = self.plateau_s, self.coast_s
        return [0.0, t1, t1 + t2, 2.0 * t1 + t2]

    def knots(self, start_time: float = 0.0) -> list[tuple[float, int, float]]:
        """Acceleration steps (order-2 knots): +a, −a at T1, −a at T1+T2, +a at the end."""
        if self.acceleration == 0.0 or self.plateau_s == 0.0:
            return []
        a = self.sign * self.acceleration
        jumps = (a, -a, -a, a)
        return [(start_time + t, 2, j) for t, j in zip(self.switch_times(), jumps)]

    def profile(self, start_position: float, start_time: float = 0.0) -> KnotProfile:
        return KnotProfile.build(start_position, self.knots(start_time))


def _check(name: str, value: float) -> float:
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be finite and > 0, got {value}")
    return value


def size_bangbang(distance: float, max_velocity: float, max_acceleration: float, spacing_s: float = 0.0) -> BangBang:
    """Minimum-duration base for ``distance`` under v_max, a_max, with T1, T2 ≥ ``spacing_s``."""
    v_max = _check("max_velocity", max_velocity)
    a = _check("max_acceleration", max_acceleration)
    w = float(spacing_s)
    d = abs(float(distance))
    sign = 1.0 if distance >= 0 else -1.0
    if d == 0.0:
        return BangBang(0.0, 0.0, 0.0, sign)
    if d >= 2.0 * a * w * w:
        # v/a ≥ W: T2 = D/v − v/a ≥ W  ⇔  v ≤ a(−W + √(W² + 4D/a))/2 (stable form below)
        v_w = 2.0 * d / (w + math.sqrt(w * w + 4.0 * d / a))
    else:
        v_w = d / (2.0 * w)
    v = min(v_max, v_w)
    t1 = max(v / a, w)
    t2 = max(d / v - t1, w)
    acc = min(d / t1 / (t1 + t2), a)  # exact distance with the rounded phases
    return BangBang(acc, t1, t2, sign)


def stretch_bangbang(
    distance: float, max_velocity: float, max_acceleration: float, duration_s: float, spacing_s: float = 0.0
) -> BangBang:
    """The base of exactly ``duration_s`` (≥ the minimum) for ``distance``: full acceleration,
    lower cruise velocity; T1 = 2(D/a)/(T + √(T² − 4D/a)), or T1 = W with a lowered
    acceleration D/(W(T − W)) when that root is below the spacing."""
    d = abs(float(distance))
    sign = 1.0 if distance >= 0 else -1.0
    if d == 0.0:
        return BangBang(0.0, 0.0, 0.0, sign)
    a = _check("max_acceleration", max_acceleration)
    _check("max_velocity", max_velocity)
    w = float(spacing_s)
    total = float(duration_s)
    minimum = size_bangbang(distance, max_velocity, max_acceleration, spacing_s)
    if total <= minimum.duration_s:
        return minimum
    t1 = 2.0 * (d / a) / (total + math.sqrt(max(total * total - 4.0 * d / a, 0.0)))
    t1 = max(t1, w)
    t2 = max(total - 2.0 * t1, w)
    acc = min(d / t1 / (t1 + t2), a)  # exact distance (lowered when T1 = W)
    return BangBang(acc, t1, t2, sign)
