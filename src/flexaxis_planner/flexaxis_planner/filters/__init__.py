"""Filters: every vibration-cancelling law is a base profile convolved with one of these.

- :mod:`.core`: the Filter type (unit DC gain, finite duration, its transfer function F(s)),
  impulse shapers F(s) = Σ A_i e^{−s t_i}, the box and the damped box, cascades;
- :mod:`.shapers` and :mod:`.shaper_design`: the shaper table (ZV ... SI, UM-ZV) and the
  numerical designs behind EI, SI and UM-ZV;
- :mod:`.stream`: the same filter as a causal FIR delay line at servo rate.
"""

from flexaxis_planner.filters.core import (
    Box,
    Cascade,
    DampedBox,
    Filter,
    ImpulseShaper,
    box_for_mode,
    damped_box_for_mode,
    identity_filter,
    mode_pole,
    residual_ratio,
)
from flexaxis_planner.filters.shapers import DEFAULT_TOLERANCE, SHAPER_NAMES, make_shaper, residual_vibration
from flexaxis_planner.filters.stream import StreamingFilter, filter_taps

__all__ = [
    "Box",
    "Cascade",
    "DampedBox",
    "Filter",
    "ImpulseShaper",
    "box_for_mode",
    "damped_box_for_mode",
    "identity_filter",
    "mode_pole",
    "residual_ratio",
    "DEFAULT_TOLERANCE",
    "SHAPER_NAMES",
    "make_shaper",
    "residual_vibration",
    "StreamingFilter",
    "filter_taps",
]
