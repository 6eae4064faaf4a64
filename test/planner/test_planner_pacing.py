"""Pacing of the planner's servo ticks (flexaxis_planner.ros.pacing), without a ROS graph."""

from __future__ import annotations

import random

import pytest

from flexaxis_planner.ros.pacing import LockstepPacing, RealtimePacing, ServoClock, make_pacing

DT = 1_000_000  # 1 kHz
T0 = 5_000_000_123  # stamps of tick 0 (ROS clock)
WALL0 = 77_000_000_000  # monotonic wall clock at start
STALL = 200_000_000


def lockstep(window: int = 8) -> LockstepPacing:
    return LockstepPacing(ServoClock(T0, DT), window, WALL0)


def ack(pacer: LockstepPacing, tick: int, ticks: int, wall_ns: int = WALL0) -> int:
    """The encoder answers ``tick`` (its stamp anywhere inside the tick's period)."""
    return pacer.on_ack(T0 + tick * DT + DT // 3, ticks, wall_ns)


# --- the tick grid -------------------------------------------------------------------------
def test_servo_clock_maps_ticks_to_stamps_and_back():
    clock = ServoClock.at_rate(T0, 3000.0)
    assert clock.period_ns == 333_333
    for k in (0, 1, 2999, 10**7):
        assert clock.stamp_ns(k) == T0 + k * 333_333
        assert clock.tick_of(clock.stamp_ns(k)) == k
        assert clock.tick_of(clock.stamp_ns(k) + 333_332) == k
    assert clock.tick_of(T0 - 1) == -1
    assert ServoClock.at_rate(T0, 1000.0).ticks_in(2.0) == 2000


def test_make_pacing_picks_the_pacer_and_refuses_unknown_names():
    clock = ServoClock(T0, DT)
    assert isinstance(make_pacing("realtime", clock, 8, WALL0), RealtimePacing)
    pacer = make_pacing("lockstep", clock, 8, WALL0)
    assert isinstance(pacer, LockstepPacing) and pacer.window == 8
    with pytest.raises(ValueError, match="pacing must be one of"):
        make_pacing("fast", clock, 8, WALL0)


# --- realtime ------------------------------------------------------------------------------
def test_realtime_late_call_emits_exactly_the_due_ticks():
    pacer = RealtimePacing(DT, WALL0)
    assert pacer.on_timer(0, WALL0) == 1  # tick 0 is due at once
    assert pacer.on_timer(1, WALL0 + DT - 1) == 0
    assert pacer.on_timer(1, WALL0 + DT) == 1
    # 36.7 periods late: ticks 2 … 38 are due (tick 38 at WALL0 + 38·dt), tick 39 is not.
    assert pacer.on_timer(2, WALL0 + 38 * DT + 700_000) == 37
    assert pacer.on_timer(39, WALL0 + 38 * DT + 999_999) == 0
    assert pacer.on_timer(39, WALL0 + 39 * DT) == 1
    # Acks and moves never pace a realtime stream.
    assert pacer.on_ack(T0, 40, WALL0 + 39 * DT) == 0
    assert pacer.on_move(5000, 2.0, 40, WALL0 + 39 * DT) == 0


def test_realtime_catch_up_is_spread_over_calls_of_at_most_max_burst():
    pacer = RealtimePacing(DT, WALL0)
    wall = WALL0 + 250 * DT  # 251 ticks due
    sent = 0
    bursts = []
    while (n := pacer.on_timer(sent, wall)) > 0:
        bursts.append(n)
        sent += n
    assert bursts == [100, 100, 51]
    assert sent == pacer.due(wall) == 251


def test_realtime_stamps_never_drift_under_a_jittery_timer():
    """Each tick goes out at or after its due time, stamped t0 + k·dt, and the count keeps up."""
    rng = random.Random(3)
    clock = ServoClock(T0, DT)
    pacer = RealtimePacing(DT, WALL0)
    sent_at: list[int] = []
    wall = WALL0
    for _ in range(5000):
        wall += rng.choice([DT - 40_000, DT, DT + 40_000, 3 * DT, 17 * DT + 5])
        for _ in range(pacer.on_timer(len(sent_at), wall)):
            sent_at.append(wall)
        assert len(sent_at) == pacer.due(wall), "after every call all due ticks are out"
    for k, w in enumerate(sent_at):
        assert w >= WALL0 + k * DT, f"tick {k} went out early"
    stamps = [clock.stamp_ns(k) for k in range(len(sent_at))]
    assert stamps[0] == T0 and all(b - a == DT for a, b in zip(stamps, stamps[1:]))
    assert len(sent_at) == (wall - WALL0) // DT + 1


# --- lockstep ------------------------------------------------------------------------------
def test_lockstep_move_sends_a_window_then_releases_one_tick_per_answer():
    pacer = lockstep(window=8)
    assert pacer.on_move(end_tick=1000, hold_s=0.0, ticks=0, wall_ns=WALL0) == 8
    assert pacer.on_timer(8, WALL0 + DT) == 0, "during a move the timer does not pace"
    assert ack(pacer, 0, 8) == 1
    assert ack(pacer, 4, 9) == 4  # answers may skip ahead: ticks 0 … 4 answered
    assert ack(pacer, 2, 13) == 0, "an older answer releases nothing"
    assert ack(pacer, 4, 13) == 0, "a repeated answer releases nothing"
    assert pacer.room(13) == 0


def test_lockstep_never_exceeds_the_window_and_sends_the_whole_move():
    """A lossy, late, reordering encoder: never more than `window` unanswered, nothing skipped."""
    rng = random.Random(11)
    window, end_tick, hold_s = 5, 400, 0.05  # lockstep up to tick 450
    pacer = lockstep(window)
    sent = pacer.on_move(end_tick, hold_s, 0, WALL0)
    unanswered, issued = list(range(sent)), sent
    wall = WALL0
    while pacer.in_lockstep(sent):
        wall += 1000  # answers come fast: no stall
        if rng.random() < 0.2 or not unanswered:
            sent += pacer.on_timer(sent, wall)
        else:
            tick = unanswered.pop(rng.randrange(min(3, len(unanswered))))
            if rng.random() < 0.1:  # this answer is lost; a later one covers it
                continue
            sent += ack(pacer, tick, sent, wall)
        unanswered, issued = unanswered + list(range(issued, sent)), sent
        assert sent - 1 - pacer.acked <= window
    assert sent == end_tick + 50 + 1
    assert ack(pacer, sent - 1, sent, wall) == 0, "answers release nothing after the hold"


def test_lockstep_hold_ends_then_idle_ticks_go_out_at_servo_rate_within_the_window():
    pacer = lockstep(window=4)
    sent = pacer.on_move(end_tick=10, hold_s=0.003, ticks=0, wall_ns=WALL0)  # lockstep up to tick 13
    while pacer.in_lockstep(sent):
        sent += ack(pacer, sent - 1, sent)
    assert sent == 14 and pacer.lockstep_until == 13
    # Idle: one holding tick per timer call, however many answers come …
    assert ack(pacer, 13, sent) == 0
    for _ in range(3):
        assert pacer.on_timer(sent, WALL0) == 1
        sent += 1
    # … and the window still holds while the encoder is silent.
    assert pacer.on_timer(sent, WALL0) == 1
    sent += 1
    assert sent - 1 - pacer.acked == 4
    assert pacer.on_timer(sent, WALL0 + 10 * STALL) == 0, "idle ticks never overrun the window"
    assert ack(pacer, 15, sent) == 0 and pacer.on_timer(sent, WALL0) == 1


def test_lockstep_new_move_while_idle_releases_the_window_again():
    pacer = lockstep(window=3)
    assert pacer.on_timer(0, WALL0) == 1  # idle holding tick 0
    assert ack(pacer, 0, 1) == 0
    assert pacer.on_move(end_tick=100, hold_s=0.0, ticks=1, wall_ns=WALL0) == 3  # ticks 1 … 3


def test_lockstep_release_stops_at_the_hold_even_with_room_in_the_window():
    pacer = lockstep(window=32)
    assert pacer.on_move(end_tick=4, hold_s=0.002, ticks=0, wall_ns=WALL0) == 7  # ticks 0 … 6


def test_lockstep_stall_nudges_one_tick_per_stall_period():
    pacer = lockstep(window=2)
    sent = pacer.on_move(end_tick=1000, hold_s=0.0, ticks=0, wall_ns=WALL0)
    assert sent == 2
    assert pacer.on_timer(sent, WALL0 + STALL) == 0, "not yet stalled (strictly longer than stall_ns)"
    assert pacer.on_timer(sent, WALL0 + STALL + 1) == 1, "an answer went missing: one tick, window or not"
    sent += 1
    assert sent - 1 - pacer.acked == 3
    assert pacer.on_timer(sent, WALL0 + STALL + 2) == 0, "the nudge restarts the stall clock"
    assert pacer.on_timer(sent, WALL0 + 2 * STALL + 2) == 1
    sent += 1
    # An answer restarts the stall clock and releases the window from the answered tick.
    assert ack(pacer, 3, sent, WALL0 + 2 * STALL + 10) == 2
    sent += 2
    assert pacer.on_timer(sent, WALL0 + 3 * STALL + 10) == 0
    assert pacer.on_timer(sent, WALL0 + 3 * STALL + 11) == 1


def test_lockstep_a_move_restarts_the_stall_clock():
    pacer = lockstep(window=2)
    late = WALL0 + 50 * STALL  # long idle, no answer since the start
    sent = pacer.on_move(end_tick=1000, hold_s=0.0, ticks=0, wall_ns=late)
    assert pacer.on_timer(sent, late + STALL) == 0
    assert pacer.on_timer(sent, late + STALL + 1) == 1


# --- back-pressure from a slower consumer (the monitor) ---------------------------------------
def test_lockstep_a_slow_consumer_bounds_the_lead_and_its_answers_release_ticks():
    pacer = LockstepPacing(ServoClock(T0, DT), 8, WALL0, consumer_window=20)
    sent = pacer.on_move(end_tick=1000, hold_s=0.0, ticks=0, wall_ns=WALL0)
    assert pacer.on_consumer_ack("monitor", T0 - DT, sent, WALL0) == 0  # it has seen nothing yet
    while (n := ack(pacer, sent - 1, sent)) > 0:  # the axis answers everything at once
        sent += n
    assert sent == 20, "never more than consumer_window ticks past what the monitor processed"
    assert pacer.waited_on_consumers > 0
    assert pacer.on_timer(sent, WALL0 + 10 * STALL) == 0, "no nudge while the consumer holds the loop"
    released = pacer.on_consumer_ack("monitor", T0 + 11 * DT + DT // 2, sent, WALL0 + DT)
    assert released == 8  # the axis window (8) now binds again: 12 more allowed by the monitor
    sent += released
    assert sent - 1 - pacer.consumers["monitor"][0] <= 20


def test_lockstep_a_consumer_that_left_or_fell_silent_holds_nothing_back():
    pacer = LockstepPacing(ServoClock(T0, DT), 8, WALL0, consumer_window=20, consumer_timeout_ns=1_000_000_000)
    sent = pacer.on_move(end_tick=1000, hold_s=0.0, ticks=0, wall_ns=WALL0)
    pacer.on_consumer_ack("monitor", T0, sent, WALL0)
    assert pacer.room(30, WALL0) < 0
    assert pacer.room(30, WALL0 + 2_000_000_000) == 8 - (30 - 1 - pacer.acked), "silent past the timeout"
    pacer.forget("monitor")
    assert pacer.room(30, WALL0) == 8 - (30 - 1 - pacer.acked)
