"""A causal FIR that shapes any upstream setpoint stream at servo rate (a delay line).

The taps sample a continuous filter h for inputs that are linear between samples:

    taps[n] = ∫ h(τ) Λ(τ/dt − n) dτ = (H₂((n+1)dt) − 2H₂(n·dt) + H₂((n−1)dt)) / dt

with Λ the unit hat and H₂ the filter's ramp response. For an impulse at t_i this is
linear interpolation between the two neighbouring samples (fractional delay); for a box
it is the exact moving average of the interpolated input. The taps sum to 1.

``StreamingFilter.push`` computes y[k] = Σ_n taps[n]·x[k − n] with a doubled ring buffer,
so its output equals ``np.convolve(x, taps)[:len(x)]`` (with the line pre-filled with
``initial`` before the first sample) sample for sample.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from flexaxis_msgs_py.checks import require_positive, require_vector
from flexaxis_planner.filters.filter import Filter
from flexaxis_planner.filters.impulse import ImpulseShaper

__all__ = ["aligned_taps", "filter_taps", "StreamingFilter"]


def filter_taps(filt: Filter, dt: float) -> np.ndarray:
    """FIR taps of ``filt`` at sample period ``dt`` (sum 1, length ⌈duration/dt⌉ + 1)."""
    step = require_positive("dt", dt)
    count = int(math.ceil(filt.duration_s / step - 1e-9)) + 1
    if isinstance(filt, ImpulseShaper):  # the hat integral is linear interpolation: exact, no round-off
        taps = np.zeros(count + 1)
        pos = filt.times / step
        lower = np.floor(pos + 1e-9).astype(int)
        frac = np.clip(pos - lower, 0.0, 1.0)
        np.add.at(taps, lower, filt.amplitudes * (1.0 - frac))
        np.add.at(taps, lower + 1, filt.amplitudes * frac)
        taps[np.abs(taps) < 1e-15] = 0.0
        return np.trim_zeros(taps, "b")
    grid = np.arange(-1, count + 1) * step
    h2 = filt.ramp_response(2, grid)
    return (h2[2:] - 2.0 * h2[1:-1] + h2[:-2]) / step


def aligned_taps(taps: Sequence[np.ndarray]) -> list[np.ndarray]:
    """Each joint's taps with zeros ahead, so that every joint lags the commands by the longest mean delay
    Σ k·h_k of them to within half a tick (joints shaped to different modes would otherwise be delayed
    differently, bending a multi-joint stream's path by about the difference times the velocity); the taps of
    the longest delay, and all when they are equal, unchanged."""
    delays = [float(np.arange(t.size) @ t) for t in taps]
    longest = max(delays)
    return [np.concatenate([np.zeros(round(longest - d)), t]) if round(longest - d) else t for t, d in zip(taps, delays)]


class StreamingFilter:
    """Online FIR over a delay line: ``push(x)`` returns the filtered sample for each input tick.

    ``joints_count`` > 1 filters that many channels at once (x and y of shape (J,)).
    """

    def __init__(self, taps: np.ndarray, joints_count: int = 1, initial: float | np.ndarray = 0.0) -> None:
        t = np.array(require_vector("taps", taps), dtype=float)
        self.taps = t
        self.length = t.size
        self.joints_count = int(joints_count)
        if self.joints_count < 1:
            raise ValueError(f"joints_count must be >= 1, got {joints_count}")
        self._buffer = np.empty((2 * self.length, self.joints_count))
        self.reset(initial)

    @classmethod
    def from_filter(cls, filt: Filter, dt: float, joints_count: int = 1,
                    initial: float | np.ndarray = 0.0) -> "StreamingFilter":
        return cls(filter_taps(filt, dt), joints_count, initial)

    @property
    def delay_s_per_dt(self) -> float:
        """Mean delay in samples (Σ n·taps[n])."""
        return float(np.arange(self.length) @ self.taps)

    def reset(self, initial: float | np.ndarray = 0.0) -> None:
        """Fill the delay line with ``initial`` (the value assumed before the first sample)."""
        self._buffer[:] = np.broadcast_to(np.asarray(initial, dtype=float), (self.joints_count,))
        self._pos = 0

    def push(self, x: float | np.ndarray) -> np.ndarray | float:
        """Insert the next input sample and return the next output sample."""
        pos = self._pos - 1
        if pos < 0:
            pos += self.length
        self._pos = pos
        self._buffer[pos] = x
        self._buffer[pos + self.length] = x
        y = self.taps @ self._buffer[pos:pos + self.length]
        return float(y[0]) if self.joints_count == 1 and np.ndim(x) == 0 else y

    def filter_offline(self, x: np.ndarray, initial: float = 0.0) -> np.ndarray:
        """The same filter offline: np.convolve over the input prefixed by the pre-fill."""
        x = np.asarray(x, dtype=float)
        padded = np.concatenate([np.full(self.length - 1, initial), x])
        return np.convolve(padded, self.taps)[self.length - 1:self.length - 1 + x.size]
