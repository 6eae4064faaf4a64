"""One JSON rule for every file the project writes and every ``--json`` it prints: plain types,
numbers as numbers, booleans as booleans, non-finite numbers as null."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np


def json_safe(value: Any) -> Any:
    """``value`` with numpy scalars and arrays, tuples and Paths made plain, and NaN/inf as None.

    Files written from it with ``json.dumps(..., allow_nan=False)`` are always valid JSON.
    """
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return [json_safe(v) for v in value.tolist()]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, Path):
        return str(value)
    return value


def dumps(value: Any) -> str:
    """``value`` as JSON text under the rule (:func:`json_safe`), indented, never NaN or Infinity."""
    return json.dumps(json_safe(value), indent=2, allow_nan=False)


def print_json(value: Any) -> None:
    """What a verb's ``--json`` prints: one JSON document on stdout and nothing else."""
    print(dumps(value))
