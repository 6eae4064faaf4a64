"""The bounds and the rule of a timed path goal, pure (no message types): the contract checks them
(``convert.goal_from_msg``), the planner's path core (``bases/timed_path``) shares them."""

from __future__ import annotations

__all__ = ["MAX_PATH_DURATION_S", "MAX_PATH_POINTS", "PATH_RULE", "goal_size_refusal", "max_goal_bytes"]

MAX_PATH_POINTS = 10_000
"""Points a goal may carry (a 10 s path at 1 kHz); more is refused before any point is read."""
MAX_PATH_DURATION_S = 300.0
"""The largest ``time_from_start`` of a goal's point, s: a path is sampled at servo rate and held in memory, and its
move (with the filter) stays within a move_started event's 600 s."""
PATH_RULE = ("time_from_start must increase strictly from point to point (a timed path), "
             "or be 0 at every point (a point goal: the last point is the target)")
"""The one rule a multi-point goal keeps, as its refusal names it."""

GOAL_BASE_BYTES = 65_536
"""A goal message's CDR size apart from its points, bytes, with margin (header and frame id, joint names)."""
POINT_BASE_BYTES = 48
"""A point's CDR size apart from its values, bytes: four sequence lengths with their padding, time_from_start."""
POINT_BYTES_PER_JOINT = 32
"""A point's CDR size per joint, bytes: a position, velocity, acceleration and effort of 8 bytes each."""


def max_goal_bytes(joints_count: int) -> int:
    """The largest goal message a planner of ``joints_count`` joints decodes, bytes: MAX_PATH_POINTS points
    carrying every field. A larger one is refused by its size, before it is decoded (rclpy's decoding of a
    10^6-point goal builds 10^6 Python objects on the executor's thread)."""
    return GOAL_BASE_BYTES + MAX_PATH_POINTS * (POINT_BASE_BYTES + POINT_BYTES_PER_JOINT * max(int(joints_count), 1))


def goal_size_refusal(size_bytes: int, joints_count: int) -> str | None:
    """Why a goal message of ``size_bytes`` is refused undecoded (one line naming the bound), or None."""
    limit = max_goal_bytes(joints_count)
    if size_bytes <= limit:
        return None
    return (f"goal message is {size_bytes} bytes, over the {limit} bytes of {MAX_PATH_POINTS} points of "
            f"{max(int(joints_count), 1)} joint(s): refused before decoding")
