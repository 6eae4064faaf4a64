"""Former home of the shaper table, kept so that existing imports keep working.

The table lives in :mod:`flexaxis_planner.filters.shapers`, the residual ratio in
:mod:`flexaxis_planner.filters.filter`. ``residual_vibration`` is the old name of
:func:`flexaxis_planner.filters.residual_ratio` (the same function): V = |F(−ζω + jω_d)| / F(0).
"""

from flexaxis_planner.filters.filter import residual_ratio
from flexaxis_planner.filters.shapers import *  # noqa: F401,F403
from flexaxis_planner.filters.shapers import __all__ as _SHAPERS_ALL

residual_vibration = residual_ratio
"""Alias of :func:`flexaxis_planner.filters.residual_ratio`, kept for external users."""

__all__ = [*_SHAPERS_ALL, "residual_vibration"]
