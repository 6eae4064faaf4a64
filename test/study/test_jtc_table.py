"""The JTC residual table: JTC at a high rate reproduces the servo stream; at a low rate its
interpolation adds residual to the shapers, which the stream does not have."""

from __future__ import annotations

import numpy as np
import pytest

from flexaxis_planner.laws import build_motion
from flexaxis_sim.study.interpolation import format_jtc_table, jtc_reference, jtc_residual_table
from flexaxis_sim.study.scenario import Scenario


@pytest.fixture(scope="module")
def table():
    return jtc_residual_table(Scenario(), laws=("bangbang", "zv", "zvd", "sine"), rates_hz=(50.0, 100.0, 500.0))


def test_a_fast_trajectory_rate_is_the_stream(table):
    for law, row in table["laws"].items():
        assert row["jtc_residual_m"]["500"] == pytest.approx(row["stream_residual_m"], abs=2e-7), law
        assert row["jtc_deviation_m"]["500"] < 5e-7, law


def test_slow_rates_cost_the_shapers_their_cancellation(table):
    for law in ("zv", "zvd"):
        row = table["laws"][law]
        assert row["stream_residual_m"] < 1e-7
        residual = row["jtc_residual_m"]
        assert residual["50"] > 5e-6 > residual["100"] > residual["500"]


def test_deviation_shrinks_with_the_rate(table):
    for law, row in table["laws"].items():
        deviation = row["jtc_deviation_m"]
        assert deviation["50"] >= deviation["100"] >= deviation["500"], law


def test_jtc_reference_meets_the_law_at_its_points():
    scenario = Scenario()
    motion = build_motion("zvd", np.array([0.0]), np.array([0.9]), [scenario.limits], [scenario.mode], {})
    stream = motion.sample(scenario.dt, scalar=True)
    jtc = jtc_reference(motion, stream, 100.0)
    on_points = np.arange(0, stream.t.size, 10)  # every 10 ms a point falls on a servo instant
    on_points = on_points[stream.t[on_points] < motion.duration_s]
    np.testing.assert_allclose(jtc.position[on_points], stream.position[on_points], atol=1e-12)
    assert jtc.position[-1] == pytest.approx(0.9, abs=1e-12)


def test_format(table):
    text = format_jtc_table(table)
    assert text.splitlines()[0].startswith("| law | T_f (s) | servo stream | JTC 50 Hz")
    assert len(text.splitlines()) == 2 + 4
