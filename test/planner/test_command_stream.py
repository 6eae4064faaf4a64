"""A command stream as a base (issue 29, item 5, the offline core): held, tracked within the limits, shaped."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import signal

from flexaxis_planner.command_stream import CommandStream
from flexaxis_planner.envelope import Envelope
from flexaxis_planner.filters.shapers import make_shaper
from flexaxis_planner.filters.stream import filter_taps

DT = 1e-3
V_MAX, A_MAX = 2.0, 4.0
ZVD = filter_taps(make_shaper("zvd", 9.8, 0.0132), DT)
IDENTITY = np.array([1.0])


def envelope(joints: int = 1) -> Envelope:
    return Envelope.of([f"j{k}" for k in range(joints)], [0.0] * joints, [1.0] * joints, [V_MAX] * joints,
                       [A_MAX] * joints)


def run(stream: CommandStream, commands: dict[int, list[float]], ticks: int) -> np.ndarray:
    """(ticks, 3, J): the stream's output, each command given before its tick's step."""
    out = []
    for k in range(ticks):
        if k in commands:
            assert stream.command(commands[k]) is None
        out.append(stream.step())
    return np.array(out)


def smooth_commands(period_ticks: int, ticks: int) -> dict[int, list[float]]:
    """A minimum-jerk 0.2 -> 0.6 m in 1 s (peaks 0.75 m/s, 2.3 m/s^2), sampled every ``period_ticks``."""
    def at(k: int) -> float:
        s = min(max((k * DT - 0.1) / 1.0, 0.0), 1.0)
        return 0.2 + 0.4 * (10 * s**3 - 15 * s**4 + 6 * s**5)
    return {k: [at(k)] for k in range(0, ticks, period_ticks)}


def test_at_the_servo_rate_the_output_is_the_commands_through_the_fir():
    """Independent reference: np.convolve of the commands with the taps (the line pre-filled at the start)."""
    ticks = 1500
    commands = smooth_commands(1, ticks)
    out = run(CommandStream(envelope(), DT, [ZVD], [0.2]), commands, ticks)
    x = np.array([commands[k][0] for k in range(ticks)])
    expected = np.convolve(np.concatenate([np.full(ZVD.size - 1, 0.2), x]), ZVD)[ZVD.size - 1:ZVD.size - 1 + ticks]
    np.testing.assert_allclose(out[:, 0, 0], expected, rtol=0, atol=1e-12)  # sums of O(1) terms: ~1e-15
    velocity = np.diff(np.concatenate([[0.2], x])) / DT
    np.testing.assert_allclose(out[:, 1, 0], np.convolve(velocity, ZVD)[:ticks], rtol=0, atol=1e-9)


def test_a_slower_stream_is_its_linear_interpolation_one_period_late():
    ticks, period = 1500, 10
    commands = smooth_commands(period, ticks)
    out = run(CommandStream(envelope(), DT, [IDENTITY], [0.2]), commands, ticks)
    arrivals = np.array(sorted(commands))
    values = np.array([commands[k][0] for k in arrivals])
    late = np.interp(np.arange(1, ticks + 1) - period, arrivals, values)
    # each ramp's corner is rounded at a_max: a slope change Δs takes Δs/(a_max·dt) ticks, x falling behind by
    # up to Δs²/(2·a_max) before the next ramp, aimed from where x is, takes it up again (no drift)
    slope_change = np.max(np.abs(np.diff(np.diff(values) / (period * DT))))
    assert np.max(np.abs(out[:, 0, 0] - late)) <= slope_change**2 / A_MAX
    assert np.max(np.abs(out[:, 2, 0])) <= A_MAX * (1 + 1e-12) and np.max(np.abs(out[:, 1, 0])) <= V_MAX


def test_a_step_is_followed_within_the_limits_without_overshoot_and_the_shaped_residual_is_small():
    ticks = 2500
    stream = CommandStream(envelope(), DT, [ZVD], [0.2])
    out = run(stream, {k: [0.8] for k in range(0, 30, 10)}, ticks)  # a step of 0.6 m, three times, then silence
    x_peak = np.max(out[:, 0, 0])
    assert x_peak <= 0.8 + 1e-12 and out[-1, 0, 0] == pytest.approx(0.8, abs=1e-12) and stream.held
    assert np.max(np.abs(out[:, 1, 0])) <= V_MAX * (1 + 1e-12) and np.max(np.abs(out[:, 2, 0])) <= A_MAX * (1 + 1e-12)
    assert envelope().violation(out, DT) is None
    assert stream.stale()
    omega, zeta = 2 * np.pi * 9.8, 0.0132
    mode = signal.lti([[0, 1], [-omega**2, -2 * zeta * omega]], [[0], [-1]], [[1, 0]], [[0]])
    unshaped = run(CommandStream(envelope(), DT, [IDENTITY], [0.2]), {k: [0.8] for k in range(0, 30, 10)}, ticks)

    def residual(acceleration):
        _, _, state = signal.lsim(mode, np.concatenate([[0.0], acceleration]), np.arange(acceleration.size + 1) * DT)
        q, dq = state[-1]
        return np.hypot(q, (dq + zeta * omega * q) / (omega * np.sqrt(1 - zeta**2)))

    assert residual(out[:, 2, 0]) <= 0.02 * residual(unshaped[:, 2, 0])


@settings(max_examples=20, deadline=None, derandomize=True)
@given(st.lists(st.tuples(st.integers(1, 40), st.floats(0.0, 1.0)), min_size=1, max_size=30))
def test_any_command_sequence_stays_in_the_stroke_and_the_limits(moves):
    stream = CommandStream(envelope(), DT, [ZVD], [0.5])
    commands, tick = {}, 0
    for gap, value in moves:
        commands[tick] = [value]
        tick += gap
    out = run(stream, commands, tick + 1300)  # a stroke at the limits (0.75 s) and ZVD (0.1 s), with room
    assert envelope().violation(out, DT) is None


def test_bad_commands_are_refused_counted_and_change_nothing():
    stream = CommandStream(envelope(2), DT, [ZVD, ZVD], [0.2, 0.3])
    for bad, code, text in (([0.5], "malformed", "1 value(s), the stream 2 joint(s)"),
                            ([np.nan, 0.5], "not_finite", "finite"),
                            ([0.5, 1.5], "out_of_stroke", "command 1.5 m of joint 'j1' is outside the stroke [0, 1] m"),
                            (["a", 0.1], "malformed", "one number per joint")):
        reason = stream.command(bad)
        assert reason is not None and text in reason and stream.refused[code] >= 1
        stream.step()
    assert stream.accepted == 0 and stream.held and np.all(stream.position == [0.2, 0.3])
    assert sum(stream.refused.values()) == 4


def test_a_start_outside_the_stroke_is_refused():
    with pytest.raises(ValueError, match="inside the stroke"):
        CommandStream(envelope(), DT, [ZVD], [1.5])


def test_a_stream_that_repeats_its_last_command_settles_on_it_without_ringing():
    """Teleoperation repeats its last command: a 200 Hz ramp at 0.6 m/s that stops, then the same value, must come
    to rest on it. Before the ramp's speed was capped each repeated command aimed a 5 ms ramp from where x had
    overshot, and x rang around the command for ever (a limit cycle at a_max)."""
    ticks = 3000
    commands = {k: [min(0.2 + 0.6 * max(k - 50, 0) * DT, 0.5)] for k in range(0, ticks, 5)}
    stream = CommandStream(envelope(), DT, [IDENTITY], [0.2])
    out = run(stream, commands, ticks)
    assert stream.held and out[-1, 0, 0] == 0.5
    after = out[600:, 1, 0]  # the stream holds from tick 550 on: x turns back once at most
    moving = after[np.abs(after) > 1e-9]  # the last ticks before the snap carry ~1e-13 m/s of round-off
    assert np.count_nonzero(np.diff(np.sign(moving)) != 0) <= 1
