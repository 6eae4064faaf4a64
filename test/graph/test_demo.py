"""`flexaxis demo` end to end, with a shortened law list (the full list is what `make demo` runs)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

pytestmark = pytest.mark.graph

CONFIG_KEYS = {"frequency_hz", "damping_ratio", "kv", "kfv", "distance_m", "max_velocity", "max_acceleration", "plant"}
MOVE_KEYS = {
    "law", "case", "duration_s", "residual_vibration_m", "max_error_after_m", "cycle_time_s",
    "lost_setpoints", "identified_frequency_hz", "identified_damping_ratio",
}


def test_demo_runs_end_to_end(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "flexaxis_planner.cli", "demo", "--laws", "zv,jerk", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=300,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    (run_dir,) = [p for p in tmp_path.iterdir() if p.is_dir()]
    assert f"Report: {run_dir / 'report.md'}" in result.stdout
    for law in ("zv", "jerk"):
        assert any(line.startswith(law) for line in result.stdout.splitlines())
    summary = json.loads((run_dir / "summary.json").read_text())
    assert CONFIG_KEYS <= set(summary["config"])
    assert summary["config"]["plant"] == "two_mass" and summary["config"]["distance_m"] == 0.9
    moves = summary["moves"]
    assert {(m["law"], m["case"]) for m in moves} == {
        (law, case) for law in ("zv", "jerk") for case in ("nominal", "stiffness-30%", "stiffness+30%")
    }
    for move in moves:
        assert MOVE_KEYS <= set(move)
        assert move["lost_setpoints"] == 0
        assert move["matches_monitor"] is True
    nominal = {m["law"]: m for m in moves if m["case"] == "nominal"}
    soft = {m["law"]: m for m in moves if m["case"] == "stiffness-30%"}
    # ZV is tuned to the nominal mode: it cancels there and not with the stiffness 30 % off.
    assert nominal["zv"]["residual_vibration_m"] < 1e-6 < soft["zv"]["residual_vibration_m"]
    assert math.isclose(nominal["zv"]["identified_frequency_hz"] or 9.8, 9.8, rel_tol=0.02)
    assert (run_dir / "report.md").is_file() and list(run_dir.glob("**/*.png"))
    assert list((run_dir / "bag").glob("*.mcap"))
