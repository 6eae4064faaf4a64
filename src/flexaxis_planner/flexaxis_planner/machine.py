"""Validated parameter types: kinematic ``Limits`` and a structural ``Mode``.

Units are SI: m/s, m/s², m/s³; the mode frequency is in Hz (``frequency_hz``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Union

import numpy as np

from flexaxis_msgs_py.checks import require_damping, require_frequency, require_positive, require_vector

__all__ = ["Limits", "Mode", "ScalarOrArray"]

ScalarOrArray = Union[float, np.ndarray]


def _limit(name: str, value, *, optional: bool = False) -> ScalarOrArray | None:
    """A positive finite scalar, or a 1-D array of them; ``optional`` limits accept None or +inf (no limit)."""
    if value is None:
        if optional:
            return None
        raise ValueError(f"{name} is required and must be finite and > 0")
    if optional:
        try:
            if np.all(np.isposinf(np.asarray(value, dtype=float))):
                return None
        except (TypeError, ValueError):
            pass  # not numeric: the checks below name the problem
    if np.ndim(value) == 0:
        return require_positive(name, value)
    arr = require_vector(name, value)
    if np.any(arr <= 0):
        raise ValueError(f"{name} must be finite and > 0 for every joint, got {arr.tolist()}")
    return arr


@dataclass(frozen=True)
class Limits:
    """Kinematic limits: ``max_velocity`` (m/s), ``max_acceleration`` (m/s²), optional ``max_jerk`` (m/s³).

    Each field is a positive float (shared by every joint) or a 1-D array (one value
    per joint). ``max_jerk=None`` (or ``math.inf``) means no jerk limit.
    """

    max_velocity: ScalarOrArray
    max_acceleration: ScalarOrArray
    max_jerk: ScalarOrArray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "max_velocity", _limit("max_velocity", self.max_velocity))
        object.__setattr__(self, "max_acceleration", _limit("max_acceleration", self.max_acceleration))
        object.__setattr__(self, "max_jerk", _limit("max_jerk", self.max_jerk, optional=True))
        sizes = {np.size(v) for v in (self.max_velocity, self.max_acceleration, self.max_jerk)
                 if v is not None and np.ndim(v) == 1}
        if len(sizes) > 1:
            raise ValueError(f"Limits arrays must have one common length, got lengths {sorted(sizes)}")

    @property
    def joints_count(self) -> int | None:
        """Number of joints the arrays describe, or None when every field is a scalar."""
        for v in (self.max_velocity, self.max_acceleration, self.max_jerk):
            if v is not None and np.ndim(v) == 1:
                return int(np.size(v))
        return None

    def per_joint(self, count: int) -> list["Limits"]:
        """Scalar limits for each of ``count`` joints (scalars are shared)."""
        n = self.joints_count
        if n is not None and n != count:
            raise ValueError(f"limits describe {n} joints but the move has {count}")

        def pick(v, i):
            if v is None:
                return None
            return float(v[i]) if np.ndim(v) == 1 else float(v)

        if n is None and count == 1:
            return [self]
        return [Limits._validated(pick(self.max_velocity, i), pick(self.max_acceleration, i), pick(self.max_jerk, i))
                for i in range(count)]

    @classmethod
    def _validated(cls, max_velocity: float, max_acceleration: float, max_jerk: float | None) -> "Limits":
        """Build from values taken out of an already validated Limits (no second check)."""
        obj = object.__new__(cls)
        object.__setattr__(obj, "max_velocity", max_velocity)
        object.__setattr__(obj, "max_acceleration", max_acceleration)
        object.__setattr__(obj, "max_jerk", max_jerk)
        return obj

    @property
    def has_jerk_limit(self) -> bool:
        return self.max_jerk is not None


@dataclass(frozen=True)
class Mode:
    """A lightly damped structural mode: natural ``frequency_hz`` (> 0) and ``damping_ratio`` ζ in [0, 1)."""

    frequency_hz: float
    damping_ratio: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "frequency_hz", require_frequency("frequency_hz", self.frequency_hz))
        object.__setattr__(self, "damping_ratio", require_damping("damping_ratio", self.damping_ratio))

    @property
    def omega(self) -> float:
        """Natural angular frequency ω = 2πf (rad/s)."""
        return 2.0 * math.pi * self.frequency_hz

    @property
    def damped_omega(self) -> float:
        """Damped angular frequency ω_d = ω√(1 − ζ²) (rad/s)."""
        return self.omega * math.sqrt(1.0 - self.damping_ratio**2)

    @property
    def damped_frequency_hz(self) -> float:
        return self.damped_omega / (2.0 * math.pi)

    @property
    def decay_rate(self) -> float:
        """σ = ζω (1/s)."""
        return self.damping_ratio * self.omega

    @property
    def pole(self) -> complex:
        """Upper pole of the mode, −ζω + jω_d."""
        return complex(-self.decay_rate, self.damped_omega)

    @property
    def damped_period_s(self) -> float:
        return 1.0 / self.damped_frequency_hz
