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
