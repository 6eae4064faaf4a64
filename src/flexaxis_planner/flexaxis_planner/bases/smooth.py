"""The smooth closed-form laws of the paper's section 2.2, as p(t) = p0 + D·s(t/T), u = t/T ∈ [0, 1].

- ``sine`` (cycloidal): s = u − sin(2πu)/(2π); acceleration ∝ sin(2πu).
- ``square_sine``: acceleration ∝ sin(2πu)·|sin(2πu)| (two sin² lobes), jerk continuous;
  s''(u) = 8 sin(2πu)|sin(2πu)|.
- ``minjerk``: the minimum-jerk quintic of eq. (3), s = 10u³ − 15u⁴ + 6u⁵.

Peaks scale as v = c_v·D/T, a = c_a·D/T², j = c_j·D/T³, so the shortest duration that
respects the limits is T = max(c_v D/v_max, √(c_a D/a_max), ∛(c_j D/j_max)).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["SmoothLaw", "SMOOTH_LAWS", "SmoothMove"]

_TWO_PI = 2.0 * math.pi


def _sine(u: np.ndarray, r: int) -> np.ndarray:
    w = _TWO_PI * u
    if r == 0:
        return u - np.sin(w) / _TWO_PI
    if r == 1:
        return 1.0 - np.cos(w)
    if r == 2:
        return _TWO_PI * np.sin(w)
    return _TWO_PI**2 * np.cos(w)


def _square_sine(u: np.ndarray, r: int) -> np.ndarray:
    # first half x = u ≤ ½: s'' = 8 sin²(2πx) = 4(1 − cos 4πx), s' = 4x − sin(4πx)/π,
    # s = 2x² + (cos(4πx) − 1)/(4π²); the second half mirrors it: s(u) = 1 − s(1 − u).
    first = u <= 0.5
    x = np.where(first, u, 1.0 - u)
    w = 4.0 * math.pi * x
    if r == 0:
        half = 2.0 * x * x + (np.cos(w) - 1.0) / (4.0 * math.pi**2)
        return np.where(first, half, 1.0 - half)
    if r == 1:
        return 4.0 * x - np.sin(w) / math.pi
    if r == 2:
        half = 4.0 * (1.0 - np.cos(w))
        return np.where(first, half, -half)
    return 16.0 * math.pi * np.sin(w)


def _minjerk(u: np.ndarray, r: int) -> np.ndarray:
    if r == 0:
        return u**3 * (10.0 - 15.0 * u + 6.0 * u * u)
    if r == 1:
        return 30.0 * u * u * (1.0 - u) ** 2
    if r == 2:
        return 60.0 * u - 180.0 * u * u + 120.0 * u**3
    return 60.0 - 360.0 * u + 360.0 * u * u


@dataclass(frozen=True)
class SmoothLaw:
    """A normalised rest-to-rest shape s(u) and its peak constants c_v, c_a, c_j."""

    name: str
    shape: Callable[[np.ndarray, int], np.ndarray]
    peak_velocity: float
    peak_acceleration: float
    peak_jerk: float

    def shortest_duration(self, distance: float, max_velocity: float, max_acceleration: float,
                          max_jerk: float | None = None) -> float:
        d = abs(distance)
        if d == 0.0:
            return 0.0
        candidates = [self.peak_velocity * d / max_velocity, math.sqrt(self.peak_acceleration * d / max_acceleration)]
        if max_jerk is not None:
            candidates.append((self.peak_jerk * d / max_jerk) ** (1.0 / 3.0))
        return max(candidates)


SMOOTH_LAWS: dict[str, SmoothLaw] = {
    "sine": SmoothLaw("sine", _sine, 2.0, _TWO_PI, _TWO_PI**2),
    "square_sine": SmoothLaw("square_sine", _square_sine, 2.0, 8.0, 16.0 * math.pi),
    "minjerk": SmoothLaw("minjerk", _minjerk, 1.875, 10.0 * math.sqrt(3.0) / 3.0, 60.0),
}


@dataclass(frozen=True)
class SmoothMove:
    """One joint following ``law`` from ``start`` by ``distance`` in ``duration_s``."""

    law: SmoothLaw
    start: float
    distance: float
    duration_s: float

    def derivative(self, t: np.ndarray, order: int) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        if self.duration_s == 0.0 or self.distance == 0.0:
            return np.full(t.shape, self.start + self.distance if order == 0 else 0.0)
        u = t / self.duration_s
        inside = (u >= 0.0) & (u < 1.0)
        uc = np.clip(u, 0.0, 1.0)
        value = self.distance * self.law.shape(uc, order) / self.duration_s**order
        if order == 0:
            return self.start + np.where(u >= 1.0, self.distance, np.where(u < 0.0, 0.0, value))
        return np.where(inside, value, 0.0)

    def derivatives(self, t: np.ndarray, count: int = 4) -> np.ndarray:
        return np.stack([self.derivative(t, r) for r in range(count)])
