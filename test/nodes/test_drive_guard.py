"""The drive guard (issue 22, item 2), pure: each attack of the issue refused, the controlled stop within the
limits, a resume only where the axis holds, and random setpoint sequences never commanding outside the stroke
or beyond the limits with their margins.

The machine is the nominal axis: stroke [0, 1] m, 2 m/s, 4 m/s^2, 1 kHz. Bounds are the guard's stated margins
(``CONTINUITY_MARGIN``, ``LIMIT_MARGIN``, ``POSITION_MARGIN``), recomputed here from the commands alone."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flexaxis_sim.nodes.drive_guard import (
    CONTINUITY_MARGIN,
    ControlledStop,
    DriveGuard,
    GuardMode,
    trajectory_refusal,
)
from flexaxis_sim.nodes.setpoint_guard import LIMIT_MARGIN, POSITION_MARGIN, PhysicalBounds

DT = 1e-3
VMAX, AMAX = 2.0, 4.0
BOUNDS = PhysicalBounds.of(("x",), [0.0], [1.0], [VMAX], [AMAX])
LOW, HIGH = -POSITION_MARGIN, 1.0 + POSITION_MARGIN
ROUNDING = 1e-9  # finite differences of positions of order 1 m at dt = 1 ms: ~1e-16/1e-6 m/s^2, far below this


def stream(guard: DriveGuard, positions, start=0) -> list[tuple[np.ndarray, object]]:
    """Feed one setpoint per tick (v, a the finite differences a planner would send); the commands and refusals."""
    out = []
    for p in positions:
        commands, refused = guard.setpoint([p], [0.0], [0.0])
        out.extend((c.position[0], refused) for c in commands)
    return out


def ramp(p0: float, v: float, ticks: int) -> list[float]:
    return [p0 + v * DT * k for k in range(1, ticks + 1)]


def accelerate(p0: float, a: float, ticks: int) -> list[float]:
    return [p0 + 0.5 * a * (DT * k) ** 2 for k in range(1, ticks + 1)]


def finite_differences(positions) -> tuple[np.ndarray, np.ndarray]:
    p = np.asarray(positions, dtype=float)
    v = np.diff(p) / DT
    return v, np.diff(v) / DT


# --- the attacks, each refused -----------------------------------------------------------------
@pytest.mark.parametrize("value", [5.0, -3.0, -1e6, 1e300])
def test_a_setpoint_outside_the_stroke_is_refused_and_the_axis_holds(value):
    guard = DriveGuard(BOUNDS, DT, [0.2])
    stream(guard, [0.2] * 10)
    commands, refused = guard.setpoint([value], [0.0], [0.0])
    assert refused is not None and refused.key == "refused_out_of_stroke"
    assert commands[0].position[0] == 0.2 and guard.mode is GuardMode.HOLDING  # at rest already: it holds
    out = stream(guard, [0.2] * 500)  # 500 good commands after 1e300: the axis is where it was
    assert all(p == 0.2 for p, _ in out) and guard.counts["streams_resumed"] == 2


def test_a_step_with_zero_velocity_and_acceleration_is_discontinuous():
    guard = DriveGuard(BOUNDS, DT, [0.5])
    stream(guard, [0.5] * 5)
    _, refused = guard.setpoint([0.51], [0.0], [0.0])  # 10 mm in 1 ms: 10 m/s, each field plausible
    assert refused is not None and refused.key == "refused_discontinuous" and "velocity" in refused.reason
    _, refused = guard.setpoint([0.5 + 2 * AMAX * DT**2 * 1.5], [0.0], [0.0])  # 12 µm: 12 m/s^2 from rest
    assert refused is not None and "acceleration" in refused.reason


def test_a_restarted_planner_is_refused_until_it_starts_where_the_axis_holds():
    guard = DriveGuard(BOUNDS, DT, [0.2414])
    stream(guard, [0.2414] * 10)
    out = stream(guard, [0.0] * 50)  # the restarted planner: 0.2414 -> 0.0000 m
    assert all(p == 0.2414 for p, _ in out) and guard.counts["refused_discontinuous"] == 50
    out = stream(guard, [0.2414] * 5)  # a planner that read where the axis is
    assert all(r is None for _, r in out) and guard.mode is GuardMode.FOLLOWING


def test_a_catch_up_after_a_stall_is_refused_from_the_stop_it_caused():
    guard = DriveGuard(BOUNDS, DT, [0.0])
    stream(guard, accelerate(0.0, AMAX, 250))  # 1 m/s at 0.125 m
    commands = guard.lose_stream()  # 2 s without a setpoint: beyond the bridging horizon
    held = guard.held
    assert held is not None and guard.counts["controlled_stops"] == 1 and len(commands) > 200
    _, refused = guard.setpoint([0.125 + 0.152], [1.0], [0.0])  # the planner's catch-up, 152 mm on
    assert refused is not None and refused.key == "refused_discontinuous"
    assert guard.held[0] == held[0]


def test_a_refused_stream_is_never_resumed_by_a_jump():
    guard = DriveGuard(BOUNDS, DT, [0.0])
    stream(guard, accelerate(0.0, AMAX, 250))
    p, v = 0.125, 1.0
    stream(guard, [2.0])  # one bad setpoint mid-move: the axis stops
    assert guard.mode is GuardMode.STOPPING
    out = stream(guard, ramp(p + v * DT, v, 600))  # the stream goes on as if nothing happened
    assert all(r is not None for _, r in out)  # every one refused: it no longer starts where the axis is
    assert guard.mode is GuardMode.HOLDING and guard.counts["controlled_stops"] == 1


# --- the controlled stop ----------------------------------------------------------------------------------
@pytest.mark.parametrize("jerk", [None, 100.0])
@pytest.mark.parametrize("p0, v0, a0", [(0.5, 2.0, 0.0), (0.5, -2.0, 3.0), (0.3, 0.3, -4.0), (0.7, 1.0, 4.0)])
def test_a_controlled_stop_decelerates_within_the_limits_and_holds_inside_the_stroke(jerk, p0, v0, a0):
    stop = ControlledStop(BOUNDS, DT, [p0], [v0], [a0], None if jerk is None else np.array([jerk]))
    positions = [p0 - v0 * DT, p0]  # the tick before: the state's velocity as a finite difference
    while not stop.at_rest:
        positions.append(stop.step().position[0])
        assert stop.ticks < 5000
    v, a = finite_differences(positions)
    assert np.all(np.abs(a[1:]) <= AMAX + ROUNDING + (0 if jerk is None else jerk * DT))
    assert LOW <= min(positions) and max(positions) <= HIGH
    assert v[-1] == 0.0 or abs(v[-1]) <= AMAX * DT  # the last tick comes to rest
    if jerk is not None:  # jerk-limited: the commanded acceleration moves by at most J·dt a tick
        commands = ControlledStop(BOUNDS, DT, [p0], [v0], [a0], np.array([jerk]))
        accelerations = [a0]
        while not commands.at_rest:
            accelerations.append(commands.step().acceleration[0])
        assert np.max(np.abs(np.diff(accelerations[:-1]))) <= jerk * DT * (1 + 1e-9)


def test_a_setpoint_from_which_the_axis_could_not_stop_inside_the_stroke_is_refused():
    guard = DriveGuard(BOUNDS, DT, [0.5])
    guard.mode, guard.velocity = GuardMode.FOLLOWING, np.array([1.5])  # a stream already at 1.5 m/s
    out = stream(guard, ramp(0.5, 1.5, 600))  # 1.5 m/s toward the end, 0.1 m before it
    refused = [r for _, r in out if r is not None]
    assert refused and refused[0].key == "refused_out_of_stroke" and "could not stop" in refused[0].reason
    first = next(p for p, r in out if r is not None)  # at 1.5 m/s and 8 m/s^2 the stop takes 0.14 m
    assert first == pytest.approx(HIGH - 1.5**2 / (2 * LIMIT_MARGIN * AMAX), abs=2 * 1.5 * DT)


# --- every trajectory point ---------------------------------------------------------------------------------
def test_every_point_of_a_trajectory_is_checked():
    t = np.array([0.0, 0.5, 1.0])
    zeros = np.zeros((3, 1))
    assert trajectory_refusal(BOUNDS, t, np.array([[0.0], [0.4], [0.8]]), zeros, zeros) is None
    far = trajectory_refusal(BOUNDS, t, np.array([[0.0], [0.4], [5.0]]), zeros, zeros)
    assert far.key == "refused_out_of_stroke" and "points[2]" in far.reason
    fast = trajectory_refusal(BOUNDS, np.array([0.0, 0.01]), np.array([[0.0], [0.9]]), np.zeros((2, 1)), np.zeros((2, 1)))
    assert fast.key == "refused_discontinuous" and "90 m/s" in fast.reason
    huge_v = trajectory_refusal(BOUNDS, t, np.array([[0.0], [0.4], [0.8]]), np.array([[0.0], [1e300], [0.0]]), zeros)
    assert huge_v.key == "refused_over_limit"


# --- random sequences -------------------------------------------------------------------------------------
WILD = (5.0, -3.0, -1e6, 1e300, -1e300, 1.7e308)
EVENTS = st.lists(st.tuples(st.sampled_from(["walk"] * 8 + ["wild", "step", "stay"]), st.floats(-1.0, 1.0)),
                  min_size=50, max_size=300)


def setpoint_sequence(events) -> list[float]:
    """Mostly a plausible stream (a random walk in acceleration, up to 3 x the limits), with the issue's wild
    values, steps anywhere in [-0.5, 1.5] m and pauses in it."""
    p, v, seq = 0.0, 0.0, []
    for kind, x in events:
        if kind == "walk":
            v = float(np.clip(v + 3 * AMAX * x * DT, -3 * VMAX, 3 * VMAX))
            p = p + v * DT
        elif kind == "wild":
            p, v = WILD[int(abs(x) * 5.999)], 0.0
        elif kind == "step":
            p, v = 0.5 + x, 0.0
        seq.append(p)
    return seq


@given(EVENTS, st.booleans())
@settings(max_examples=100, deadline=None)
def test_nothing_the_plant_receives_leaves_the_stroke_or_the_limits_with_margin(events, stop_at_end):
    sequence = setpoint_sequence(events)
    guard = DriveGuard(BOUNDS, DT, [0.0])
    positions = [0.0, 0.0] + [p for p, _ in stream(guard, sequence)]
    if stop_at_end:  # and the stream lost on top of it
        positions += [c.position[0] for c in guard.lose_stream()]
    v, a = finite_differences(positions)
    assert LOW <= min(positions) and max(positions) <= HIGH
    assert np.all(np.abs(v) <= CONTINUITY_MARGIN * VMAX + ROUNDING)
    assert np.all(np.abs(a) <= max(CONTINUITY_MARGIN, LIMIT_MARGIN) * AMAX + ROUNDING)


def test_a_smooth_stream_with_setpoints_lost_on_the_way_is_followed():
    guard = DriveGuard(BOUNDS, DT, [0.0])
    positions = [0.0] + accelerate(0.0, AMAX, 400)  # at max_acceleration, 25 setpoints lost in the middle
    kept = list(range(0, 200)) + list(range(225, 401))
    previous = 0
    for k in kept[1:]:
        _, refused = guard.setpoint([positions[k]], [0.0], [0.0], steps=k - previous)
        assert refused is None, refused  # before this rule: 50 m/s^2 after the gap (the gap's mean velocity)
        previous = k
    assert guard.mode is GuardMode.FOLLOWING and guard.position[0] == positions[400]
