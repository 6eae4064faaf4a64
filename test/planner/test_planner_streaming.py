"""Streaming: the delay line equals np.convolve; the streamer equals plan(); preemption is seamless."""

from __future__ import annotations

import numpy as np
import pytest
from planner_reference import law_residual

from flexaxis_planner.filters import Box, DampedBox
from flexaxis_planner.filters.shapers import make_shaper
from flexaxis_planner.filters.stream import StreamingFilter, filter_taps
from flexaxis_planner.laws import JERK_LAWS, LAW_NAMES, plan
from flexaxis_planner.machine import Limits, Mode
from flexaxis_planner.streamer import SetpointStreamer

LIM = Limits(2.0, 4.0)
MODE = Mode(9.8, 0.0132)
DT = 1e-3


@pytest.mark.parametrize("filt", [make_shaper("zvd", 9.8, 0.0132), make_shaper("ei", 13.0, 0.1),
                                  Box(0.1234), DampedBox(0.1, 2.0)])
@pytest.mark.parametrize("joints", [1, 3])
def test_streaming_filter_equals_offline_convolution(filt, joints):
    rng = np.random.default_rng(7)
    x = rng.normal(size=(2000, joints)).cumsum(axis=0)
    sf = StreamingFilter.from_filter(filt, DT, joints, initial=x[0])
    online = np.array([sf.push(row) for row in x])
    assert sf.taps.sum() == pytest.approx(1.0, abs=1e-12)
    for j in range(joints):
        padded = np.concatenate([np.full(sf.length - 1, x[0, j]), x[:, j]])
        offline = np.convolve(padded, sf.taps)[sf.length - 1:sf.length - 1 + x.shape[0]]
        np.testing.assert_allclose(online[:, j], offline, rtol=0, atol=1e-12 * np.max(np.abs(x)))


def test_scalar_push_and_zero_initial_state():
    sf = StreamingFilter(np.array([0.25, 0.5, 0.25]))
    out = [sf.push(v) for v in (1.0, 1.0, 1.0, 0.0)]
    assert out == [0.25, 0.75, 1.0, 0.75]


def test_taps_interpolate_fractional_delays():
    s = make_shaper("zv", 9.8)  # second impulse at 51.0204... ms: between ticks 51 and 52
    taps = filter_taps(s, DT)
    frac = s.times[1] / DT - 51
    np.testing.assert_allclose(taps[[0, 51, 52]], [0.5, 0.5 * (1 - frac), 0.5 * frac], atol=1e-12)
    assert np.count_nonzero(taps) == 3


def test_streaming_shaper_on_an_upstream_stream_equals_the_shaped_law():
    """Impulses on the tick grid (10 Hz, 1 ms): shaping bang-bang samples online gives plan('zv') exactly."""
    mode = Mode(10.0, 0.0)
    raw = plan("bangbang", 0.0, 0.9, LIM, None, DT)
    shaped = plan("zv", 0.0, 0.9, LIM, mode, DT)
    sf = StreamingFilter.from_filter(make_shaper("zv", 10.0), DT, initial=0.0)
    stream = np.concatenate([raw.position, np.full(shaped.t.size - raw.t.size, 0.9)])
    online = np.array([sf.push(v) for v in stream])
    np.testing.assert_allclose(online, shaped.position, atol=1e-12)


def _run(streamer, ticks=None):
    out = []
    while streamer.is_moving if ticks is None else len(out) < ticks:
        out.append(streamer.step())
    return tuple(np.array([o[i] for o in out]) for i in range(3))


@pytest.mark.parametrize("law", LAW_NAMES)
def test_streamer_from_rest_equals_plan(law):
    s = SetpointStreamer(law, 0.1, LIM, MODE, DT)
    info = s.set_goal(0.8)
    p, v, a = _run(s)
    tr = plan(law, 0.1, 0.8, LIM, MODE, DT)
    np.testing.assert_allclose(p[:, 0], tr.position, rtol=0, atol=1e-12)
    np.testing.assert_allclose(v[:, 0], tr.velocity, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a[:, 0], tr.acceleration, rtol=0, atol=1e-12)
    assert info.start_tick == 0 and info.end_tick == tr.t.size - 1 and info.duration_s == tr.duration_s
    # a second move from rest is again plan() from the new position
    s.set_goal(0.3)
    p2, _, _ = _run(s)
    np.testing.assert_allclose(p2[:, 0], plan(law, 0.8, 0.3, LIM, MODE, DT).position, atol=1e-12)


def test_streamer_multi_joint_equals_plan_and_holds_when_idle():
    lim = Limits([2.0, 1.0], [4.0, 2.0])
    s = SetpointStreamer("jerk", [0.0, 0.2], lim, MODE, DT)
    for _ in range(5):
        p, v, a = s.step()
        np.testing.assert_array_equal(p, [0.0, 0.2])
        np.testing.assert_array_equal(v, [0.0, 0.0])
    assert s.tick == 5 and not s.is_moving
    info = s.set_goal([0.9, -0.1])
    assert info.start_tick == 5
    p, v, a = _run(s)
    tr = plan("jerk", [0.0, 0.2], [0.9, -0.1], lim, MODE, DT)
    np.testing.assert_allclose(p, tr.position, atol=1e-12)
    assert s.tick - 1 == info.end_tick
    for _ in range(3):
        hold = s.step()
        np.testing.assert_array_equal(hold[0], [0.9, -0.1])
        np.testing.assert_array_equal(hold[1], [0.0, 0.0])


def _own_increments(law, goals, start, limits, mode):
    incs = []
    for a, b in ((start, goals[0]), (start, goals[1]), (goals[0], goals[1])):
        tr = plan(law, a, b, limits, mode, DT)
        incs.append([np.max(np.abs(np.diff(x))) if x.size > 1 else 0.0
                     for x in (tr.position, tr.velocity, tr.acceleration)])
    return np.max(np.array(incs), axis=0)


def _preempted(law, tick, goals, start=0.0, limits=LIM, mode=MODE):
    s = SetpointStreamer(law, start, limits, mode, DT)
    s.set_goal(goals[0])
    before = _run(s, tick)
    info = s.set_goal(goals[1])
    after = _run(s)
    p, v, a = (np.concatenate([x, y])[:, 0] for x, y in zip(before, after))
    return s, info, p, v, a


PREEMPTIONS = [(150, (0.9, 0.2)), (400, (0.9, 0.2)), (400, (0.9, 1.5)), (700, (0.9, 0.0)), (980, (0.9, 0.5)),
               (60, (0.9, -0.4))]


@pytest.mark.parametrize("law", LAW_NAMES)
@pytest.mark.parametrize("tick, goals", PREEMPTIONS)
def test_preemption_is_seamless_and_within_limits(law, tick, goals):
    s, info, p, v, a = _preempted(law, tick, goals)
    assert info.preempted or info.strategy == "fresh"
    assert p[-1] == goals[1] and v[-1] == 0.0 and a[-1] == 0.0
    assert np.all(np.isfinite(p)) and np.all(np.isfinite(v)) and np.all(np.isfinite(a))
    own = _own_increments(law, goals, 0.0, LIM, MODE)
    if law == "um_zv":  # negative impulses: copies of the old and new base may add (Σ|A_i| = 3); no promise
        own = own * np.array([1.0, 3.0, 3.0])
    for x, bound in zip((p, v, a), own):
        jumps = np.abs(np.diff(x))[tick - 2:tick + 1]
        assert np.all(jumps <= bound * (1 + 1e-9) + 1e-15), (law, jumps, bound)
    if law != "um_zv":
        assert np.max(np.abs(v)) <= 2.0 * (1 + 1e-9)
        assert np.max(np.abs(a)) <= 4.0 * (1 + 1e-9)
    if law in JERK_LAWS:
        design = plan(law, 0.0, goals[0], LIM, MODE, DT).metadata["design_jerk"][0]
        assert np.max(np.abs(np.diff(a))) <= design * DT * (1 + 1e-9)


@pytest.mark.parametrize("law, mode", [("zv", MODE), ("zvd", MODE), ("damped_jerk", MODE), ("jerk", Mode(9.8)),
                                       ("mzv", MODE), ("2hump_ei", MODE)])
@pytest.mark.parametrize("tick, goals", [(400, (0.9, 0.2)), (700, (0.9, 0.0)), (150, (0.9, 1.5))])
def test_preempted_move_still_cancels_the_mode(law, mode, tick, goals):
    _, _, p, _, _ = _preempted(law, tick, goals, mode=mode)
    base = plan("bangbang", 0.0, goals[0], LIM, None, DT)
    t_f = (p.size - 1) * DT
    r = law_residual(p, DT, t_f, mode.frequency_hz, mode.damping_ratio)
    r0 = law_residual(base.position, DT, base.duration_s, mode.frequency_hz, mode.damping_ratio)
    assert r < 2e-3 * r0


def test_preemption_strategies():
    # the box law needs the coast fallback when the replanned base would step the acceleration twice within T_j
    _, info, *_ = _preempted("jerk", 400, (0.9, 0.2))
    assert info.strategy == "coast_replan"
    # in the filter tail, after the base has finished: a fresh base is appended
    tr = plan("zvd", 0.0, 0.9, LIM, MODE, DT)
    tail = int(tr.metadata["base_duration_s"] / DT) + 20
    _, info, p, v, _ = _preempted("zvd", tail, (0.9, 0.4))
    assert info.strategy == "after_base"
    # same goal: nothing changes; before the first tick: a fresh plan
    s = SetpointStreamer("zvd", 0.0, LIM, MODE, DT)
    s.set_goal(0.9)
    assert s.set_goal(0.4).strategy == "fresh"
    _run(s, 10)
    first = s.set_goal(0.7)
    assert s.set_goal(0.7).strategy == "unchanged" and s.end_tick == first.end_tick


def test_repeated_preemptions_multi_joint():
    lim = Limits([2.0, 1.5], [4.0, 3.0], [80.0, 80.0])
    s = SetpointStreamer("zvd", [0.0, 0.0], lim, MODE, DT)
    rng = np.random.default_rng(3)
    out = []
    for k in range(6):
        s.set_goal(rng.uniform(-0.5, 1.0, size=2))
        out.extend(s.step() for _ in range(int(rng.integers(50, 300))))
    goal = s.goal
    while s.is_moving:
        out.append(s.step())
    p = np.array([o[0] for o in out])
    v = np.array([o[1] for o in out])
    a = np.array([o[2] for o in out])
    np.testing.assert_array_equal(p[-1], goal)
    assert np.all(np.abs(v) <= np.array([2.0, 1.5]) * (1 + 1e-9))
    assert np.all(np.abs(a) <= np.array([4.0, 3.0]) * (1 + 1e-9))
    assert np.all(np.abs(np.diff(a, axis=0)) <= 80.0 * DT * (1 + 1e-9))


@pytest.mark.parametrize("law", ["zvd", "jerk", "bangbang", "minjerk"])
def test_a_preemption_planned_ahead_equals_set_goal_at_that_tick(law):
    """Planned at tick 300 for tick 340 (off the tick path), installed at 340: the stream of set_goal at 340."""
    inline = SetpointStreamer(law, 0.0, LIM, MODE, DT)
    inline.set_goal(0.9)
    before = _run(inline, 340)
    inline_info = inline.set_goal(0.2)
    expected = _run(inline)

    ahead = SetpointStreamer(law, 0.0, LIM, MODE, DT)
    ahead.set_goal(0.9)
    _run(ahead, 300)
    request = ahead.preemption(0.2, 340)
    planned = request.plan()  # the tick path goes on meanwhile
    early = _run(ahead, 40)
    with pytest.raises(ValueError, match="planned for tick 340"):
        SetpointStreamer(law, 0.0, LIM, MODE, DT).install(planned)
    info = ahead.install(planned)
    got = _run(ahead)
    assert (info.start_tick, info.end_tick, info.strategy) == (inline_info.start_tick, inline_info.end_tick, inline_info.strategy)
    for x, y in zip(early, (b[300:] for b in before)):
        assert np.array_equal(x, y)
    for x, y in zip(got, expected):
        assert np.array_equal(x, y)
    assert ahead.preemption(0.5, 10**6) is None  # the move is over by then
