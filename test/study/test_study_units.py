"""The study's building blocks: the exact residual against scipy, validation, progress, the table format."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest
from study_reference import simulate_move

from flexaxis_planner.laws import plan
from flexaxis_planner.machine import Limits, Mode
from flexaxis_sim.study.claims import Claim
from flexaxis_sim.study.closed_forms import law_residual_amplitude
from flexaxis_sim.study.design_sweep import design_spec
from flexaxis_sim.study.figure_data import Series
from flexaxis_sim.study.progress import Progress
from flexaxis_sim.study.references import LawSpec, smooth_reference
from flexaxis_sim.study.report import claims_markdown, json_ready, parse_claims_table
from flexaxis_sim.study.scenario import Scenario, StudyGrid, paper_scenario

SC = paper_scenario()


@pytest.mark.parametrize("kfv", [1.0, 0.0, 0.5])
@pytest.mark.parametrize("spec", [LawSpec("bangbang"), LawSpec("jerk", None, {"jerk_time_s": 0.07}),
                                  LawSpec("zv", 11.0), LawSpec("zvd", 8.5), LawSpec("ei", 9.8)],
                         ids=lambda s: s.name)
def test_exact_residual_matches_a_scipy_simulation(spec, kfv):
    scenario = SC.with_kfv(kfv)
    ref = spec.reference(scenario)
    simulated, _ = simulate_move(ref.position, ref.duration_s, SC.dt, SC.frequency_hz, SC.damping_ratio, SC.kv, kfv)
    exact = float(law_residual_amplitude(spec.base_profile(scenario), spec.filter(scenario), SC.frequency_hz,
                                         SC.damping_ratio, SC.kv, kfv))
    # Each setpoint held for dt carries the mode at |(1 − e^{−pΔt})/(pΔt)| of the continuous law (1 + 2.5e-4
    # here: half a period's delay on a damped mode, and sinc(ωΔt/2)). Beyond that: the knots between two 1 ms
    # samples, at most ω·|Δa|·Δt³/12 ≈ 2e-8 m each, deterministic (2.4e-6 of the residual at most in these
    # cases), and the reference's round-off, 1e-13 of the move (study_reference). Hence 1e-5 relative.
    p = SC.frequency_hz * 2 * math.pi * complex(-SC.damping_ratio, math.sqrt(1 - SC.damping_ratio**2))
    hold = abs((1 - np.exp(-p * SC.dt)) / (p * SC.dt))
    assert simulated == pytest.approx(exact * hold, rel=1e-5)


def test_base_reference_is_the_law_without_its_filter():
    spec = LawSpec("jerk", None, {"jerk_time_s": 0.09})
    base = spec.base_reference(SC)
    law = spec.reference(SC)
    assert base.duration_s == pytest.approx(law.metadata["base_duration_s"], abs=1e-12)
    assert base.duration_s + 0.09 == pytest.approx(law.duration_s, abs=1e-12)
    assert base.position[-1] == law.position[-1] == SC.distance_m
    assert np.max(np.abs(base.acceleration)) == pytest.approx(SC.max_acceleration, rel=1e-9)


def test_smooth_reference_lasts_the_requested_duration():
    ref = smooth_reference(SC, "minjerk", 0.3)
    assert ref.duration_s == pytest.approx(0.3, rel=1e-9)
    tr = plan("minjerk", 0.0, SC.distance_m, Limits(100.0, float(np.max(np.abs(ref.acceleration))) * 1.0001),
              None, SC.dt)
    assert tr.duration_s == pytest.approx(0.3, rel=1e-3)


@pytest.mark.parametrize("field, value, words", [
    ("damping_ratio", 1.2, "damping_ratio must be in [0, 1)"),
    ("frequency_hz", 0.0, "frequency_hz must be finite and > 0"),
    ("kv", -1.0, "kv must be finite and > 0"),
    ("kfv", -0.5, "kfv must be finite and >= 0"),
    ("distance_m", math.nan, "distance_m must be finite"),
    ("max_acceleration", math.inf, "max_acceleration must be finite and > 0"),
    ("dt", 0.01, "dt must be at most"),
])
def test_scenario_refuses_bad_values(field, value, words):
    with pytest.raises(ValueError, match=words.replace("[", r"\[").replace("(", r"\(").replace(")", r"\)")):
        Scenario(**{field: value})


def test_bad_sweep_inputs_are_refused():
    with pytest.raises(ValueError, match="a must be finite and > 0"):
        design_spec("zv", 0.0, SC)
    with pytest.raises(ValueError, match="law must be 'jerk' or a positive shaper"):
        design_spec("um_zv", 1.0, SC)
    with pytest.raises(ValueError, match="law must be one of"):
        smooth_reference(SC, "trapezoid", 0.5)
    with pytest.raises(ValueError, match="kind must be one of"):
        Series("x", "bars", [1.0], [1.0])
    with pytest.raises(ValueError, match="verdict must be one of"):
        Claim("k", "s", "c", "p", "o", "maybe", "w")


def test_grids_hold_the_key_points():
    for grid in (StudyGrid(), StudyGrid.quick()):
        a = grid.a_values()
        for key in (1.0, 2.0, 0.5, 1.0 / 3.0):
            assert np.min(np.abs(a - key)) < 1e-12
        offsets = grid.band_offsets()
        for x in grid.band_half_widths:
            assert np.min(np.abs(offsets - x)) < 1e-12 and np.min(np.abs(offsets + x)) < 1e-12
        assert np.min(np.abs(grid.tau_values() - 1.0)) < 1e-12


def test_progress_on_a_log_writes_one_line_per_stage():
    stream = io.StringIO()
    progress = Progress(stream)
    with progress.stage("sweep", 3) as stage:
        stage.advance(2)
        stage.expect(2)
        stage.advance(3)
    assert stream.getvalue().count("\n") == 1 and "sweep 5/5 done in" in stream.getvalue()
    assert "\r" not in stream.getvalue()


def test_progress_on_a_terminal_rewrites_its_counter():
    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    stream = Terminal()
    with Progress(stream).stage("sweep", 4) as stage:
        for _ in range(4):
            stage.advance()
    text = stream.getvalue()
    assert text.count("\rstudy: sweep") >= 5 and text.endswith("\n") and "4/4 done" in text
    quiet = io.StringIO()
    with Progress(quiet, enabled=False).stage("sweep", 1) as stage:
        stage.advance()
    assert quiet.getvalue() == ""


def test_claims_table_round_trip_keeps_pipes():
    claim = Claim("abs_value", "§1", "The |sinc| claim.", "paper |x|", "ours: |F(p)|/F(0) = 1.4 %", "partly",
                  "because |a| < |b|")
    text = claims_markdown([claim], SC.as_dict(), quick=True)
    (row,) = parse_claims_table(text)
    assert row["id"] == "abs_value"
    assert row["verdict"] == "partly"
    assert row["our figure (with normalisation)"] == "ours: |F(p)|/F(0) = 1.4 %"
    assert row["why"] == "because |a| < |b|"


def test_json_ready_drops_non_finite_numbers():
    out = json_ready({"a": [1.0, math.inf, np.float64("nan")], "b": np.arange(2), "c": (np.bool_(True), 3)})
    assert out == {"a": [1.0, None, None], "b": [0, 1], "c": [True, 3]}


def test_design_spec_tunes_the_jerk_law_to_a_times_f():
    spec = design_spec("jerk", 2.0, SC)
    assert spec.filter(SC).duration_s == pytest.approx(1.0 / (2.0 * SC.frequency_hz))
    ref = spec.reference(SC)
    tr = plan("jerk", 0.0, SC.distance_m, SC.limits, Mode(SC.frequency_hz, SC.damping_ratio), SC.dt,
              jerk_multiple=1)
    assert ref.duration_s < tr.duration_s  # a shorter box, a shorter move
