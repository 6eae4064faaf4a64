"""Field validation for messages: every error names the message field at fault."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


class ContractError(ValueError):
    """A message that breaks the flexaxis topic contract; the text names the field."""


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
