"""The LP solver's warm starts: one basis per LP shape, bounded (a long-running planner meets every shape)."""

from __future__ import annotations

import numpy as np
import pytest

from flexaxis_planner.bases import highs_lp
from flexaxis_planner.bases.highs_lp import MAX_BASES, solve_lp


@pytest.fixture
def no_bases():
    saved = dict(highs_lp._BASES)
    highs_lp._BASES.clear()
    yield highs_lp._BASES
    highs_lp._BASES.clear()
    highs_lp._BASES.update(saved)


def solve_simplex(n: int) -> np.ndarray:
    """min Σ k·x_k over the simplex Σ x_k = 1, 0 ≤ x ≤ 1: the unit vector e_0 (n columns, one row)."""
    x = solve_lp(np.arange(n, dtype=float), np.ones((1, n)), np.ones(1), np.column_stack([np.zeros(n), np.ones(n)]))
    assert x is not None
    return x


def test_bases_stay_bounded_over_more_shapes_than_kept(no_bases) -> None:
    shapes = MAX_BASES + 40
    for n in range(1, shapes + 1):
        x = solve_simplex(n)
        np.testing.assert_allclose(x, np.eye(n)[0], atol=1e-12)  # a vertex: exact up to round-off
    assert len(no_bases) == MAX_BASES
    assert (shapes, 1) in no_bases  # the latest shapes are kept, the oldest dropped
    assert (1, 1) not in no_bases and (40, 1) not in no_bases and (41, 1) in no_bases


def test_a_reused_shape_is_kept_before_older_ones(no_bases) -> None:
    for n in range(1, MAX_BASES + 1):
        solve_simplex(n)
    solve_simplex(1)  # warm-started from its basis: now the most recently used
    solve_simplex(MAX_BASES + 1)  # one shape too many: the least recently used goes
    assert (1, 1) in no_bases and (2, 1) not in no_bases
    assert len(no_bases) == MAX_BASES


def test_released_solver_is_made_again_and_keeps_the_warm_starts(no_bases) -> None:
    solve_simplex(5)
    assert highs_lp._SOLVER is not None
    highs_lp.release_solver()
    assert highs_lp._SOLVER is None and (5, 1) in no_bases  # the workspace goes, the warm start stays
    np.testing.assert_allclose(solve_simplex(5), np.eye(5)[0], atol=1e-12)
    assert highs_lp._SOLVER is not None
