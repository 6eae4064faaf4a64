"""A preempted profile is compacted (issue 16, item 7): preempting every 100 ms keeps the base's
knot count bounded whatever the history, and the stream is the one the full history gives."""

from __future__ import annotations

import numpy as np
import pytest

from flexaxis_planner import streamer as streamer_module
from flexaxis_planner.machine import Limits, Mode
from flexaxis_planner.streamer import SetpointStreamer

DT = 1e-3
MODE = Mode(9.8, 0.0132)
TARGETS = (0.8, 0.2, 0.65, 0.35, 0.9, 0.1)


def soak(law: str, preemptions: int, jerk: float | None) -> tuple[np.ndarray, list[str], list[int]]:
    """Preempt every 100 ms, alternating targets; the outputs, strategies and knot counts."""
    s = SetpointStreamer(law, 0.5, Limits(2.0, 4.0, jerk), MODE, DT)
    out, strategies, knots = [], [], []
    for k in range(preemptions):
        info = s.set_goal([TARGETS[k % len(TARGETS)]])
        strategies.append(info.strategy)
        if s._motion is not None and s._motion.bases is not None:
            knots.append(sum(b.times.size for b in s._motion.bases))
        for _ in range(100):
            out.append(s.step()[0][0])
    while s.is_moving:
        out.append(s.step()[0][0])
    return np.array(out), strategies, knots


@pytest.mark.parametrize("law, jerk", [("zv", None), ("zvd", None), ("bangbang", None), ("jerk", None),
                                       ("zv", 100.0), ("ei", 100.0)])
def test_compacted_history_gives_the_same_stream(law, jerk, monkeypatch):
    compacted, strategies, knots = soak(law, 30, jerk)
    monkeypatch.setattr(streamer_module, "COMPACT_HISTORY", False)
    full, full_strategies, full_knots = soak(law, 30, jerk)
    assert strategies == full_strategies
    assert compacted.shape == full.shape
    np.testing.assert_allclose(compacted, full, rtol=0, atol=1e-9)
    assert max(knots) <= max(full_knots)


@pytest.mark.parametrize("law", ["zv", "zvd", "bangbang"])
def test_knot_count_stays_bounded_whatever_the_history(law):
    _, _, knots = soak(law, 300, None)
    # before: 5 -> ~2000 knots over 250 preemptions (issue 16); after: what one filter length holds
    assert max(knots[100:]) <= max(knots[:20]) + 20
