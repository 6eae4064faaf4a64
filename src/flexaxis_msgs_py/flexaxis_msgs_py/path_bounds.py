"""The bounds and the rule of a timed path goal, pure (no message types): the contract checks them
(``convert.goal_from_msg``), the planner's path core (``bases/timed_path``) shares them."""

from __future__ import annotations

__all__ = ["MAX_PATH_DURATION_S", "MAX_PATH_POINTS", "PATH_RULE"]

MAX_PATH_POINTS = 10_000
"""Points a goal may carry (a 10 s path at 1 kHz); more is refused before any point is read."""
MAX_PATH_DURATION_S = 300.0
"""The largest ``time_from_start`` of a goal's point, s: a path is sampled at servo rate and held in memory, and its
move (with the filter) stays within a move_started event's 600 s."""
PATH_RULE = ("time_from_start must increase strictly from point to point (a timed path), "
             "or be 0 at every point (a point goal: the last point is the target)")
"""The one rule a multi-point goal keeps, as its refusal names it."""
