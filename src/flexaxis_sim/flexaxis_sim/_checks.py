"""Input validation shared by the simulator core.

Every check raises ``ValueError`` whose message names the parameter and the
allowed range, e.g. ``"damping_ratio must be in [0, 1), got 1.2"``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np


def require_finite(name: str, value: Any) -> float:
    """Return ``value`` as a float, refusing NaN, infinity and non-numbers."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number, got {value!r}") from None
    if not math.isfinite(number):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return number


def require_positive(name: str, value: Any) -> float:
    """A finite number > 0."""
    number = require_finite(name, value)
    if number <= 0.0:
        raise ValueError(f"{name} must be > 0 (finite), got {value!r}")
    return number


def require_nonnegative(name: str, value: Any) -> float:
    """A finite number >= 0."""
    number = require_finite(name, value)
    if number < 0.0:
        raise ValueError(f"{name} must be >= 0 (finite), got {value!r}")
    return number


def require_positive_or_inf(name: str, value: Any) -> float:
    """A number > 0; +inf is allowed and means 'no limit'."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be > 0 or inf, got {value!r}") from None
    if math.isnan(number) or number <= 0.0:
        raise ValueError(f"{name} must be > 0 or inf, got {value!r}")
    return number


def require_damping(name: str, value: Any) -> float:
    """A damping ratio in [0, 1) (an underdamped mode)."""
    number = require_finite(name, value)
    if not 0.0 <= number < 1.0:
        raise ValueError(f"{name} must be in [0, 1), got {value!r}")
    return number


def require_choice(name: str, value: Any, choices: Iterable[str]) -> str:
    """One of the names in ``choices``."""
    allowed = tuple(choices)
    if value not in allowed:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, allowed))}; got {value!r}")
    return value


def require_finite_array(name: str, values: Any, *, ndim: tuple[int, ...] = (1,)) -> np.ndarray:
    """A non-empty float64 array of the given dimensionality without NaN or inf."""
    try:
        array = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of finite numbers, got {type(values).__name__}") from None
    if array.ndim not in ndim:
        allowed = " or ".join(f"{n}-D" for n in ndim)
        raise ValueError(f"{name} must be a {allowed} array, got shape {array.shape}")
    if array.size == 0:
        raise ValueError(f"{name} must not be empty")
    if not np.all(np.isfinite(array)):
        bad = np.argwhere(~np.isfinite(array))[0]
        index = int(bad[0]) if bad.size == 1 else tuple(int(i) for i in bad)
        raise ValueError(f"{name} must contain only finite numbers; sample {index} is {array[tuple(bad)]}")
    return array


def require_sample_period(name: str, dt: Any, frequency_hz: float) -> float:
    """A servo period > 0 and at most a tenth of the mode period 1/frequency_hz.

    A coarser period cannot represent the mode (fewer than ten samples per
    oscillation), so it is refused rather than silently simulated.
    """
    period = require_positive(name, dt)
    limit = 0.1 / frequency_hz
    if period > limit:
        raise ValueError(
            f"{name} must be in (0, {limit:.6g}] s (a tenth of the {frequency_hz:.4g} Hz mode period), "
            f"got {dt!r}"
        )
    return period
