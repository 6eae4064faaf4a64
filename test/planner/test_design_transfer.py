"""Shaper designs made in another process and taken here (the planner's parameter designs off its interpreter)."""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from flexaxis_planner.filters import shapers
from flexaxis_planner.ros.planner_params import PLANNER_PARAMS, build_streamer, designs_for

DEFAULTS = {p.name: p.default for p in PLANNER_PARAMS}


def test_an_si_design_from_another_process_is_the_design_made_here_and_is_not_made_again(monkeypatch):
    config = {**DEFAULTS, "law": "si", "insensitivity": 0.23, "frequency_hz": 11.3}
    with ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn")) as pool:
        designs = pool.submit(designs_for, config, None).result()
    si = [d for d in designs if d[0][0] == "si"]
    assert len(si) == 1
    (name, frequency_hz, damping_ratio, key), amplitudes, times, _ = si[0]
    local = shapers._design(name, frequency_hz, damping_ratio, **dict(key))  # designed here, independently
    np.testing.assert_array_equal(amplitudes, local.amplitudes)
    np.testing.assert_array_equal(times, local.times)
    shapers.import_designs(designs)
    made = []
    monkeypatch.setattr(shapers, "_design", lambda *a, **k: made.append(a))
    streamer = build_streamer(config)
    assert made == []  # everything the streamer needs was taken, nothing designed
    assert streamer.law == "si"
