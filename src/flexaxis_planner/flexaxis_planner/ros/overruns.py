"""Late servo ticks, counted where they happen. No rclpy.

In realtime pacing tick k is due at ``wall0 + k·dt`` (:class:`~.pacing.RealtimePacing`); a tick sent
at wall time w is late by ``w − due(k)``. A tick late by more than one period is an *overrun*: the
drive saw a cycle without a new setpoint. :class:`TickLateness` counts overruns and the worst
lateness over the node's life and over the current move (the move report's figures), and how many
were later than ``stall_ns`` (5 ms by default: a stop-and-go on a real axis).
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class LatenessCounts:
    """Ticks seen, overruns (late by more than a period), stalls (late by more than stall_ns), worst lateness."""

    ticks: int = 0
    overruns: int = 0
    stalls: int = 0
    worst_ns: int = 0

    def add(self, lateness_ns: int, period_ns: int, stall_ns: int) -> None:
        self.ticks += 1
        self.overruns += lateness_ns > period_ns
        self.stalls += lateness_ns > stall_ns
        self.worst_ns = max(self.worst_ns, lateness_ns)

    def as_values(self, prefix: str = "") -> dict[str, float | int]:
        """Status / report key-values: counts and the worst lateness in seconds."""
        return {f"{prefix}late_ticks": self.overruns, f"{prefix}stalled_ticks": self.stalls,
                f"{prefix}worst_lateness_s": self.worst_ns / 1e9}


@dataclass
class TickLateness:
    """Lateness of every sent tick: over the node's life (``total``) and since the last move began (``move``)."""

    period_ns: int
    stall_ns: int = 5_000_000
    total: LatenessCounts = field(default_factory=LatenessCounts)
    move: LatenessCounts = field(default_factory=LatenessCounts)

    def __post_init__(self) -> None:
        if self.period_ns <= 0 or self.stall_ns <= 0:
            raise ValueError(f"period_ns and stall_ns must be > 0, got {self.period_ns} and {self.stall_ns}")

    def sent(self, tick: int, wall_ns: int, wall0_ns: int) -> None:
        """Tick ``tick`` went out at ``wall_ns``; it was due at ``wall0_ns + tick·period_ns``."""
        lateness = max(0, wall_ns - (wall0_ns + tick * self.period_ns))
        self.total.add(lateness, self.period_ns, self.stall_ns)
        self.move.add(lateness, self.period_ns, self.stall_ns)

    def new_move(self) -> LatenessCounts:
        """Start counting a new move; returns the counts of the one before."""
        finished, self.move = self.move, LatenessCounts()
        return finished
