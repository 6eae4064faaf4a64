"""The planner's command-stream input without a graph (ros/stream_input): messages in, ticks stepped, compared
with the offline CommandStream fed the same commands at the same ticks."""

from __future__ import annotations

import numpy as np
import pytest
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from flexaxis_planner.command_stream import CommandStream
from flexaxis_planner.envelope import Envelope
from flexaxis_planner.filters.shapers import make_shaper
from flexaxis_planner.filters.stream import filter_taps
from flexaxis_planner.ros.planner_params import PLANNER_PARAMS, build_streamer, check_planner_settings
from flexaxis_planner.ros.stream_input import FINISHED, RESUMED, STALE, STARTED, StreamInput
from test_command_stream import run as run_offline  # the offline stream, each command before its tick

DEFAULTS = {p.name: p.default for p in PLANNER_PARAMS}
DT = 1e-3
ZVD = filter_taps(make_shaper("zvd", 9.8, 0.0132), DT)  # the default mode (frequency_hz, damping_ratio)
EXACT = 1e-12  # same arithmetic in the same order: round-off can only enter through a reordering (~1e-16 m)


def config(joints: list[str], law: str = "zvd", **more: object) -> dict:
    return {**DEFAULTS, "law": law, "joints": joints, **more}


def make_input(joints: list[str], kind: str = "stream_forward_command", start: list[float] | None = None,
               law: str = "zvd", timeout_s: float = 0.5) -> StreamInput:
    start = [0.2] * len(joints) if start is None else start
    return StreamInput(kind, joints, build_streamer(config(joints, law), start=start), start, timeout_s)


def offline(joints: int, start: list[float], taps: np.ndarray = ZVD) -> CommandStream:
    env = Envelope.of([f"j{k}" for k in range(joints)], [0.0] * joints, [1.0] * joints, [2.0] * joints, [4.0] * joints)
    return CommandStream(env, DT, [taps] * joints, start)


def forward(values: list[float]) -> Float64MultiArray:
    return Float64MultiArray(data=[float(v) for v in values])


def trajectory(names: list[str], values: list[float], points: int = 1) -> JointTrajectory:
    return JointTrajectory(joint_names=names,
                           points=[JointTrajectoryPoint(positions=[float(v) for v in values])] * points)


def ramp_and_stop(ticks: int, every: int = 5) -> dict[int, float]:
    """A 200 Hz (every 5 ticks) ramp 0.2 -> 0.5 m at 0.6 m/s from tick 50, then the last value repeated."""
    return {k: min(0.2 + 0.6 * max(k - 50, 0) * DT, 0.5) for k in range(0, ticks, every)}


def run_input(stream: StreamInput, messages: dict[int, list], ticks: int) -> tuple[np.ndarray, list[tuple[int, str]], list]:
    out, events, segments = [], [], []
    for k in range(ticks):
        for msg in messages.get(k, []):
            stream.offer(msg)
        setpoint, happened, segment = stream.step(k)
        out.append(np.stack(setpoint))
        events += [(k, e) for e in happened]
        if segment is not None:
            segments.append(segment)
    return np.array(out), events, segments


def test_forward_commands_at_200_hz_equal_the_offline_stream_fed_at_the_same_ticks():
    ticks = 2000
    commands = ramp_and_stop(ticks)
    stream = make_input(["x"])
    out, _, _ = run_input(stream, {k: [forward([c])] for k, c in commands.items()}, ticks)
    expected = run_offline(offline(1, [0.2]), {k: [c] for k, c in commands.items()}, ticks)
    np.testing.assert_allclose(out, expected, rtol=0, atol=EXACT)
    assert stream.accepted == len(commands) and stream.superseded == 0
    assert out[-1, 0, 0] == pytest.approx(0.5, abs=EXACT)  # held the last command: the taps sum to 1


def test_joint_trajectory_commands_name_their_joints_in_any_order():
    ticks = 1500
    commands = ramp_and_stop(ticks)
    stream = make_input(["x", "y"], kind="stream_joint_trajectory", start=[0.2, 0.7])
    messages = {k: [trajectory(["y", "x"], [0.9 - c, c])] for k, c in commands.items()}  # y first
    out, _, _ = run_input(stream, messages, ticks)
    expected = run_offline(offline(2, [0.2, 0.7]), {k: [c, 0.9 - c] for k, c in commands.items()}, ticks)
    np.testing.assert_allclose(out, expected, rtol=0, atol=EXACT)


def test_bad_commands_are_refused_by_kind_and_never_passed_on():
    ticks = 1200
    good = ramp_and_stop(ticks)
    stream = make_input(["x", "y"], kind="stream_joint_trajectory", start=[0.2, 0.2])
    bad = [trajectory(["x", "y"], [np.nan, 0.3]), trajectory(["x", "y"], [0.3]), trajectory(["x", "y"], [1.5, 0.3]),
           trajectory(["x", "z"], [0.3, 0.3]), trajectory(["x", "x"], [0.3, 0.3]), trajectory(["x", "y"], [0.3, 0.3], 2),
           trajectory(["x", "y", "z"], [0.3, 0.3, 0.3])]
    messages = {k: [trajectory(["x", "y"], [c, c])] for k, c in good.items()}
    for i, k in enumerate(range(60, 60 + 5 * len(bad), 5)):
        messages[k].append(bad[i])  # after a good command of the same tick: it must not replace it
    out, _, _ = run_input(stream, messages, ticks)
    assert stream.refused == {"malformed": 2, "not_finite": 1, "out_of_stroke": 1, "unknown_joints": 3}
    expected = run_offline(offline(2, [0.2, 0.2]), {k: [c, c] for k, c in good.items()}, ticks)
    np.testing.assert_allclose(out, expected, rtol=0, atol=EXACT)
    forward_stream = make_input(["x"])
    assert forward_stream.offer(forward([0.3, 0.4]))[0] == "malformed"
    assert forward_stream.offer(forward([float("inf")]))[0] == "not_finite"
    assert forward_stream.offer(forward([-0.1]))[0] == "out_of_stroke"
    assert forward_stream.pending is None


class _Huge:
    """A message field claiming 10^9 values that fails if any is read."""

    def __len__(self) -> int:
        return 10**9

    def __getitem__(self, index: int) -> float:
        raise AssertionError("a value of an oversized command was read")

    def __iter__(self):
        raise AssertionError("an oversized command was iterated")


def test_a_10_khz_flood_costs_one_command_per_tick_and_an_oversized_one_is_never_read():
    ticks = 1500
    stream = make_input(["x"])
    flood = {k: [forward([0.2 + 0.3 * (k * 10 + i) / (10 * ticks)]) for i in range(10)] for k in range(ticks)}
    out, _, _ = run_input(stream, flood, ticks)
    latest = {k: [msgs[-1].data[0]] for k, msgs in flood.items()}
    np.testing.assert_allclose(out, run_offline(offline(1, [0.2]), latest, ticks), rtol=0, atol=EXACT)
    assert stream.accepted == ticks and stream.superseded == 9 * ticks and stream.received == 10 * ticks

    class Message:
        data = _Huge()
        joint_names = _Huge()
        points = _Huge()

    assert stream.offer(Message())[0] == "malformed"
    assert make_input(["x"], kind="stream_joint_trajectory").offer(Message())[0] == "malformed"


def test_a_segment_runs_from_the_first_setpoint_off_rest_to_the_first_back_at_rest():
    ticks = 2500
    commands = ramp_and_stop(ticks)
    stream = make_input(["x"])
    out, events, segments = run_input(stream, {k: [forward([c])] for k, c in commands.items()}, ticks)
    starts = [k for k, e in events if e == STARTED]
    finishes = [k for k, e in events if e == FINISHED]
    assert len(starts) == len(finishes) == len(segments) == 1
    start, end = starts[0], segments[0].end_tick
    assert start == segments[0].start_tick and end < finishes[0] <= end + ZVD.size + 1  # known one FIR later
    assert np.all(out[:start] == out[0]) and not np.array_equal(out[start], out[0])  # leaves rest on its tick
    rest = out[end:]  # from the end on: p constant, v = a = 0 exactly
    assert np.all(rest[:, 0] == rest[0, 0]) and np.all(rest[:, 1:] == 0.0)
    assert not (np.all(out[end - 1, 1:] == 0.0) and out[end - 1, 0, 0] == rest[0, 0, 0])
    assert segments[0].targets[0] == pytest.approx(0.5, abs=EXACT)
    assert not stream.moving


def test_a_silent_stream_is_stale_and_resumes_with_the_next_command():
    stream = make_input(["x"], timeout_s=0.1)
    messages = {0: [forward([0.3])], 400: [forward([0.35])]}
    out, events, _ = run_input(stream, messages, 600)
    named = [(k, e) for k, e in events if e in (STALE, RESUMED)]
    assert named == [(0, RESUMED), (100, STALE), (400, RESUMED), (500, STALE)]  # 0.1 s = 100 ticks after the command of tick 0
    assert stream.values()["stream_stale"] is True and stream.stale


def test_a_withheld_setpoint_stops_the_output_within_the_limits_then_the_stream_starts_again_at_rest():
    stream = make_input(["x"])
    tight = Envelope.of(["x"], [0.0], [1.0], [0.3], [4.0])  # a last check tighter than the stream's tracker
    stream.safe.envelope = tight
    messages = {k: [forward([0.8])] for k in range(0, 30, 10)}
    messages[1500] = [forward([0.21])]
    out, _, _ = run_input(stream, messages, 2500)
    assert stream.safe.trips_total >= 1
    assert np.max(np.abs(out[:, 2, 0])) <= 4.0 * (1 + 1e-9)  # the stop is within the planner's limits
    assert np.max(np.abs(np.diff(out[:, 0, 0]))) <= 2.0 * DT * (1 + 1e-9)  # no jump anywhere
    assert np.max(out[:, 0, 0]) < 0.8 - 0.1  # stopped well short of the command it was withheld on
    assert out[-1, 0, 0] == pytest.approx(0.21, abs=1e-9) and not stream.source.halting  # a later command is taken


def test_a_law_with_negative_impulses_or_a_joint_trajectory_output_is_refused_for_a_stream_with_the_parameter_named():
    with pytest.raises(ValueError, match="law must have a positive filter while input is 'stream_forward_command'"):
        check_planner_settings(config(["x"], "um_zv", input="stream_forward_command"))
    check_planner_settings(config(["x"], "um_zv"))  # goals: unchanged
    with pytest.raises(ValueError, match="outputs must be flexaxis and/or forward_command while input is"):
        check_planner_settings(config(["x"], "zvd", input="stream_joint_trajectory",
                                      outputs=["flexaxis", "joint_trajectory"]))
    with pytest.raises(ValueError, match="law must have a positive filter"):
        make_input(["x"], law="um_zv")


def test_joints_shaped_to_their_own_modes_lag_a_two_joint_stream_alike():
    """Two joints tuned to 9.8 and 14 Hz, the same 200 Hz jog on both (2 m/s^2 to 0.3 m/s, cruise, brake: the
    tracker follows it without catching up): in the cruise both outputs are the commands' line delayed by one lag,
    the 9.8 Hz ZVD's mean delay (Singer and Seering's T_d·K/(1+K), written out) plus the hold's command period less
    a tick, within half a tick (the 14 Hz joint's taps wait a whole number of ticks)."""
    zeta, speed, accel = 0.0132, 0.3, 2.0
    joints = ["x", "y"]
    stream = StreamInput("stream_forward_command", joints,
                         build_streamer(config(joints, frequency_hz=[9.8, 14.0]), start=[0.2, 0.2]), [0.2, 0.2], 0.5)
    t_a = speed / accel

    def jog(t: float) -> float:  # 0.2 -> 0.5 m: accelerate, cruise, brake
        t_c = 0.3 / speed - t_a
        if t <= t_a:
            return 0.2 + 0.5 * accel * t * t
        if t <= t_a + t_c:
            return 0.2 + speed * (t - t_a / 2)
        return 0.5 - 0.5 * accel * max(2 * t_a + t_c - t, 0.0) ** 2

    commands = {k: jog((k - 50 + 5) * DT) for k in range(50, 1800, 5)}  # each command the jog's value 5 ms on
    out, _, _ = run_input(stream, {k: [forward([v, v])] for k, v in commands.items()}, 1800)
    k = np.exp(-zeta * np.pi / np.sqrt(1 - zeta**2))
    lag = k / (1 + k) / (9.8 * np.sqrt(1 - zeta**2)) + 5 * DT - DT
    t = np.arange(out.shape[0]) * DT
    line = 0.2 + speed * (t - lag - 50 * DT + 5 * DT - t_a / 2)  # the cruise line of the commands, ``lag`` later
    cruise = np.all((out[:, 0] > 0.28) & (out[:, 0] < 0.42), axis=1)
    assert cruise.sum() > 300
    for j in range(2):
        # a linear ramp through a unit-gain FIR: the ramp delayed by the FIR's mean delay; half a tick at 0.3 m/s
        np.testing.assert_allclose(out[cruise, 0, j], line[cruise], rtol=0, atol=speed * 0.5 * DT + 1e-9)
