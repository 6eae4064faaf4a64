"""One linear programme solved by HiGHS (``highspy``), warm-started from the last basis of its shape.

min c·x subject to A_eq·x = b_eq (some rows ranged instead) and column bounds. The zero-vibration root
search solves a run of LPs of one shape whose data change smoothly with the duration (and,
per unit distance, little from one move to the next): the optimal basis of the previous
one is a good start for the next (dual simplex, about a third of the iterations). The
basis is only a start: the optimum does not depend on it (up to round-off, and to the
choice among tied vertices, which the callers' small L1 term removes). The bases are kept for the
MAX_BASES shapes used last: the shape follows the duration tried, so a planner that runs for hours meets
every shape up to MAX_INTERVALS, and an unbounded dict of them (native memory, out of tracemalloc's sight)
would only grow.

``highspy`` is called directly rather than through ``scipy.optimize.linprog``, whose
argument checking and conversions cost about a third of each solve at this size.
"""

from __future__ import annotations

import threading
from collections import OrderedDict

import highspy
import numpy as np
from scipy.sparse import csc_matrix, spmatrix

__all__ = ["solve_lp", "release_solver", "MAX_BASES"]

MAX_BASES = 256
"""Optimal bases kept, one per LP shape, the least recently used dropped first: a plan's root search
visits about ten shapes, so this holds the starts of the last twenty-odd plans."""

_LOCK = threading.RLock()
_SOLVER: highspy.Highs | None = None
_BASES: OrderedDict[tuple[int, int], highspy.HighsBasis] = OrderedDict()
"""The last optimal basis per LP shape (columns, rows), the most recently used last (at most MAX_BASES)."""


def _solver() -> highspy.Highs:
    global _SOLVER
    if _SOLVER is None:
        _SOLVER = highspy.Highs()
        _SOLVER.setOptionValue("output_flag", False)
        _SOLVER.setOptionValue("threads", 1)  # small LPs: no gain from threads, and they compete with the node
    return _SOLVER


def release_solver() -> None:
    """Drop the solver and the workspace it keeps (sized by the largest programme it solved: megabytes of
    native memory that ``clearModel``/``clearSolver`` do not free); the next :func:`solve_lp` makes a new
    one (milliseconds). The bases stay: they are the warm starts. Waits for a solve in progress."""
    global _SOLVER
    with _LOCK:
        _SOLVER = None


def solve_lp(cost: np.ndarray, a_eq: np.ndarray | spmatrix, b_eq: np.ndarray, bounds: np.ndarray, *,
             warm: bool = True, ranged: np.ndarray | None = None) -> np.ndarray | None:
    """The optimal x (``bounds``: one (lower, upper) row per column), or None when HiGHS finds no optimum.

    ``ranged``: (lower, upper) of the last ``len(ranged)`` rows, which are then inequalities (lower ≤ row·x ≤
    upper) instead of equalities to ``b_eq``.
    """
    a = csc_matrix(a_eq)
    rows, cols = a.shape
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = cols, rows
    lp.col_cost_ = np.asarray(cost, dtype=float)
    lp.col_lower_ = np.ascontiguousarray(bounds[:, 0], dtype=float)
    lp.col_upper_ = np.ascontiguousarray(bounds[:, 1], dtype=float)
    row_lower = np.array(b_eq, dtype=float)
    row_upper = row_lower.copy()
    if ranged is not None and len(ranged):
        row_lower[rows - len(ranged):] = ranged[:, 0]
        row_upper[rows - len(ranged):] = ranged[:, 1]
    lp.row_lower_, lp.row_upper_ = row_lower, row_upper
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.num_col_, lp.a_matrix_.num_row_ = cols, rows
    lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = a.indptr, a.indices, a.data
    key = (cols, rows)
    with _LOCK:
        h = _solver()
        h.passModel(lp)
        basis = _BASES.get(key) if warm else None
        if basis is not None:
            h.setBasis(basis)
        h.run()
        if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
            if basis is not None:  # a stale start should never decide the answer: once more from scratch
                _BASES.pop(key, None)
                return solve_lp(cost, a_eq, b_eq, bounds, warm=False, ranged=ranged)
            return None
        _BASES[key] = h.getBasis()
        _BASES.move_to_end(key)
        while len(_BASES) > MAX_BASES:
            _BASES.popitem(last=False)
        return np.array(h.getSolution().col_value, dtype=float)
