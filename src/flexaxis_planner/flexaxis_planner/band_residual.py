"""The residual a rest-to-rest move leaves on a mode, over a band of mode frequencies (pure numpy).

The measure (the one of the robust optimal law, its check, ``flexaxis law``, the benchmark, the study and the
demo): the amplitude of the mode's free oscillation x − x_target right after the move ends (t = T), for a mode
x'' + 2ζω x' + ω² x = ω² x_ref, divided by a_max/(ω·ω_d), the amplitude one unshaped jump of the acceleration by
a_max leaves (a_max/ω² undamped). Written with the jumps Δ_k of the ``order``-th derivative of x_ref at t_k
(order 0: the held position samples as the servo streams them, 2: the acceleration steps of a bang-bang, 3: the
jerk steps of a jerk-limited profile), p = −ζω + jω_d:

    R(ω) = ω^{2−order} · |Σ_k Δ_k e^{p (T − t_k)}| / a_max.

For an acceleration step of a_max shaped by an impulse shaper (Δ_k = A_i·a_max at t_i, T = t_N) R is the
literature's V = e^{−ζω t_N}|Σ A_i e^{−p t_i}| (Singer & Seering; Singhose). A shaped bang-bang's R is V times
the bang-bang's own R, which is up to 4 for a triangular move (2.85 for the paper's).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = ["residual_of_steps", "held_residual", "band_frequencies", "worst_band_residual", "CHECK_FREQUENCIES"]

CHECK_FREQUENCIES = 241
"""Frequencies per band of the dense check (uniform, both edges included)."""

_BLOCK = 32
"""The held samples' sum is split in blocks of this many lags (uniform grid: two small tables of exponentials)."""
_CHUNK = 4_000_000
"""Entries of one complex block (steps × frequencies) evaluated at once: bounded memory for long moves."""


def residual_of_steps(times_s: np.ndarray, steps: np.ndarray, order: int, frequencies_hz: np.ndarray | float,
                      damping_ratio: float, max_acceleration: float, end_s: float | None = None) -> np.ndarray:
    """R(ω) at each frequency (module docs) of jumps ``steps`` of the ``order``-th derivative at ``times_s``.

    ``end_s``: where the move ends (default the last jump); the residual is read there.
    """
    t = np.asarray(times_s, dtype=float).ravel()
    d = np.asarray(steps, dtype=float).ravel()
    f = np.atleast_1d(np.asarray(frequencies_hz, dtype=float))
    if t.size != d.size:
        raise ValueError(f"times_s and steps must have the same length, got {t.size} and {d.size}")
    if not 0.0 <= damping_ratio < 1.0:
        raise ValueError(f"damping_ratio must be in [0, 1), got {damping_ratio!r}")
    if not max_acceleration > 0.0:
        raise ValueError(f"max_acceleration must be > 0, got {max_acceleration!r}")
    end = float(t[-1]) if end_s is None and t.size else float(end_s or 0.0)
    keep = d != 0.0
    t, d = t[keep], d[keep]
    w = 2.0 * math.pi * f
    p = w * complex(-damping_ratio, math.sqrt(1.0 - damping_ratio**2))
    out = np.zeros(f.size)
    step = max(1, _CHUNK // max(t.size, 1))
    lag = end - t
    for lo in range(0, f.size, step):
        pp = p[lo:lo + step]
        out[lo:lo + step] = np.abs(np.exp(pp[:, None] * lag[None, :]) @ d)
    return out * w ** (2 - order) / max_acceleration


def held_residual(position: np.ndarray, dt: float, frequencies_hz: np.ndarray | float, damping_ratio: float,
                  max_acceleration: float) -> np.ndarray:
    """R(ω) of position samples ``position[k]`` at k·dt, each held for one period (what the servo streams)."""
    x = np.asarray(position, dtype=float).ravel()
    f = np.atleast_1d(np.asarray(frequencies_hz, dtype=float))
    if x.size < 2 * _BLOCK:
        steps = np.diff(x, prepend=x[0]) if x.size else x
        return residual_of_steps(np.arange(x.size) * float(dt), steps, 0, f, damping_ratio, max_acceleration)
    if not 0.0 <= damping_ratio < 1.0:
        raise ValueError(f"damping_ratio must be in [0, 1), got {damping_ratio!r}")
    if not max_acceleration > 0.0:
        raise ValueError(f"max_acceleration must be > 0, got {max_acceleration!r}")
    # the same sum on the uniform grid: lag m·dt with m = a·B + b, z^m = z^{aB}·z^b (two small exp tables)
    steps = np.diff(x, prepend=x[0])[::-1]  # by lag m = K − k
    rows = -(-steps.size // _BLOCK)
    padded = np.zeros(rows * _BLOCK)
    padded[:steps.size] = steps
    w = 2.0 * math.pi * f
    p = w * complex(-damping_ratio, math.sqrt(1.0 - damping_ratio**2)) * float(dt)
    inner = np.exp(p[:, None] * np.arange(_BLOCK)[None, :]) @ padded.reshape(rows, _BLOCK).T  # (freq, rows)
    outer = np.exp(p[:, None] * (_BLOCK * np.arange(rows))[None, :])
    return np.abs(np.sum(inner * outer, axis=1)) * w**2 / max_acceleration


def band_frequencies(band_hz: tuple[float, float], count: int = CHECK_FREQUENCIES) -> np.ndarray:
    """``count`` uniform frequencies over ``band_hz``, both edges included."""
    lo, hi = float(band_hz[0]), float(band_hz[1])
    if not 0.0 < lo <= hi:
        raise ValueError(f"band_hz must be (low, high) with 0 < low <= high, got {band_hz!r}")
    return np.linspace(lo, hi, max(int(count), 2))


def worst_band_residual(position: np.ndarray, dt: float, bands: Sequence[tuple[float, float, float]],
                        max_acceleration: float, count: int = CHECK_FREQUENCIES) -> float:
    """The largest held-sample R over every (low_hz, high_hz, damping_ratio) band, ``count`` frequencies each."""
    return max((float(np.max(held_residual(position, dt, band_frequencies((lo, hi), count), z, max_acceleration)))
                for lo, hi, z in bands), default=0.0)
