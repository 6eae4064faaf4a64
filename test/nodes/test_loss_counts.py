"""Loss counts are samples expected and not arrived (issue 16, item 9): over a soak of
preempted moves with a known set of samples dropped, the reports' losses add up to the
stream counter's (StreamCheck, the numbers the monitor writes into the bag)."""

from __future__ import annotations

import random

import numpy as np

from flexaxis_msgs_py.convert import EncoderSample, Setpoint
from flexaxis_msgs_py.moves import MoveStart
from flexaxis_sim.measure.move_tracker import MoveTracker
from flexaxis_sim.measure.stream_check import StreamCheck

PERIOD_NS = 1_000_000


def test_preempting_soak_losses_match_the_stream_counters():
    rng = random.Random(16)
    tracker = MoveTracker(PERIOD_NS, settle_s=1.5)
    checks = {"setpoints": StreamCheck(PERIOD_NS), "encoder": StreamCheck(PERIOD_NS)}
    # 60 moves of T_f 0.5 s, each preempted 100..400 ms after its start (window 2 s): the soak shape.
    starts, stamp = [], 1_000
    for _ in range(60):
        starts.append(stamp)
        stamp += rng.randint(100, 400)
    last = stamp + 2_500
    # The tick just before a preemption is not dropped: at the move_started event it may not be sent yet,
    # so a preempted window expects samples only up to the last that arrived (see MoveTracker._close).
    candidates = sorted(set(range(1, last)) - {s - 1 for s in starts})
    dropped = {"setpoints": set(rng.sample(candidates, 90)), "encoder": set(rng.sample(candidates, 70))}
    results, next_move = [], 0
    for k in range(last):
        if next_move < len(starts) and starts[next_move] == k:
            move = MoveStart(next_move, "zv", k * PERIOD_NS, 0.5, ("x",), np.array([0.5]))
            results += tracker.start(move)
            next_move += 1
        s = k * PERIOD_NS
        if k not in dropped["setpoints"]:
            checks["setpoints"].observe(s)
            results += tracker.add_setpoint(Setpoint(s, ("x",), np.zeros(1), np.zeros(1), np.zeros(1)))
        if k not in dropped["encoder"]:
            checks["encoder"].observe(s)
            results += tracker.add_encoder(EncoderSample(s, ("x",), np.zeros(1)))
    results += tracker.finish()
    assert len(results) == 60 and sum(r.values["preempted"] for r in results) == 59
    end = starts[-1] + 2_000  # the last move's window: T_f + settle_s
    in_moves = {what: sum(1 for k in dropped[what] if starts[0] <= k <= end) for what in dropped}
    for what, check in checks.items():
        reported = sum(r.values[f"lost_{what}"] for r in results)
        # Every sample dropped from the first move on lies in exactly one window; before: ~10^5 claimed.
        assert reported == in_moves[what]
        assert check.lost == len(dropped[what])
