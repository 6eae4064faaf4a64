"""The zero-vibration bound of a recorded move: T_f of law ``optimal`` for its distance, limits and mode; and the
recorded reference's band residual (``band_residual``: the residual after the move over a_max/ω², worst over
±20 % of the planner's mode, from the setpoints as streamed).

The shortest rest-to-rest move with zero residual vibration at the planner's mode under
the same v, a (and j) limits (``flexaxis_planner.bases.optimal``). Every law's T_f and
cycle time over it say how far the law is from what its limits allow without vibration.
"""

from __future__ import annotations

import math
from functools import lru_cache

from flexaxis_sim.analysis.results import MoveAnalysis


@lru_cache(maxsize=256)
def zero_vibration_bound_s(distance_m: float, max_velocity: float, max_acceleration: float, max_jerk: float | None,
                           frequency_hz: float, damping_ratio: float) -> float:
    """T_f of ``optimal`` for this move (NaN when a limit or the mode is missing, or without a distance).

    ``max_jerk`` None, NaN or ≤ 0 means no jerk limit (the planner's ``max_jerk`` 0).
    """
    from flexaxis_planner.laws import plan
    from flexaxis_planner.machine import Limits, Mode

    numbers = (distance_m, max_velocity, max_acceleration, frequency_hz, damping_ratio)
    if not all(math.isfinite(float(x)) for x in numbers) or distance_m == 0.0 or frequency_hz <= 0.0:
        return math.nan
    jerk = None if max_jerk is None or not math.isfinite(float(max_jerk)) or float(max_jerk) <= 0 else float(max_jerk)
    limits = Limits(float(max_velocity), float(max_acceleration), jerk)
    return plan("optimal", 0.0, abs(float(distance_m)), limits, Mode(float(frequency_hz), float(damping_ratio))
                ).duration_s


def move_bound_s(move: MoveAnalysis) -> float:
    """The bound of one joint's recorded move (its planner's limits and mode from the move event)."""
    try:
        return zero_vibration_bound_s(float(move.distance_m), move.limit("max_velocity"),
                                      move.limit("max_acceleration"), move.limit("max_jerk"),
                                      float(move.move.frequency_hz), float(move.move.damping_ratio))
    except ValueError:  # limits the planner would refuse: no bound
        return math.nan


def over_bound(move: MoveAnalysis, key: str) -> float:
    """``key`` (``duration_s``, ``cycle_time_s``) of the move over its bound; NaN without one."""
    bound = move_bound_s(move)
    value = float(move.values.get(key, math.nan))
    return value / bound if math.isfinite(bound) and bound > 0 and math.isfinite(value) else math.nan


BAND_FRACTION = 0.2
"""The band of ``band_residual_of``: ± this fraction of the planner's mode (the default of ``si`` and ``optimal_robust``)."""


def band_residual_of(move: MoveAnalysis, fraction: float = BAND_FRACTION) -> float:
    """The worst residual over ±``fraction`` of the planner's mode that the recorded setpoints leave.

    Each recorded setpoint is held until the next (any timing, lost ones included); the residual is read at the
    last setpoint that moves. NaN without samples, limits or mode.
    """
    import numpy as np

    from flexaxis_planner.band_residual import band_frequencies, residual_of_steps

    f, z, a = float(move.move.frequency_hz), float(move.move.damping_ratio), move.limit("max_acceleration")
    if move.samples is None or move.samples.reference.size < 2 or not (f > 0 and math.isfinite(a) and a > 0):
        return math.nan
    if not 0.0 <= z < 1.0:
        return math.nan
    t, x = np.asarray(move.samples.t, dtype=float), np.asarray(move.samples.reference, dtype=float)
    steps = np.diff(x, prepend=x[0])
    moving = np.flatnonzero(steps != 0.0)
    if moving.size == 0:
        return 0.0
    r = residual_of_steps(t, steps, 0, band_frequencies((f * (1 - fraction), f * (1 + fraction))), z, a,
                          end_s=float(t[moving[-1]]))
    return float(np.max(r))
