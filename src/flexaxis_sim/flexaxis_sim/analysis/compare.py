"""Recomputed against reported move values: :func:`compare_values` and its tolerances."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from flexaxis_msgs_py.moves import ADDED_REPORT_KEYS, PATH_REPORT_KEYS, REPORT_KEYS

__all__ = ["MATCH_ABS_TOL", "MATCH_REL_TOL", "compare_values"]

MATCH_REL_TOL = 1e-9
"""Relative tolerance of recomputed against reported metrics."""
MATCH_ABS_TOL = 1e-15
"""Absolute floor (m or s) for values at round-off level, e.g. a residual of 1e-12 m."""


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, bool) or isinstance(b, bool) or isinstance(a, str) or isinstance(b, str):
        return a == b
    try:
        x, y = float(a), float(b)
    except (TypeError, ValueError):
        return a == b
    if math.isnan(x) or math.isnan(y):
        return math.isnan(x) and math.isnan(y)
    return x == y or math.isclose(x, y, rel_tol=MATCH_REL_TOL, abs_tol=MATCH_ABS_TOL)


def compare_values(recomputed: Mapping[str, Any], reported: Mapping[str, Any],
                   keys: Sequence[str] = REPORT_KEYS) -> tuple[str, ...]:
    """The keys whose values differ (a key missing on one side differs; NaN matches NaN).

    A key of ``ADDED_REPORT_KEYS`` missing from ``reported`` is not compared: the report was
    recorded before the contract had it. A timed path's ``PATH_REPORT_KEYS`` are compared where either side has
    them (a point move's report has none).
    """
    keys = (*keys, *(k for k in PATH_REPORT_KEYS if k not in keys and (k in recomputed or k in reported)))
    return tuple(k for k in keys if not (k in ADDED_REPORT_KEYS and k not in reported)
                 and (k not in recomputed or k not in reported or not _same(recomputed[k], reported[k])))
