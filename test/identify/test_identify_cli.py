"""`flexaxis identify` / `flexaxis recommend` as a user runs them: outputs, --json, and one line for a bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from foreign_bags import JointTruth, simulate, write_bag

from flexaxis_planner.cli import main
from flexaxis_planner.laws import law_filter, plan
from flexaxis_planner.machine import Limits, Mode

NOISE_M, QUANTUM_M = 5e-6, 1e-6


def _no_constant(text: str) -> None:
    raise ValueError(f"not JSON: {text}")


@pytest.fixture(scope="module")
def bag(tmp_path_factory) -> Path:
    # Joint names rcl's YAML would misread unquoted: 'y' (a boolean), 'on', '1'.
    recorded = simulate([JointTruth("y", 9.8, 0.0132), JointTruth("on", 14.0, 0.03), JointTruth("1", 6.0, 0.02, moves=False)],
                        {"y": [0.3, 0.7, 0.1], "on": [0.2, 0.5, 0.05]}, noise_m=NOISE_M, quantum_m=QUANTUM_M)
    return write_bag(tmp_path_factory.mktemp("cli") / "machine", recorded, storage="sqlite3", topic="/joint_states",
                     imu_topic="/imu", imu_joint="y")


def test_json_is_only_json_with_null_for_nan(bag: Path, tmp_path: Path, capsys) -> None:
    assert main(["identify", str(bag), "--json", "--out", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    data = json.loads(out, parse_constant=_no_constant)
    assert data == json.loads((tmp_path / "out" / "identify.json").read_text(), parse_constant=_no_constant)
    assert data["joints"]["1"]["note"] == "does not move"
    mode = data["joints"]["y"]["modes"][0]
    assert isinstance(mode["frequency_hz"], float) and isinstance(mode["varies_over_stroke"], bool)
    assert mode["frequency_hz"] == pytest.approx(9.8, rel=0.02)
    assert all(isinstance(m["position_m"], float) for m in data["joints"]["y"]["moves"])
    figures = data["files"]["figures"]
    assert sorted(Path(f).name for f in figures) == ["identify_on.png", "identify_y.png"]

    # An accelerometer has no position on the stroke: NaN, written as null.
    assert main(["identify", str(bag), "--imu", "/imu", "--json", "--no-figures", "--out", str(tmp_path / "imu")]) == 0
    imu = json.loads(capsys.readouterr().out, parse_constant=_no_constant)
    moves = imu["joints"]["imu_x"]["moves"]
    assert moves and all(m["position_m"] is None for m in moves)
    assert imu["joints"]["imu_x"]["modes"][0]["frequency_hz"] == pytest.approx(9.8, rel=0.02)


def test_table_and_recommendation_files(bag: Path, tmp_path: Path, capsys) -> None:
    out_dir = tmp_path / "rec"
    assert main(["recommend", str(bag), "--out", str(out_dir), "--band", "9.3,10.3", "--joint", "y",
                 "--distance", "0.4", "--max-velocity", "1.5", "--max-acceleration", "5"]) == 0
    text = capsys.readouterr().out
    assert "recommended" in text and "planner_y.yaml" in text
    params = yaml.safe_load((out_dir / "planner_y.yaml").read_text())
    assert params["/**"]["ros__parameters"]["joints"] == ["y"]  # a string, not True
    planner = params["planner"]["ros__parameters"]
    data = json.loads((out_dir / "identify.json").read_text())
    rec = data["recommendations"]["y"]
    assert planner["law"] == rec["recommended"]
    # Independently of the recommendation's code: the law the file sets, as the planner builds it,
    # keeps V <= tolerance over the band, and no law that keeps it is faster on the reference move.
    f, z = planner["frequency_hz"], planner["damping_ratio"]
    band = (f * (1 - planner["insensitivity"]), f * (1 + planner["insensitivity"]))
    assert band[0] <= 9.3 and band[1] >= 10.3
    options = {k: v for k, v in rec["recommended_options"].items()}
    filt = law_filter(planner["law"], [Mode(f, z)], options)
    grid = np.linspace(band[0], band[1], 401)
    limits = Limits(1.5, 5.0, 100.0)
    if filt is not None:
        # the literature's V (relative to an impulse at the filter's end), as shapers are designed and selected
        assert max(filt.standard_residual(g, z) for g in grid) <= planner["tolerance"] * (1 + 1e-6)
    else:  # the band-robust optimal law: its planned move's residual over a_max/ω², the staircase's closed form
        x = plan(planner["law"], 0.0, 0.4, limits, Mode(f, z), 1e-3, **options).position
        w = 2 * np.pi * np.linspace(band[0], band[1], 241)
        p = w * complex(-z, np.sqrt(1 - z * z))
        lag = (x.size - 1 - np.arange(x.size)) * 1e-3
        r = np.abs(np.exp(p[:, None] * lag[None, :]) @ np.diff(x, prepend=x[0])) * w**2 / 5.0
        assert r.max() <= planner["tolerance"] * (1 + 1e-3)
    best = plan(planner["law"], 0.0, 0.4, limits, Mode(f, z), 1e-3, **options).duration_s
    for row in rec["laws"]:
        if row["meets_tolerance"]:
            assert row["duration_s"] >= best - 1e-12
        assert row["duration_s"] == pytest.approx(plan(row["law"], 0.0, 0.4, limits, Mode(f, z), 1e-3,
                                                       **row["options"]).duration_s)
    assert (out_dir / "residual_y.png").is_file() and (out_dir / "identify_y.png").is_file()


def _one_error_line(capsys) -> str:
    captured = capsys.readouterr()
    lines = [line for line in captured.err.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in captured.err, captured.err
    assert captured.out == ""
    return lines[0]


def test_bad_inputs_give_one_line_and_exit_2(bag: Path, tmp_path: Path, capsys) -> None:
    out = ["--out", str(tmp_path / "o")]
    cases = [
        (["identify", str(bag), "--topic", "/nope"], "/nope: no such topic"),
        (["identify", str(bag), "--topic", "/imu"], "is a sensor_msgs/msg/Imu topic, not sensor_msgs/msg/JointState"),
        (["identify", str(bag), "--imu", "/joint_states"], "not sensor_msgs/msg/Imu"),
        # the joints the topic has, not the ones asked for (before: "joints with position: none")
        (["identify", str(bag), "--joint", "elbow"], "--joint elbow: not in /joint_states (joints with position: ['1', 'on', 'y'])"),
        (["identify", str(bag), "--from", "100"], "no move"),
        (["identify", str(bag), "--from", "5", "--to", "2"], "--to must be > --from"),
        (["identify", str(tmp_path / "missing")], "does not exist"),
    ]
    for argv, message in cases:
        assert main(argv + out) == 2, argv
        assert message in _one_error_line(capsys), argv

    garbage = tmp_path / "garbage.mcap"
    garbage.write_bytes(b"not a bag at all" * 10)
    assert main(["identify", str(garbage)] + out) == 2
    assert str(garbage) in _one_error_line(capsys)

    empty = write_bag(tmp_path / "empty", simulate([JointTruth("x", 9.8, 0.0132)], {"x": [0.3]}), messages=False)
    assert main(["identify", str(empty)] + out) == 2
    assert "no message" in _one_error_line(capsys)

    nothing = tmp_path / "nothing"
    from rosbags.rosbag2 import Writer

    with Writer(nothing, version=9):
        pass
    assert main(["identify", str(nothing)] + out) == 2
    assert "no topic and no message" in _one_error_line(capsys)
