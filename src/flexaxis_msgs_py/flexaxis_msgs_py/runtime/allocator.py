"""Native memory handed back between moves: glibc's ``malloc_trim`` once after each move.

A node's worker threads allocate from glibc arenas of their own; memory they free stays in the arena
(resident) until it is trimmed. The planner's plan worker solves the LP laws' programmes there: HiGHS's
workspace, sized by the largest programme met so far, held about 12 MB of that arena at a plateau
(``bench/rss_probe.py``; the README, beside ``make soak``). :class:`Trimmer` releases what is free once per finished
move, from the heartbeat, never while a move streams or a plan runs. Elsewhere than glibc it does nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util
from collections.abc import Callable

__all__ = ["malloc_trim", "Trimmer"]


def _glibc_trim() -> Callable[[], bool] | None:
    """glibc's ``malloc_trim(0)`` as a callable returning whether memory went back, or None without glibc."""
    name = ctypes.util.find_library("c")
    if name is None:
        return None
    try:
        libc = ctypes.CDLL(name)
        trim = libc.malloc_trim
    except (OSError, AttributeError):
        return None  # musl, macOS: no malloc_trim
    trim.argtypes = [ctypes.c_size_t]
    trim.restype = ctypes.c_int
    return lambda: bool(trim(0))


_TRIM = _glibc_trim()


def malloc_trim() -> bool | None:
    """Free memory of every arena back to the system: True if some went back, None where there is no glibc."""
    return None if _TRIM is None else _TRIM()


class Trimmer:
    """Trims once after each move: :meth:`idle` is called from a periodic callback with whether the node is
    at rest (no move streaming, no plan running) and the id of its latest move; the first call at rest after
    a new move trims (``trim``: :func:`malloc_trim` unless given), later calls at rest for the same move do
    not (a trim walks every arena: milliseconds, once is enough)."""

    def __init__(self, trim: Callable[[], bool | None] = malloc_trim) -> None:
        self._trim = trim
        self._trimmed_after: int | None = None
        self.trims = 0

    def idle(self, at_rest: bool, latest_move: int) -> bool:
        """Trim if at rest and ``latest_move`` has not been trimmed after yet; returns whether it trimmed."""
        if not at_rest or latest_move == self._trimmed_after:
            return False
        self._trimmed_after = latest_move
        self._trim()
        self.trims += 1
        return True
