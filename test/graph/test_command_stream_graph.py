"""A command stream through the planner node (input ``stream_forward_command``), in a real graph.

The test publishes a ramp-and-stop stream of positions at 200 Hz (a teleop or servo loop), with a NaN and a
wrong-length command among them, and checks what the monitor recorded and reported:

- what can be compared exactly: the setpoints at rest before the stream equal the start, after it the last
  command (the taps sum to 1); the recorded p, v and a are one tracked stream through one FIR (v the backward
  difference of p, a that of v: the tracker integrates exactly and the FIR is linear), and v and a stay within the
  limits. The setpoints are not compared sample for sample with the offline CommandStream here: the stream comes
  on the wall clock and the tick each command was taken at is not observable (the tracker runs at a_max while it
  catches up a command that came a tick early or late, so several arrival ticks give the same output for many
  ticks); that comparison, to 1e-12 m, is test/planner/test_stream_input.py's, fed the node's messages tick by tick.
- the output lags the commands by the ZVD's mean delay plus the hold's one command period (less the tick the
  hold gains by taking a command at the next tick), the commands' ticks from their publish times, anchored on the
  first command's (the first setpoint off rest is the tick that took it). Judged only when no command was
  superseded: on a loaded machine the planner's late ticks go out in a burst that takes one command for several,
  and the stream it shapes is then not the one published (the exact lag with regular arrivals is
  test/planner/test_stream_input.py's and the README's figure);
- the two bad commands are refused, counted by kind in the heartbeat and never passed on;
- the stream segment is reported as a move, with a residual after the stream stopped of at most 2 % of what the
  unshaped stream (the same commands as published, one every 5 ms, held and tracked, no filter) leaves offline
  on the graph's plant. Not the commands at the ticks that took them: unshaped, a held 200 Hz stream rings by
  where each step falls (offline, ±1 tick of jitter gives 0.008 to 0.27 mm), so that reference would be as
  random as the transport. Lockstep pacing does not apply to a stream: it paces moves on the encoder, a stream's commands
  come when they come.
"""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
from std_msgs.msg import Float64MultiArray

from flexaxis_msgs_py import topics
from flexaxis_msgs_py.cdr import decode_setpoint
from flexaxis_msgs_py.moves import MoveStart, move_start_from_report
from flexaxis_planner.command_stream import CommandStream
from flexaxis_planner.envelope import Envelope
from flexaxis_planner.filters.shapers import make_shaper
from flexaxis_planner.filters.stream import filter_taps
from flexaxis_sim.graph.demo_paths import (STREAM_ACCELERATION, STREAM_END_M, STREAM_SPEED, STREAM_START_M,
                                           stream_commands)
from flexaxis_sim.measure.move_tracker import measure_move
from flexaxis_sim.plant import TwoMassAxis

pytestmark = pytest.mark.graph

DT = 1e-3
PERIOD_S = 0.005  # 200 Hz
START, END, SPEED, ACCELERATION = STREAM_START_M, STREAM_END_M, STREAM_SPEED, STREAM_ACCELERATION
"""m, m, m/s, m/s^2: 0.15 s of acceleration, 1.5 mode periods; the last command repeated for 0.3 s, then silence"""
FREQUENCY_HZ, DAMPING = 9.8, 0.0132
SHAPER = make_shaper("zvd", FREQUENCY_HZ, DAMPING)
ZVD = filter_taps(SHAPER, DT)
IDENTITY = np.array([1.0])
EXACT = 1e-12  # a rest value is Σ taps · c: the taps sum to 1 within a few ulps
TOPIC = "flexaxis/command_stream"


def commands() -> list[float]:
    """A trapezoidal-velocity ramp START -> END sampled at 200 Hz (a teleop's move: accelerate, cruise, brake),
    then END repeated: the demo's jog (``demo_paths.stream_commands``). Its acceleration is half the planner's, so
    the tracker follows each command without being held at a_max for long: the tick a command was taken at shows in
    the output of that tick."""
    return stream_commands()


def offline(taps: np.ndarray) -> CommandStream:
    env = Envelope.of(["x"], [0.0], [1.0], [2.0], [4.0])
    return CommandStream(env, DT, [taps], [START])


def replay(taps: np.ndarray, values: list[float], taken: list[tuple[int, int]], first: int, ticks: int) -> np.ndarray:
    """(ticks, 3) p, v, a of the offline stream fed ``values`` at the ``taken`` ticks, from tick ``first``."""
    stream, at = offline(taps), dict((k, i) for i, k in taken)
    out = []
    for k in range(first, first + ticks):
        if k in at:
            stream.command([values[at[k]]])
        out.append(stream.step()[:, 0])
    return np.array(out)


def publish_stream(node, values: list[float], sent: list[float]) -> threading.Thread:
    """A publisher thread: ``values`` at 200 Hz on the wall clock, a NaN and a wrong-length command amid the ramp
    (each 2 ms after a good one: refused on arrival, they replace nothing)."""
    pub = node.create_publisher(Float64MultiArray, TOPIC, 10)

    def run() -> None:
        t0 = time.monotonic()
        for n, value in enumerate(values):
            time.sleep(max(0.0, t0 + n * PERIOD_S - time.monotonic()))  # pacing a publisher, not waiting on a state
            pub.publish(Float64MultiArray(data=[value]))
            sent.append(time.monotonic())
            if n in (30, 40):
                time.sleep(0.002)
                pub.publish(Float64MultiArray(data=[float("nan")] if n == 30 else [value, value]))

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread


def test_a_command_stream_is_shaped_through_the_graph_as_offline(flexaxis_graph):
    graph = flexaxis_graph({
        "planner": {"law": "zvd", "input": "stream_forward_command", "stream_topic": TOPIC,
                    "initial_position": [START], "stream_timeout_s": 0.2},
        "axis": {"initial_position": [START], "publish_load": False},
        "monitor": {"measure": "encoder", "settle_s": 1.5},
    })
    client = graph.client
    values = commands()
    # the planner subscribes: its input_changed status came before the fixture's readiness wait ended
    assert client.spin_until(lambda: client.node.count_subscribers(TOPIC) >= 1, 10.0)
    sent: list[float] = []
    publisher = publish_stream(client.node, values, sent)

    def segments() -> list[MoveStart]:
        return [m for m in (move_start_from_report(r) for r in client.statuses
                            if r.values.get("event") == "move_started") if m is not None]

    def counted() -> dict | None:
        """The first heartbeat after the stream_stale event that follows the last command."""
        events = [r.values.get("event") for r in client.statuses]
        stale = [i for i, e in enumerate(events) if e == "stream_stale"]
        # past the stream's end (a best-effort reader may lose a few of its messages)
        if not stale or int(client.statuses[stale[-1]].values.get("stream_received", 0)) < 0.9 * len(values):
            return None
        after = [r.values for r in client.statuses[stale[-1]:] if r.values.get("event") == "heartbeat"]
        return after[0] if after else None

    heartbeat = client.spin_until(counted, 20.0, extend=client.late_s)
    assert heartbeat is not None, "no heartbeat named the stream stale after it stopped"
    publisher.join(timeout=10.0)
    # the segment is announced once the output has rested for a filter length: it may follow the stale event
    found = client.spin_until(segments, 10.0, extend=client.late_s)
    assert found, "the stream segment was not announced as a move"
    move = found[-1]  # a stream delivered with gaps (a loaded machine) may rest between two segments
    print(f"{len(found)} segment(s); the last {move.duration_s:.3f} s")
    assert int(heartbeat["stream_refused_not_finite"]) == 1 and int(heartbeat["stream_refused_malformed"]) == 1
    (report,) = graph.wait_report(move)

    setpoints = sorted((decode_setpoint(m.data) for m in graph.recording([f"/{topics.SETPOINT}"])),
                       key=lambda s: s.stamp_ns)
    assert setpoints, "the monitor recorded no setpoint"
    stamps = np.array([s.stamp_ns for s in setpoints])
    period_ns = round(DT * 1e9)
    ticks = (stamps - stamps[0]) // period_ns
    recorded = {int(k): float(s.position[0]) for k, s in zip(ticks, setpoints)}
    start_tick = int((found[0].start_ns - stamps[0]) // period_ns)  # the tick that took the first command
    last = int(ticks[-1])

    # 1. exactly: rest before and after, one tracked stream through one FIR, within the limits
    on_record = np.array(sorted(recorded))
    # realtime pacing: the monitor records best effort; the checks below take consecutive pairs only
    assert len(on_record) >= 0.9 * (on_record[-1] - on_record[0] + 1), "setpoints lost on the way to the monitor"
    p = np.array([s.position[0] for s in setpoints])
    v = np.array([s.velocity[0] for s in setpoints])
    a = np.array([s.acceleration[0] for s in setpoints])
    assert p[-1] == pytest.approx(END, abs=EXACT) and np.all(np.abs(p[ticks < start_tick] - START) <= EXACT)
    next_ = np.diff(ticks) == 1  # consecutive setpoints as recorded
    # the tracker puts x on its command at rest when within SNAP_M = 1e-12 m at <= 1e-9 m/s: Δp/dt and Δv/dt
    # then differ from v and a by up to 1e-9 m/s and 1e-6 m/s^2 (round-off elsewhere: 1e-16 m over 1e-3 s)
    np.testing.assert_allclose((np.diff(p) / DT)[next_], v[1:][next_], rtol=0, atol=1e-8)
    np.testing.assert_allclose((np.diff(v) / DT)[next_], a[1:][next_], rtol=0, atol=1e-5)
    assert np.max(np.abs(v)) <= 2.0 * (1 + 1e-12) and np.max(np.abs(a)) <= 4.0 * (1 + 1e-12)

    # 2. the lag: lines through the cruise of the commands (at their ticks) and of the output
    taken = [(n, start_tick + int(np.ceil((t - sent[0]) / DT - 1e-9))) for n, t in enumerate(sent)]
    cruise = (START + SPEED**2 / (2 * ACCELERATION) + 0.01, END - SPEED**2 / (2 * ACCELERATION) - 0.01)
    ramp_taken = [(i, k) for i, k in taken if cruise[0] < values[i] < cruise[1]]
    arrivals = np.array([k for _, k in ramp_taken], dtype=float) * DT
    slope_c, icpt_c = np.polyfit(arrivals, [values[i] for i, _ in ramp_taken], 1)
    delay_s = float(np.sum(SHAPER.amplitudes * SHAPER.times))  # the filter's mean delay
    window = [k for k in on_record if arrivals[0] + 2 * delay_s + 0.02 <= k * DT <= arrivals[-1]]  # FIR in the cruise
    slope_p, icpt_p = np.polyfit(np.array(window) * DT, [recorded[k] for k in window], 1)
    lag_s = (icpt_c - icpt_p) / slope_c  # the time the output's line is behind the commands'
    hold_s = PERIOD_S - DT  # one command period, less the tick it is taken at
    print(f"lag {lag_s * 1e3:.3f} ms: ZVD mean delay {delay_s * 1e3:.3f} ms + hold {hold_s * 1e3:.3f} ms; "
          f"slopes {slope_c:.4f} / {slope_p:.4f} m/s")
    superseded = int(heartbeat["stream_superseded"])
    if superseded == 0:  # every command had a tick of its own: the planner's ticks kept up with the wall clock
        assert slope_p == pytest.approx(slope_c, rel=1e-2)  # a line through jittered arrivals: ~1 tick in 0.5 s
        # the commands' ticks are estimated from their publish times: whole ticks and the DDS latency (< 1 ms
        # here), and the first command's tick, the anchor, is up to one tick after its publish
        assert lag_s == pytest.approx(delay_s + hold_s, abs=1.5 * DT)
    else:  # late ticks went out in a burst, its commands coalesced: the stream the tracker saw is not the one sent
        print(f"lag not judged: {superseded} command(s) superseded by late ticks (a loaded machine)")

    # 3. the report: the residual after the stream stopped, against the unshaped stream's offline
    assert int(report.number("move_id")) == move.move_id
    published = [(n, start_tick + round(n * PERIOD_S / DT)) for n in range(len(values))]
    raw = replay(IDENTITY, values, published, 0, last + 1)
    moving = np.nonzero(np.any(raw[:, 1:] != 0.0, axis=1) | (raw[:, 0] != raw[-1, 0]))[0]
    raw_start, raw_end = int(moving[0]), int(moving[-1]) + 1
    t = np.arange(raw.shape[0] - raw_start) * DT
    reference = type("Ref", (), {"position": raw[raw_start:, 0], "velocity": raw[raw_start:, 1],
                                 "acceleration": raw[raw_start:, 2]})
    motor = TwoMassAxis().simulate(reference, DT, output="motor")
    unshaped_move = MoveStart(0, "none", 0, (raw_end - raw_start) * DT, ("x",), np.array([END]),
                              frequency_hz=FREQUENCY_HZ, damping_ratio=DAMPING)
    unshaped = measure_move(t, reference.position, motor, unshaped_move, 0, 2e-4, kv=14.0)["residual_vibration_m"]
    residual = report.number("residual_vibration_m")
    print(f"residual {residual * 1e3:.5f} mm shaped (graph), {unshaped * 1e3:.5f} mm unshaped (offline)")
    # unshaped, the published stream rings 0.040 mm: its 2 % is 8 times the residual fit's floor on a shaped move
    # (about 1e-4 mm)
    assert unshaped > 2e-5
    assert residual <= 0.02 * unshaped, report.message
