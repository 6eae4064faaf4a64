"""A machine's bounds per joint: the stroke [low, high] (m) and the velocity and acceleration limits.

One type for both sides of the setpoint stream: the planner's envelope (every setpoint it sends stays
inside, ``flexaxis_planner.envelope``) and the axis's physical bounds (what it accepts, with margins,
``flexaxis_sim.nodes.setpoint_guard``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["JointBounds"]


@dataclass(frozen=True)
class JointBounds:
    """Per joint: ``low``, ``high`` (m), ``max_velocity`` (m/s), ``max_acceleration`` (m/s²); arrays of shape (J,)."""

    joints: tuple[str, ...]
    low: np.ndarray
    high: np.ndarray
    max_velocity: np.ndarray
    max_acceleration: np.ndarray

    @classmethod
    def of(cls, joints: Sequence[str], low: Sequence[float], high: Sequence[float],
           max_velocity: Sequence[float], max_acceleration: Sequence[float]):
        """ValueError unless every array has one finite value per joint and low < high on every joint."""
        names = tuple(joints)
        arrays = [np.asarray(v, dtype=float) for v in (low, high, max_velocity, max_acceleration)]
        for what, values in zip(("min_position", "max_position", "max_velocity", "max_acceleration"), arrays):
            if values.shape != (len(names),) or not np.all(np.isfinite(values)):
                raise ValueError(f"{what} must hold one finite value per joint ({len(names)}), got {values.tolist()}")
        lo, hi = arrays[0], arrays[1]
        for name, a, b in zip(names, lo, hi):
            if not a < b:
                raise ValueError(f"min_position must be < max_position for joint {name!r}, got [{a:g}, {b:g}]")
        return cls(names, *arrays)
