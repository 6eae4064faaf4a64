"""Noticing that a peer stopped talking: a stream heard before and silent for too long. No rclpy.

A node that depends on a peer's stream (the planner on the encoder's answers, the
monitor on the measurements) feeds :meth:`SilenceWatch.heard` from its callback and
asks :meth:`SilenceWatch.check` from a timer; the answer changes once per transition,
so the node reports a lost peer once, and its return once.
"""

from __future__ import annotations

SILENT = "silent"
BACK = "back"


class SilenceWatch:
    """Transitions of one stream: ``SILENT`` after ``timeout_ns`` without a message, ``BACK`` on the next."""

    def __init__(self, timeout_ns: int) -> None:
        self.timeout_ns = timeout_ns
        self.last_ns: int | None = None  # wall time of the last message
        self.silent = False
        self.silences = 0

    def heard(self, wall_ns: int) -> str | None:
        """A message arrived; ``BACK`` if the stream had been reported silent."""
        self.last_ns = wall_ns
        if self.silent:
            self.silent = False
            return BACK
        return None

    def check(self, wall_ns: int) -> str | None:
        """``SILENT`` once, when a stream heard before has been quiet for longer than the timeout."""
        if self.silent or self.last_ns is None or wall_ns - self.last_ns <= self.timeout_ns:
            return None
        self.silent = True
        self.silences += 1
        return SILENT

    def silent_for_s(self, wall_ns: int) -> float:
        return 0.0 if self.last_ns is None else (wall_ns - self.last_ns) / 1e9
