"""Identification that says what it saw: close modes kept apart, unseparated ones as one band, aliases
flagged, a weak residual "below the noise" with its SNR, every mode in the planner file.

The signals are built here with numpy alone (no plant, no planner): quintic rest-to-rest moves back
and forth, each followed by a sum of damped cosines and white noise, written as a foreign bag with
rosbags' writer at the rate asked.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from foreign_bags import Recorded, write_bag

from flexaxis_msgs_py.mode_description import joint_modes_from_parameters
from flexaxis_planner.cli import main
from flexaxis_sim.identify.modes import MoveModes, combine_moves, identify_window
from flexaxis_sim.identify.moves import MoveWindow
from flexaxis_sim.identify.run import IdentifyOptions, identify_recording


def ringing_moves(modes, *, rate_hz: float = 1000.0, moves: int = 4, distance: float = 0.3, move_s: float = 0.4,
                  rest_s: float = 2.0, noise_m: float = 0.0, seed: int = 5) -> Recorded:
    """Moves 0 <-> ``distance``; after each, sum of a e^{-zeta w tau} cos(w_d tau + phase) over ``modes``
    ((frequency_hz, damping_ratio, amplitude_m, phase_rad) each), plus white noise of rms ``noise_m``."""
    dt = 1.0 / rate_hz
    rng = np.random.default_rng(seed)
    pieces = [np.zeros(int(0.5 * rate_hz))]
    x = 0.0
    for k in range(moves):
        target = distance if k % 2 == 0 else 0.0
        s = np.arange(int(move_s * rate_hz)) * dt / move_s
        pieces.append(x + (target - x) * (10 * s**3 - 15 * s**4 + 6 * s**5))
        tau = np.arange(int(rest_s * rate_hz)) * dt
        ring = np.zeros_like(tau)
        for f, z, a, phase in modes:
            w = 2 * math.pi * f
            ring += (1 if target > x else -1) * a * np.exp(-z * w * tau) * np.cos(w * math.sqrt(1 - z * z) * tau + phase)
        pieces.append(target + ring)
        x = target
    position = np.concatenate(pieces)
    position = position + noise_m * rng.standard_normal(position.size)
    return Recorded(np.arange(position.size) * dt, {"x": position})


def bag_of(tmp_path: Path, recorded: Recorded, rate_hz: float = 1000.0) -> Path:
    return write_bag(tmp_path / "machine.mcap", recorded, period_ns=int(round(1e9 / rate_hz)))


def test_close_modes_come_out_as_two_and_the_planner_file_carries_both(tmp_path: Path, capsys) -> None:
    """9.8 Hz / 0.01 and 11.0 Hz / 0.02 at half the amplitude, 12 % apart: each move's estimates hold both,
    so both are modes of the joint (before: pooled into 9.8 Hz, the 11 Hz one dropped without a note)."""
    bag = bag_of(tmp_path, ringing_moves([(9.8, 0.01, 50e-6, 0.0), (11.0, 0.02, 25e-6, 1.0)], noise_m=1e-6))
    modes = identify_recording(bag, IdentifyOptions()).joints["x"].modes
    assert len(modes) == 2
    assert sorted(m.frequency_hz for m in modes) == pytest.approx([9.8, 11.0], rel=0.005)
    assert not any(m.unseparated or m.possible_alias for m in modes)

    out = tmp_path / "out"
    assert main(["recommend", str(bag), "--out", str(out), "--no-figures"]) == 0
    capsys.readouterr()
    planner = yaml.safe_load((out / "planner_x.yaml").read_text())["planner"]["ros__parameters"]
    assert planner["modes.x.frequency_hz"] == pytest.approx([9.8, 11.0], rel=0.005)
    # The planner's own parser takes the file's modes: two filters, cascaded.
    (parsed,) = joint_modes_from_parameters(["x"], planner)
    assert [f for f, _ in parsed.modes] == pytest.approx([9.8, 11.0], rel=0.005)
    data = json.loads((out / "identify.json").read_text())
    assert len(data["joints"]["x"]["modes"]) == 2
    assert [m["frequency_hz"] for m in data["recommendations"]["x"]["modes"]] == pytest.approx([9.8, 11.0], rel=0.005)


def test_a_mode_above_nyquist_is_flagged_as_a_possible_alias(tmp_path: Path, capsys) -> None:
    """120 Hz sampled at 200 Hz shows at 80 Hz (200 - 120): flagged, in the table and identify.json."""
    rate = 200.0
    bag = bag_of(tmp_path, ringing_moves([(120.0, 0.01, 50e-6, 0.0)], rate_hz=rate, noise_m=0.5e-6), rate)
    (mode,) = identify_recording(bag, IdentifyOptions()).joints["x"].modes
    assert mode.frequency_hz == pytest.approx(rate - 120.0, rel=0.01)  # what the samples hold
    assert mode.possible_alias and "possible alias" in mode.note and "Nyquist" in mode.note
    out = tmp_path / "out"
    assert main(["identify", str(bag), "--out", str(out), "--no-figures"]) == 0
    assert "possible alias" in capsys.readouterr().out
    saved = json.loads((out / "identify.json").read_text())["joints"]["x"]["modes"][0]
    assert saved["possible_alias"] is True


def test_a_weak_residual_is_below_the_noise_with_its_snr_not_too_short(tmp_path: Path) -> None:
    """15 um of residual under 20 um of white noise, in 2 s records (20 periods of 9.8 Hz: long enough).

    The SNR expected from the signal itself: the ringing's rms over each move's free window (computed
    here from the noiseless ringing) over the noise's 20 um, ~0.29. The estimate differences two variances
    of ~1900 noisy samples: each within ~sqrt(2/1900) = 3 % of sigma^2, so the signal's 0.085 sigma^2 within
    ~0.05 sigma^2 and one move's SNR within ~0.08; the median of four within 0.1."""
    recorded = ringing_moves([(9.8, 0.013, 15e-6, 0.0)], noise_m=20e-6)
    result = identify_recording(bag_of(tmp_path, recorded), IdentifyOptions()).joints["x"]
    assert not result.modes
    assert "below the noise" in result.note and "long enough" not in result.note
    reported, expected = [], []
    for k, move in enumerate(result.moves):
        assert move.note.startswith("below the noise: SNR"), move.note
        reported.append(float(move.note.split("SNR ")[1].split(" ")[0]))
        tau = move.t - (0.5 + 0.4 + 2.4 * k)  # from the end of move k (0.5 s of rest, then 0.4 s moves, 2 s rests)
        ringing = 15e-6 * np.exp(-0.013 * 2 * math.pi * 9.8 * tau) * np.cos(2 * math.pi * 9.8 * tau)
        expected.append(float(np.std(ringing)) / 20e-6)
    assert float(np.median(reported)) == pytest.approx(float(np.median(expected)), abs=0.1)


def test_two_modes_under_noise_within_two_percent_and_thirty_percent(tmp_path: Path) -> None:
    """9.8 Hz / 0.013 and 23 Hz / 0.02 (30 % of the first's amplitude) under 5 um of noise."""
    bag = bag_of(tmp_path, ringing_moves([(9.8, 0.013, 100e-6, 0.0), (23.0, 0.02, 30e-6, 0.5)], noise_m=5e-6))
    modes = sorted(identify_recording(bag, IdentifyOptions()).joints["x"].modes, key=lambda m: m.frequency_hz)
    assert len(modes) == 2
    for mode, (f, z) in zip(modes, [(9.8, 0.013), (23.0, 0.02)]):
        assert mode.frequency_hz == pytest.approx(f, rel=0.02)
        assert mode.damping_ratio == pytest.approx(z, rel=0.30)


def _moves(signals: list[tuple[np.ndarray, np.ndarray]]) -> list[MoveModes]:
    out = []
    for k, (t, x) in enumerate(signals):
        move = MoveModes(MoveWindow(0.0, 0.0, 0.0, float(t[-1]), "data", f"move {k + 1}"), t, x, 0.0)
        out.append(identify_window(move, order=8, max_modes=3, frequency_range_hz=(0.1, math.inf)))
    return out


def _ring(t: np.ndarray, modes) -> np.ndarray:
    return sum(a * np.exp(-z * 2 * math.pi * f * t) * np.cos(2 * math.pi * f * math.sqrt(1 - z * z) * t)
               for f, z, a in modes)


def test_close_modes_the_data_do_not_separate_become_one_mode_with_a_band_over_both() -> None:
    """One move of four rings at 9.8 and 11 Hz, the others at 9.8 Hz only (11 Hz too weak there): 11 Hz is
    told apart in one move of four, below the half the joint's modes need. One mode, its band over both."""
    t = np.arange(1500) * 1e-3
    rng = np.random.default_rng(2)
    both = _ring(t, [(9.8, 0.01, 50e-6), (11.0, 0.02, 25e-6)])
    one = _ring(t, [(9.8, 0.01, 50e-6)])
    signals = [(t, both + 1e-7 * rng.standard_normal(t.size))] + [(t, one + 1e-7 * rng.standard_normal(t.size))
                                                                 for _ in range(3)]
    moves = _moves(signals)
    assert len(moves[0].modes) >= 2 and all(len(m.modes) == 1 for m in moves[1:])
    (mode,) = combine_moves(moves, min_moves=2)
    assert mode.unseparated and mode.frequency_hz == pytest.approx(9.8, rel=1e-3)
    assert mode.band_hz[0] <= 9.8 and mode.band_hz[1] >= 11.0
    assert sorted(mode.covers_hz) == pytest.approx([9.8, 11.0], rel=1e-3)
    assert "not separated" in mode.note
    # Found apart in enough moves, the same estimates are two modes.
    assert len(combine_moves(moves, min_moves=1)) == 2


@pytest.mark.parametrize("rates, shown", [
    ((200.0, 210.0), (20.0, 30.0)),  # 50 % apart: two modes, one mirror 180 Hz
    ((200.0, 202.0), (20.0, 22.0)),  # 10 % apart: one mode, its estimates spread along the rate
])
def test_an_estimate_that_moves_with_the_sampling_is_flagged(rates, shown) -> None:
    """180 Hz recorded at 200 Hz shows at 20 Hz (far below Nyquist: the Nyquist rule cannot see it), at
    another rate at f_s - 180 Hz: flagged because the estimate moves with the rate."""
    signals = []
    for rate in (rates[0], rates[0], rates[1], rates[1]):
        t = np.arange(int(2.0 * rate)) / rate
        signals.append((t, _ring(t, [(180.0, 0.001, 50e-6)])))
    modes = combine_moves(_moves(signals), min_moves=1)
    assert sorted(f for m in modes for f in set(np.round(m.frequencies_hz, 1))) == pytest.approx(shown, rel=0.01)
    for mode in modes:
        assert mode.possible_alias and "with the sampling" in mode.note, mode.note
