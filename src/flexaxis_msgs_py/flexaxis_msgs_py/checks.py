"""Input checks of the whole project: one module, one error style (planner, simulator, contract, nodes).

Parameter checks (``require_*``) take a value, return it normalised (float, int, str,
tuple or read-only numpy array) and raise ``ValueError`` whose message names the
parameter and its allowed range, e.g. ``damping_ratio must be in [0, 1), got 1.2``.
Booleans and strings are rejected where a number is expected.

Message checks (``finite_vector``, ``joint_names``) raise :class:`ContractError`
(a ``ValueError``) whose message names the message field at fault.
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
    "require_finite_array",
    "require_sample_period",
    "ContractError",
    "brief",
    "finite_vector",
    "joint_names",
]


def _as_float(name: str, value: Any) -> float:
    if isinstance(value, np.ndarray) and value.ndim == 0:  # a numpy scalar array: its one value
        value = value[()]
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


class ContractError(ValueError):
    """A message that breaks the flexaxis topic contract; the text names the field."""


MAX_REASON = 400
"""Longest rejection reason logged or published: a reason never repeats a whole hostile input."""


def brief(reason: str, limit: int = MAX_REASON) -> str:
    """``reason`` cut to ``limit`` characters, saying how long it was."""
    return reason if len(reason) <= limit else f"{reason[:limit]}... ({len(reason)} characters)"


def finite_vector(field: str, values: Sequence[float] | np.ndarray, length: int | None = None) -> np.ndarray:
    """Return ``values`` as a float64 vector, refusing non-finite entries and a wrong length."""
    array = np.asarray(values, dtype=float).reshape(-1)
    if length is not None and array.size != length:
        raise ContractError(f"{field} has {array.size} values, expected {length} (one per joint name)")
    if array.size <= 32 and all(map(math.isfinite, array.tolist())):  # the servo-rate case, cheaply
        return array
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        raise ContractError(f"{field}[{bad[0]}] must be finite, got {array[bad[0]]}")
    return array


def joint_names(field: str, names: Sequence[str], expected: Sequence[str] | None = None) -> tuple[str, ...]:
    """Check a joint-name list: non-empty, unique, and (if given) drawn from ``expected``."""
    names = tuple(str(n) for n in names)
    if not names:
        raise ContractError(f"{field} is empty: name at least one joint")
    if any(not n for n in names):
        raise ContractError(f"{field} contains an empty joint name")
    if len(set(names)) != len(names):
        raise ContractError(f"{field} has duplicate joint names: {list(names)}")
    if expected is not None:
        unknown = [n for n in names if n not in expected]
        if unknown:
            raise ContractError(f"{field} names unknown joints {unknown}; this axis has {list(expected)}")
    return names
