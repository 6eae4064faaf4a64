"""`flexaxis shaper`: text and JSON output, and errors naming the parameter."""

from __future__ import annotations

import json

import numpy as np
import pytest

from flexaxis_planner.cli import main
from flexaxis_planner.filters.shapers import make_shaper
from flexaxis_planner.tuning import insensitivity_band


def _json(capsys, *argv):
    assert main(["shaper", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("name", ["zv", "zvd", "ei", "3hump_ei", "um_zv"])
def test_json_output(capsys, name):
    out = _json(capsys, name, "--frequency", "9.8", "--damping", "0.0132", "--tolerance", "0.05")
    assert {"amplitudes", "times", "duration_s", "band_hz"} <= set(out)
    ref = make_shaper(name, 9.8, 0.0132, **({"tolerance": 0.05} if "ei" in name else {}))
    np.testing.assert_allclose(out["amplitudes"], ref.amplitudes, rtol=0, atol=0)
    np.testing.assert_allclose(out["times"], ref.times, rtol=0, atol=0)
    assert out["duration_s"] == ref.duration_s
    assert out["band_hz"] == pytest.approx(list(insensitivity_band(ref, 9.8, 0.0132, 0.05)))


def test_si_band_option(capsys):
    out = _json(capsys, "si", "--frequency", "9.8", "--band", "8.5", "11.0")
    assert out["band_hz"][0] <= 8.5 and out["band_hz"][1] >= 11.0


def test_text_output(capsys):
    assert main(["shaper", "zvd", "--frequency", "10"]) == 0
    text = capsys.readouterr().out
    assert "duration: 0.100000 s" in text
    assert "insensitivity band" in text and "Hz" in text
    assert text.count("\n") >= 6


@pytest.mark.parametrize("argv, message", [
    (["shaper", "zz", "--frequency", "9.8"], "shaper must be one of"),
    (["shaper", "zv", "--frequency", "-1"], "frequency_hz must be finite and > 0"),
    (["shaper", "zv", "--frequency", "9.8", "--damping", "1.2"], r"damping_ratio must be in [0, 1)"),
    (["shaper", "ei", "--frequency", "9.8", "--tolerance", "2"], "tolerance must be in (0, 1)"),
    (["shaper", "zv", "--frequency", "9.8", "--band", "8", "9"], "--band applies to the si shaper only"),
    (["shaper", "si", "--frequency", "9.8", "--band", "10", "12"], "band_hz must contain the nominal frequency"),
])
def test_errors(capsys, argv, message):
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def _law(capsys, *argv):
    assert main(["law", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_law_inspection_gives_the_duration_and_the_band_residual(capsys):
    """`flexaxis law` (new): SI's worst residual over ±20 % on the paper's move (the issue's 0.134), and
    optimal_robust at that tolerance shorter by at least 5 % and within it (fails on main: no such verb)."""
    si = _law(capsys, "si", "--frequency", "9.8", "--damping", "0.0132")
    assert si["band_hz"] == pytest.approx([9.8 * 0.8, 9.8 * 1.2])
    assert si["worst_residual"] == pytest.approx(0.134, abs=2e-3)
    ours = _law(capsys, "optimal_robust", "--frequency", "9.8", "--damping", "0.0132",
                "--tolerance", str(si["worst_residual"]))
    assert ours["worst_residual"] <= si["worst_residual"] * (1 + 1e-3)
    assert ours["duration_s"] <= 0.95 * si["duration_s"] and ours["fallback"] is None
    assert main(["law", "zv", "--frequency", "9.8", "--band", "9", "10.5"]) == 0
    assert "worst residual over 9.0000 .. 10.5000 Hz" in capsys.readouterr().out


@pytest.mark.parametrize("argv, message", [
    (["law", "zz", "--frequency", "9.8"], "law must be one of"),
    (["law", "zv", "--frequency", "9.8", "--tolerance", "0.1"], "--tolerance applies to the laws that take one"),
    (["law", "si", "--frequency", "9.8", "--band", "10", "12"], "band_hz must contain the nominal frequency"),
    (["law", "zv", "--frequency", "9.8", "--velocity", "-1"], "velocity"),
])
def test_law_errors_are_named(capsys, argv, message):
    assert main(argv) == 2
    assert message in capsys.readouterr().err
