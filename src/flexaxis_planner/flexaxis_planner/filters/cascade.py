"""Cascades: filters in series, F = Π F_i and h = h_1 * h_2 * … (one filter per mode).

Impulse trains merge into one shaper and boxes map knots to knots, so a cascade of those
stays in the knot basis; at most one damped box may be present, applied last in closed form.
"""

from __future__ import annotations

import math
from functools import cached_property

import numpy as np

from flexaxis_planner.bases.knots import KnotProfile
from flexaxis_planner.filters.box import Box, DampedBox
from flexaxis_planner.filters.filter import Evaluator, Filter
from flexaxis_planner.filters.impulse import ImpulseShaper, identity_filter

__all__ = ["Cascade"]


class Cascade(Filter):
    """Series connection of filters: F = Π F_i, h = h_1 * h_2 * ….

    Impulse trains merge into one; boxes map knots to knots; at most one damped box may
    be present (it is applied last, in closed form).
    """

    def __init__(self, filters: list[Filter], name: str | None = None) -> None:
        flat: list[Filter] = []
        for f in filters:
            flat.extend(f.parts if isinstance(f, Cascade) else [f])
        if not flat:
            raise ValueError("a cascade needs at least one filter")
        shapers: list[ImpulseShaper] = []
        boxes: list[Box] = []
        damped: list[DampedBox] = []
        for f in flat:
            if isinstance(f, ImpulseShaper):
                shapers.append(f)
            elif isinstance(f, Box):
                boxes.append(f)
            elif isinstance(f, DampedBox):
                damped.append(f)
            else:
                raise ValueError(f"cannot cascade filter of type {type(f).__name__}")
        if len(damped) > 1:
            raise ValueError("a cascade may hold at most one damped box (one damped-jerk mode); "
                             f"got {len(damped)}")
        shaper = shapers[0] if shapers else identity_filter()
        for other in shapers[1:]:
            shaper = shaper.convolve(other)
        self.parts = flat
        self.shaper = shaper
        self.boxes = boxes
        self.damped = damped[0] if damped else None
        self.name = name or "*".join(f.name for f in flat)

    @property
    def duration_s(self) -> float:
        return float(sum(f.duration_s for f in self.parts))

    @property
    def is_positive(self) -> bool:
        return all(f.is_positive for f in self.parts)

    def transfer(self, s: complex | np.ndarray) -> np.ndarray:
        out = np.ones(np.shape(s), dtype=complex)
        for f in self.parts:
            out = out * f.transfer(s)
        return out

    def _knot_stages(self, profile: KnotProfile) -> KnotProfile:
        for box in self.boxes:
            profile = box.shape_knots(profile)
        return self.shaper.shape_knots(profile)

    def shape_knots(self, profile: KnotProfile) -> KnotProfile | None:
        return None if self.damped is not None else self._knot_stages(profile)

    def prepare(self, profile: KnotProfile) -> Evaluator:
        staged = self._knot_stages(profile)
        return staged if self.damped is None else self.damped.prepare(staged)

    @cached_property
    def kernel_peak(self) -> float:
        if not self.boxes and self.damped is None:
            return math.inf
        # h is piecewise smooth and monotone between the shifted corners of its factors:
        # sample densely, corners included.
        corners = [0.0]
        for f in self.parts:
            if isinstance(f, ImpulseShaper):
                corners = [c + t for c in corners for t in f.times]
            else:
                corners = corners + [c + f.duration_s for c in corners]
        grid = np.unique(np.concatenate([np.linspace(0.0, self.duration_s, 4001), np.array(corners)]))
        grid = np.concatenate([grid, np.maximum(grid - 1e-12 * max(self.duration_s, 1.0), 0.0)])
        return float(np.max(self.ramp_response(0, grid)))
