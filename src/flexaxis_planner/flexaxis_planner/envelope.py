"""The envelope every setpoint stays in: the stroke and the kinematic limits (pure numpy).

A setpoint (p, v, a) of joint j is inside the envelope when it is finite and

    low_j ≤ p ≤ high_j,   |v| ≤ v_max,j,   |a| ≤ a_max,j,

and two consecutive setpoints, dt apart, are continuous within the same limits (mean value
theorem: |Δp| ≤ v_max·dt, |Δv| ≤ a_max·dt). Limits are compared with a relative allowance of
``LIMIT_TOLERANCE`` (the laws meet their limits exactly up to round-off and the LP's feasibility
tolerance of the time-optimal laws, ~1e-9 relative); positions with ``POSITION_TOLERANCE_M``
(round-off of a filter's sum on a stroke of metres, ~1e-15 m, with a wide margin).

The planner checks every plan before it is installed (``SetpointStreamer``) and every setpoint
before it is sent (:class:`flexaxis_planner.safe_stream.SafeStream`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from flexaxis_msgs_py.bounds import JointBounds
from flexaxis_planner.machine import Limits

__all__ = ["Envelope", "LIMIT_TOLERANCE", "POSITION_TOLERANCE_M"]

LIMIT_TOLERANCE = 1e-6
"""Relative allowance on the velocity and acceleration limits (and on the continuity bounds)."""
POSITION_TOLERANCE_M = 1e-9
"""Allowance on the ends of the stroke, m."""


@dataclass(frozen=True)
class Envelope(JointBounds):
    """The stroke and the limits of every joint (:class:`~flexaxis_msgs_py.bounds.JointBounds`), as the planner holds them."""

    @classmethod
    def of_limits(cls, joints: Sequence[str], low: Sequence[float], high: Sequence[float], limits: Limits) -> Envelope:
        """ValueError unless the stroke has low < high on every joint and one value per joint."""
        per = limits.per_joint(len(tuple(joints)))
        return cls.of(joints, low, high, [p.max_velocity for p in per], [p.max_acceleration for p in per])

    def violation(self, samples: np.ndarray, dt: float | None, before: np.ndarray | None = None) -> str | None:
        """The first way ``samples`` (n, 3, J: p, v, a at t_k = k·dt) leave the envelope, or None.

        ``before``: the (3, J) setpoint sent just before the first sample (its continuity is checked too);
        ``dt`` None: samples that are not consecutive setpoints (their continuity is not checked).
        """
        s = np.asarray(samples, dtype=float)
        if before is not None:
            s = np.concatenate([np.asarray(before, dtype=float)[None], s])
        if not np.all(np.isfinite(s)):
            return "a setpoint is not finite"
        p, v, a = s[:, 0], s[:, 1], s[:, 2]
        k = 1.0 + LIMIT_TOLERANCE
        checks = (
            (p < self.low - POSITION_TOLERANCE_M, p, "position", "below the stroke's end", self.low),
            (p > self.high + POSITION_TOLERANCE_M, p, "position", "above the stroke's end", self.high),
            (np.abs(v) > self.max_velocity * k, v, "velocity", "beyond max_velocity", self.max_velocity),
            (np.abs(a) > self.max_acceleration * k, a, "acceleration", "beyond max_acceleration", self.max_acceleration),
        )
        for bad, values, what, where, bound in checks:
            if np.any(bad):
                i, j = np.argwhere(bad)[0]
                return (f"{what} {values[i, j]:.6g} of joint {self.joints[j]!r} at setpoint {i} is {where} "
                        f"({bound[j]:g})")
        if dt is not None and s.shape[0] > 1:
            steps = (np.abs(np.diff(p, axis=0)) > self.max_velocity * dt * k + POSITION_TOLERANCE_M,
                     np.abs(np.diff(v, axis=0)) > self.max_acceleration * dt * k)
            for bad, what, limit in zip(steps, ("position", "velocity"), ("max_velocity", "max_acceleration")):
                if np.any(bad):
                    i, j = np.argwhere(bad)[0]
                    return f"the {what} of joint {self.joints[j]!r} jumps at setpoint {i + 1} by more than {limit}·dt"
        return None

    def admits(self, p: list[float], v: list[float], a: list[float], prior: tuple[list[float], list[float]],
               dt: float) -> bool:
        """True when the setpoint (p, v, a), per joint, passes :meth:`violation` after the setpoint whose
        position and velocity are ``prior``: the same rules in plain floats (a servo tick's check of a few
        joints, where numpy's overhead would be its cost). A NaN fails every comparison."""
        k = 1.0 + LIMIT_TOLERANCE
        p0, v0 = prior
        for j, (low, high, v_max, a_max) in enumerate(self._bounds):
            if not (low - POSITION_TOLERANCE_M <= p[j] <= high + POSITION_TOLERANCE_M
                    and abs(v[j]) <= v_max * k and abs(a[j]) <= a_max * k
                    and abs(p[j] - p0[j]) <= v_max * dt * k + POSITION_TOLERANCE_M
                    and abs(v[j] - v0[j]) <= a_max * dt * k):
                return False
        return True

    @property
    def _bounds(self) -> list[tuple[float, float, float, float]]:
        cached = self.__dict__.get("_bounds_cache")
        if cached is None:
            cached = list(zip(self.low.tolist(), self.high.tolist(), self.max_velocity.tolist(),
                              self.max_acceleration.tolist()))
            object.__setattr__(self, "_bounds_cache", cached)
        return cached

    def clipped(self, position: np.ndarray) -> np.ndarray:
        """``position`` held inside the stroke."""
        return np.clip(position, self.low, self.high)
