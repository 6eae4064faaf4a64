"""Filters: every vibration-cancelling law is a base profile convolved with one of these.

- :mod:`.filter`: the Filter type (unit DC gain, finite duration, its transfer function
  F(s)), the mode pole and the residual ratio V = |F(−ζω + jω_d)| / F(0);
- :mod:`.impulse`: impulse shapers F(s) = Σ A_i e^{−s t_i};
- :mod:`.box`: the box and the damped box (the jerk laws' filters);
- :mod:`.cascade`: filters in series, one per mode;
- :mod:`.shapers` and :mod:`.shaper_design`: the shaper table (ZV ... SI, UM-ZV) and the
  numerical designs behind EI, SI and UM-ZV;
- :mod:`.stream`: the same filter as a causal FIR delay line at servo rate.
"""

from flexaxis_planner.filters.box import Box, DampedBox, box_for_mode, damped_box_for_mode
from flexaxis_planner.filters.cascade import Cascade
from flexaxis_planner.filters.filter import Evaluator, Filter, mode_pole, residual_ratio, standard_residual
from flexaxis_planner.filters.impulse import ImpulseShaper, identity_filter
from flexaxis_planner.filters.shapers import DEFAULT_TOLERANCE, SHAPER_NAMES, make_shaper
from flexaxis_planner.filters.stream import StreamingFilter, filter_taps

__all__ = [
    "Box",
    "Cascade",
    "DampedBox",
    "Evaluator",
    "Filter",
    "ImpulseShaper",
    "box_for_mode",
    "damped_box_for_mode",
    "identity_filter",
    "mode_pole",
    "residual_ratio",
    "standard_residual",
    "DEFAULT_TOLERANCE",
    "SHAPER_NAMES",
    "make_shaper",
    "StreamingFilter",
    "filter_taps",
]
