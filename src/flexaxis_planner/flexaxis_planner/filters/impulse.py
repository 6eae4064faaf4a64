"""Impulse shapers F(s) = Σ A_i e^{−s t_i} (Singer & Seering; the paper's section 2.4).

A shaper copies every knot of a base to each impulse time t_i with weight A_i, so a
shaped bang-bang profile stays in the knot basis (``ImpulseShaper.shape_knots``). The
designs (ZV ... SI, UM-ZV) are in ``shapers``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexaxis_planner.bases.knots import KnotProfile
from flexaxis_planner.filters.filter import Filter

__all__ = ["ImpulseShaper", "identity_filter"]


@dataclass(frozen=True, eq=False)
class ImpulseShaper(Filter):
    """F(s) = Σ A_i e^{−s t_i}: an input shaper. Times start at 0 and ascend; amplitudes sum to 1."""

    amplitudes: np.ndarray
    times: np.ndarray
    name: str = "shaper"
    design: Mapping[str, Any] = field(default_factory=dict)  # read-only design record (shared by cached designs)

    def __post_init__(self) -> None:
        a = np.array(self.amplitudes, dtype=float).ravel()
        t = np.array(self.times, dtype=float).ravel()
        if a.size == 0 or a.size != t.size:
            raise ValueError(f"amplitudes and times must be non-empty and of equal length, got {a.size} and {t.size}")
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(t))):
            raise ValueError("amplitudes and times must be finite")
        order = np.argsort(t, kind="stable")
        a, t = a[order], t[order]
        if t[0] < 0:
            raise ValueError(f"impulse times must be >= 0, got {t[0]}")
        total = a.sum()
        if not abs(total - 1.0) < 1e-9:
            raise ValueError(f"amplitudes must sum to 1, got {total}")
        t = t - t[0]
        a.setflags(write=False)
        t.setflags(write=False)
        object.__setattr__(self, "amplitudes", a)
        object.__setattr__(self, "times", t)

    @property
    def duration_s(self) -> float:
        return float(self.times[-1])

    @property
    def kernel_peak(self) -> float:
        return math.inf

    @property
    def is_positive(self) -> bool:
        return bool(np.all(self.amplitudes >= 0))

    def transfer(self, s: complex | np.ndarray) -> np.ndarray:
        s = np.asarray(s, dtype=complex)
        return np.exp(-s[..., None] * self.times) @ self.amplitudes

    def shape_knots(self, profile: KnotProfile) -> KnotProfile:
        """Σ A_i p(t − t_i): every knot is copied to each impulse with weight A_i."""
        k = profile.times.size
        times = (profile.times[None, :] + self.times[:, None]).ravel()
        orders = np.tile(profile.orders, self.times.size)
        coefficients = (self.amplitudes[:, None] * profile.coefficients[None, :]).ravel()
        if k == 0:
            return profile
        return KnotProfile.from_arrays(profile.initial, times, orders, coefficients)

    def convolve(self, other: "ImpulseShaper") -> "ImpulseShaper":
        """The cascade of two impulse trains (impulses at equal times merged)."""
        t = (self.times[:, None] + other.times[None, :]).ravel()
        a = (self.amplitudes[:, None] * other.amplitudes[None, :]).ravel()
        rounded = np.round(t, 12)
        uniq, inverse = np.unique(rounded, return_inverse=True)
        merged = np.zeros(uniq.size)
        np.add.at(merged, inverse, a)
        times = np.array([t[inverse == i].mean() for i in range(uniq.size)])
        keep = merged != 0.0
        return ImpulseShaper(merged[keep], times[keep], name=f"{self.name}*{other.name}")


def identity_filter() -> ImpulseShaper:
    """The unshaped command: one unit impulse at 0."""
    return ImpulseShaper(np.ones(1), np.zeros(1), name="none")

