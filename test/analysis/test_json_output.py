"""Every ``--json`` of the flexaxis command, in a subprocess: stdout is one JSON document and nothing else.

Typed: numbers are numbers and booleans booleans (no string that reads as a number, a boolean or
NaN), NaN and infinities are null (``json.loads`` would accept Python's ``NaN``: here it refuses it). Messages go to stderr. One case per verb that has ``--json``; a verb added with
``--json`` and no case here fails :func:`test_every_json_verb_has_a_case`.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import pytest
import yaml
from analysis_bags import Move, write_recording

NUMBER_OR_FLAG = re.compile(r"\s*([-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?|true|false|nan|-?inf(inity)?|none|null)\s*",
                            re.IGNORECASE)


def flexaxis(*args: str, env: dict[str, str] | None = None, timeout: float = 180.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "flexaxis_planner.cli", *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, env={**os.environ, **(env or {})})


def typed_json(result: subprocess.CompletedProcess) -> object:
    """The parsed stdout, after checking it is strict, typed JSON."""
    assert result.returncode == 0, result.stderr[-3000:]
    data = json.loads(result.stdout, parse_constant=_refuse)
    untyped = [(path, value) for path, value in _strings(data, "") if NUMBER_OR_FLAG.fullmatch(value)]
    assert not untyped, f"numbers or booleans as text: {untyped[:5]}"
    return data


def _refuse(constant: str) -> None:
    raise AssertionError(f"{constant} in --json output: non-finite numbers must be null")


def _strings(value: object, path: str):
    if isinstance(value, dict):
        for key, item in value.items():
            yield from _strings(item, f"{path}.{key}")
    elif isinstance(value, list):
        for i, item in enumerate(value):
            yield from _strings(item, f"{path}[{i}]")
    elif isinstance(value, str):
        yield path, value


CASES = {"analyze", "shaper", "move", "identify", "recommend", "law"}


def test_every_json_verb_has_a_case():
    from flexaxis_planner.cli import build_parser

    parser, verbs = build_parser()
    sub = next(a for a in parser._actions if a.dest == "verb")
    with_json = {name for name, p in sub.choices.items() if any("--json" in a.option_strings for a in p._actions)}
    assert with_json - CASES == set(), f"verbs with --json and no test case: {sorted(with_json - CASES)}"


def test_analyze_json(tmp_path):
    moves = [Move("zvd", 0.9, case="stiffness-30%"), Move("jerk", 0.1), Move("ei", 0.8, drop_measured=(5, 6))]
    bag = write_recording(tmp_path / "bag", moves).path
    data = typed_json(flexaxis("analyze", bag, "--out", tmp_path / "out", "--no-figures", "--json"))
    assert data == json.loads((tmp_path / "out" / "summary.json").read_text())
    assert [m["law"] for m in data["moves"]] == ["zvd", "jerk", "ei"]
    move = data["moves"][0]
    assert isinstance(move["settled"], bool) and isinstance(move["move_id"], int)
    assert isinstance(move["residual_vibration_m"], float) and isinstance(data["bag"]["complete"], bool)


@pytest.mark.parametrize("args", [("zv",), ("ei", "--damping", "0.05"), ("si", "--band", "8", "12")], ids=str)
def test_shaper_json(args):
    data = typed_json(flexaxis("shaper", *args, "--frequency", "10", "--json"))
    assert abs(sum(data["amplitudes"]) - 1) < 1e-9 and len(data["times"]) == len(data["amplitudes"])
    assert isinstance(data["needs_headroom"], bool) and data["frequency_hz"] == 10.0
    lo, hi = data["band_hz"]
    assert lo < 10 < hi


@pytest.mark.parametrize("args", [("zvd",), ("bangbang",), ("si", "--band", "8", "12")], ids=str)
def test_law_json(args):
    data = typed_json(flexaxis("law", *args, "--frequency", "9.8", "--damping", "0.0132", "--json"))
    assert data["name"] == args[0] and isinstance(data["duration_s"], float) and data["duration_s"] > 0.9
    lo, hi = data["band_hz"]
    assert lo < 9.8 < hi and isinstance(data["frequencies"], int) and data["frequencies"] >= 200
    assert isinstance(data["worst_residual"], float) and data["worst_residual"] >= 0.0


@pytest.mark.graph
def test_move_json(tmp_path):
    from flexaxis_sim.graph.client import GraphClient
    from flexaxis_sim.graph.launcher import Graph, default_params_file

    params = yaml.safe_load(default_params_file().read_text())
    params["monitor"]["ros__parameters"].update(output_dir=str(tmp_path / "runs"), bag_name="bag", settle_s=0.5)
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(params))
    with Graph(params_file=tmp_path / "params.yaml", log_dir=tmp_path / "logs"):
        with GraphClient("flexaxis_json_test") as client:  # axis and monitor subscribed before the move starts
            client.wait_for_nodes(timeout_s=60.0)
        result = flexaxis("move", "0.2", "--law", "zvd", "--json", "--timeout", "60")
    data = typed_json(result)
    assert data["law"] == "zvd" and data["targets_m"] == [0.2] and isinstance(data["move_id"], int)
    (report,) = data["reports"]
    assert report["joint"] == "x" and report["law"] == "zvd" and report["target_m"] == 0.2
    assert isinstance(report["settled"], bool) and isinstance(report["preempted"], bool)
    assert isinstance(report["lost_setpoints"], int) and isinstance(report["max_error_after_m"], float)
    assert report["residual_vibration_m"] is None or isinstance(report["residual_vibration_m"], float)
    assert f"move {data['move_id']}:" in result.stderr  # the progress line, on stderr


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    return write_recording(tmp_path_factory.mktemp("json") / "bag", [Move("zvd", 0.9), Move("jerk", 0.1)]).path


def test_identify_json(recording, tmp_path):
    data = typed_json(flexaxis("identify", recording, "--out", tmp_path / "out", "--json"))
    assert data == json.loads((tmp_path / "out" / "identify.json").read_text())
    mode = data["joints"]["x"]["modes"][0]  # analysis_bags rings at 9.8 Hz, zeta 0.05
    assert mode["frequency_hz"] == pytest.approx(9.8, rel=1e-6) and mode["damping_ratio"] == pytest.approx(0.05, rel=1e-3)
    assert isinstance(mode["varies_over_stroke"], bool) and isinstance(mode["moves"], int)


def test_recommend_json(recording, tmp_path):
    data = typed_json(flexaxis("recommend", recording, "--out", tmp_path / "out", "--json"))
    assert isinstance(data, dict) and data
