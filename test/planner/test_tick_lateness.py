"""Late ticks counted against the wall-clock grid that RealtimePacing keeps."""

from __future__ import annotations

import pytest

from flexaxis_planner.ros.overruns import TickLateness
from flexaxis_planner.ros.pacing import RealtimePacing

MS = 1_000_000


def drive(pacing: RealtimePacing, lateness: TickLateness, calls_ms: list[float]) -> int:
    """Timer calls at the given wall times (ms after wall0); every tick the pacer releases is sent."""
    ticks = 0
    for at_ms in calls_ms:
        wall = pacing.wall0_ns + round(at_ms * MS)
        for _ in range(pacing.on_timer(ticks, wall)):
            lateness.sent(ticks, wall, pacing.wall0_ns)
            ticks += 1
    return ticks


def test_a_punctual_timer_has_no_overrun():
    pacing, lateness = RealtimePacing(MS, 10**12), TickLateness(MS)
    sent = drive(pacing, lateness, [k + 0.3 for k in range(100)])
    assert sent == 100 and lateness.total.overruns == 0 and lateness.total.worst_ns == 300_000


def test_a_stalled_timer_counts_the_ticks_it_sent_late():
    """A 7.5 ms stall after tick 9: the catch-up burst sends ticks 10..17 late by 7.5..0.5 ms."""
    pacing, lateness = RealtimePacing(MS, 10**12), TickLateness(MS)
    calls = [float(k) for k in range(10)] + [17.5] + [float(k) for k in range(18, 30)]
    assert drive(pacing, lateness, calls) == 30
    # late by 7.5, 6.5, ..., 0.5 ms: more than a period for 10..16, more than 5 ms for 10..12
    assert lateness.total.overruns == 7 and lateness.total.stalls == 3
    assert lateness.total.worst_ns == pytest.approx(7.5 * MS)
    assert lateness.total.as_values() == {"late_ticks": 7, "stalled_ticks": 3, "worst_lateness_s": 0.0075}


def test_counts_per_move():
    pacing, lateness = RealtimePacing(MS, 0), TickLateness(MS)
    drive(pacing, lateness, [0.0, 3.5])  # ticks 1..3 late by 2.5, 1.5, 0.5 ms
    before = lateness.new_move()
    assert (before.ticks, before.overruns) == (4, 2)
    lateness.sent(4, 4 * MS, 0)
    assert lateness.move.overruns == 0 and lateness.total.overruns == 2 and lateness.move.ticks == 1


def test_bad_period():
    with pytest.raises(ValueError, match="period_ns and stall_ns must be > 0"):
        TickLateness(0)
