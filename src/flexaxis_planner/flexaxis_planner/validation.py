"""Input validation shared by the whole project (planner, simulator, contract, nodes).

Every function checks one value, returns it in a normalised form (float, int, str,
tuple or read-only numpy array) and raises ``ValueError`` whose message names the
parameter and its allowed range, e.g. ``damping_ratio must be in [0, 1), got 1.2``.
Booleans are rejected where a number is expected.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

__all__ = [
    "require_finite",
    "require_positive",
    "require_nonnegative",
    "require_in_range",
    "require_damping",
    "require_frequency",
    "require_tolerance",
    "require_int",
    "require_choice",
    "require_vector",
    "require_band",
    "require_known_options",
]


def _as_float(name: str, value: Any) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Real, np.floating, np.integer)):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    return float(value)


def require_finite(name: str, value: Any) -> float:
    """Return ``value`` as a float; reject NaN, ±inf and non-numbers."""
    x = _as_float(name, value)
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {x}")
    return x


def require_positive(name: str, value: Any, *, allow_inf: bool = False) -> float:
    """Return ``value`` if it is > 0 (finite unless ``allow_inf``)."""
    x = _as_float(name, value)
    if math.isnan(x) or x <= 0.0 or (math.isinf(x) and not allow_inf):
        bound = "> 0" if allow_inf else "finite and > 0"
        raise ValueError(f"{name} must be {bound}, got {x}")
    return x


def require_nonnegative(name: str, value: Any) -> float:
    """Return ``value`` if it is finite and >= 0."""
    x = _as_float(name, value)
    if not math.isfinite(x) or x < 0.0:
        raise ValueError(f"{name} must be finite and >= 0, got {x}")
    return x


def require_in_range(
    name: str,
    value: Any,
    low: float,
    high: float,
    *,
    low_inclusive: bool = True,
    high_inclusive: bool = True,
) -> float:
    """Return ``value`` if it lies in the interval given (bounds may be ±inf)."""
    x = _as_float(name, value)
    ok = not math.isnan(x)
    ok = ok and (x >= low if low_inclusive else x > low)
    ok = ok and (x <= high if high_inclusive else x < high)
    if not ok:
        lb = "[" if low_inclusive else "("
        hb = "]" if high_inclusive else ")"
        raise ValueError(f"{name} must be in {lb}{_fmt(low)}, {_fmt(high)}{hb}, got {x}")
    return x


def _fmt(x: float) -> str:
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:g}"


def require_damping(name: str, value: Any) -> float:
    """Damping ratio ζ of an under-damped mode: [0, 1)."""
    return require_in_range(name, value, 0.0, 1.0, high_inclusive=False)


def require_frequency(name: str, value: Any) -> float:
    """A frequency (Hz or rad/s): finite and > 0."""
    return require_positive(name, value)


def require_tolerance(name: str, value: Any) -> float:
    """A vibration tolerance or any ratio in the open interval (0, 1)."""
    return require_in_range(name, value, 0.0, 1.0, low_inclusive=False, high_inclusive=False)


def require_int(name: str, value: Any, minimum: int | None = None, maximum: int | None = None) -> int:
    """An integer (no bool, no float) within [minimum, maximum]."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Integral, np.integer)):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    n = int(value)
    if (minimum is not None and n < minimum) or (maximum is not None and n > maximum):
        lo = "-inf" if minimum is None else str(minimum)
        hi = "inf" if maximum is None else str(maximum)
        raise ValueError(f"{name} must be an integer in [{lo}, {hi}], got {n}")
    return n


def require_choice(name: str, value: Any, choices: Iterable[str]) -> str:
    """A name among ``choices`` (exact match)."""
    options = tuple(choices)
    if not isinstance(value, str) or value not in options:
        raise ValueError(f"{name} must be one of {', '.join(options)}; got {value!r}")
    return value


def require_vector(name: str, value: Any, length: int | None = None) -> np.ndarray:
    """A finite scalar or 1-D sequence as a read-only float array of shape (n,)."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number or a 1-D sequence of them, got {value!r}") from None
    if arr.dtype == bool or np.asarray(value).dtype == bool:
        raise ValueError(f"{name} must be real numbers, got booleans")
    arr = np.atleast_1d(arr)
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"{name} must be a scalar or a non-empty 1-D sequence, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    if length is not None and arr.size != length:
        raise ValueError(f"{name} must have {length} element(s), got {arr.size}")
    arr.setflags(write=False)
    return arr


def require_band(name: str, band: Any, contains: float | None = None) -> tuple[float, float]:
    """A frequency band (low, high) with 0 < low < high, optionally containing ``contains``."""
    if not isinstance(band, Sequence) and not isinstance(band, np.ndarray):
        raise ValueError(f"{name} must be a pair (low, high), got {band!r}")
    if len(band) != 2:
        raise ValueError(f"{name} must be a pair (low, high), got {len(band)} values")
    low = require_positive(f"{name}[0]", band[0])
    high = require_positive(f"{name}[1]", band[1])
    if not low < high:
        raise ValueError(f"{name} must satisfy low < high, got ({low}, {high})")
    if contains is not None and not (low <= contains <= high):
        raise ValueError(f"{name} must contain the nominal frequency {contains:g}, got ({low:g}, {high:g})")
    return low, high


def require_known_options(context: str, options: dict[str, Any], allowed: Iterable[str]) -> None:
    """Reject keyword options that ``context`` does not understand."""
    allowed_set = set(allowed)
    unknown = sorted(set(options) - allowed_set)
    if unknown:
        names = ", ".join(sorted(allowed_set)) or "none"
        raise ValueError(f"unknown option(s) {', '.join(unknown)} for {context}; allowed: {names}")
