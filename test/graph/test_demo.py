"""`flexaxis demo` end to end, with a shortened law list (the full list is what `make demo` runs).

The same demo runs twice, the second time beside one CPU hog per core: lockstep pacing
must give bit-identical move values (every move starts from the same plant state, and
no sample is lost under back-pressure).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from pathlib import Path

import pytest

from flexaxis_sim.graph.compare_runs import differing_moves
from flexaxis_sim.graph.load import CpuHogs

pytestmark = pytest.mark.graph

LAWS = ("zv", "jerk", "zvd", "bangbang")
CONFIG_KEYS = {"frequency_hz", "damping_ratio", "kv", "kfv", "distance_m", "max_velocity", "max_acceleration", "plant"}
MOVE_KEYS = {
    "law", "case", "duration_s", "residual_vibration_m", "max_error_after_m", "cycle_time_s",
    "lost_setpoints", "identified_frequency_hz", "identified_damping_ratio",
}


QUIET_TIMEOUT_S = 280.0
LOAD_SLOWDOWN = 4.0
"""Lockstep waits for every sample, so load only slows the demo: beside one hog per core its processes get part of
the CPU (measured 1.4 times the quiet time, 261 s against 189 s; on a CI machine over 1.6 times, past a fixed 300 s
bound, with 185 s quiet); the bound allows four times the quiet run."""


def run_demo(out: Path, timeout_s: float = QUIET_TIMEOUT_S) -> tuple[subprocess.CompletedProcess, Path, float]:
    started = time.monotonic()
    result = subprocess.run(
        [sys.executable, "-m", "flexaxis_planner.cli", "demo", "--laws", ",".join(LAWS), "--out", str(out)],
        capture_output=True, text=True, timeout=timeout_s,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    (run_dir,) = [p for p in out.iterdir() if p.is_dir()]
    return result, run_dir, time.monotonic() - started


@pytest.fixture(scope="module")
def quiet_demo(tmp_path_factory):
    return run_demo(tmp_path_factory.mktemp("quiet"))


def test_demo_runs_end_to_end(quiet_demo):
    result, run_dir, _ = quiet_demo
    assert f"Report: {run_dir / 'report.md'}" in result.stdout
    for law in LAWS:
        assert any(line.startswith(law) for line in result.stdout.splitlines())
    summary = json.loads((run_dir / "summary.json").read_text())
    assert CONFIG_KEYS <= set(summary["config"])
    assert summary["config"]["plant"] == "two_mass" and summary["config"]["distance_m"] == 0.9
    moves = summary["moves"]
    assert {(m["law"], m["case"]) for m in moves} == {
        (law, case) for law in LAWS for case in ("nominal", "stiffness-30%", "stiffness+30%")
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


def test_demo_learns_the_mistuned_axes_and_shapes_each_joint_of_the_machine(quiet_demo):
    result, run_dir, _ = quiet_demo
    parts = json.loads((run_dir / "summary.json").read_text())["parts"]
    report = (run_dir / "report.md").read_text()
    for part, title in (("learn", "Learning the mode"), ("machine", "An XYZ machine")):
        assert title in result.stdout and title in report
        assert (run_dir / "figures" / f"{part}.png").is_file()
    learn = parts["learn"]
    applied = [c for c in learn["convergence"] if c["retune"] == "apply"]
    assert {(c["law"], c["joint"]) for c in applied} == {(law, j) for law in ("jerk", "zv", "zvd") for j in ("minus30", "plus30")}
    for c in applied:  # from 30 % off: move 3 at most 10 % of move 1, and it stays there
        assert c["third_over_first"] <= 0.1 and c["worst_later_over_first"] <= 0.1, c
    for law in ("jerk", "zv", "zvd"):
        for joint in ("minus30", "plus30"):
            off = [m["residual_vibration_m"] for m in learn["moves"]
                   if (m["law"], m["joint"], m["retune"]) == (law, joint, "off")]
            first = next(m["residual_vibration_m"] for m in learn["moves"]
                         if (m["law"], m["joint"], m["retune"], m["move"]) == (law, joint, "apply", 1))
            # untuned, every move rings the same (out and back: the same to 0.1 %, the fit of a mirrored record)
            assert len(off) == 2 and off[0] == pytest.approx(first, rel=1e-3) and off[1] == pytest.approx(first, rel=1e-3)
    machine = {(m["law"], m["tuning"], m["joint"]): m for m in parts["machine"]["moves"]}
    for law in ("zv", "zvd"):
        for joint in ("y", "z"):  # shaped to their own modes: a small fraction of X's tuning's residual
            assert machine[(law, "per_joint", joint)]["residual_vibration_m"] < 0.05 * machine[(law, "x_only", joint)]["residual_vibration_m"]
        assert len({machine[(law, "per_joint", j)]["duration_s"] for j in "xyz"}) == 1  # finishing together


def test_demo_shapes_a_timed_path_with_via_points_and_a_command_stream(quiet_demo):
    """The paths part: each law's residual against the given path's own (offline, the same plants), the time it adds
    against the textbook shapers' durations at X's mode (the lowest: the longest filter), the deviations consistent;
    the stream's residual against the unshaped stream's, and its lag while few commands were superseded."""
    result, run_dir, _ = quiet_demo
    assert "Any trajectory" in result.stdout and "Any trajectory" in (run_dir / "report.md").read_text()
    assert (run_dir / "figures" / "paths.png").is_file()
    part = json.loads((run_dir / "summary.json").read_text())["parts"]["paths"]
    joints = {j["name"]: j for j in part["joints"]}
    unshaped = {(u["way"], u["joint"]): u["residual_vibration_m"] for u in part["unshaped_offline"]}
    moves = {(m["law"], m["joint"]): m for m in part["moves"]}
    assert {law for law, _ in moves} == {"zv", "zvd", "ei", "jerk"}
    x = joints["x"]
    f_d = x["frequency_hz"] * math.sqrt(1 - x["damping_ratio"] ** 2)
    # Singer and Seering: ZV's impulses span half a damped period, ZVD's one (EI's damped design moves its last
    # impulse off the period: not a closed form)
    added = {"zv": 0.5 / f_d, "zvd": 1.0 / f_d}
    for (law, joint), m in moves.items():
        assert m["lost_setpoints"] == 0
        reference = unshaped[(m["way"], joint)]
        assert reference > 2e-5  # the path ends with an acceleration step: unshaped, every joint rings
        if law in ("zv", "zvd"):  # cancel their own mode: at most 2 % of the given path's residual
            assert m["residual_vibration_m"] <= 0.02 * reference, (law, joint, m, reference)
        elif law == "ei":  # leaves its design V (0.05) at the mode, times the decay over its span e^(zeta omega T)
            j = joints[joint]
            span = 1.0 / (j["frequency_hz"] * math.sqrt(1 - j["damping_ratio"] ** 2))
            bound = 0.05 * math.exp(j["damping_ratio"] * 2 * math.pi * j["frequency_hz"] * span)
            assert m["residual_vibration_m"] <= 1.1 * bound * reference, (joint, m, reference, bound)
        if law in added:
            assert m["path_added_s"] == pytest.approx(added[law], rel=1e-9)
        # every joint lags the path by one delay: the joint-space deviation is at least each joint's and at most
        # their root sum of squares, and the via points are passed within it
        per_joint = [moves[(law, n)]["path_deviation_m"] for n in joints]
        assert max(per_joint) <= m["path_deviation_joint_space_m"] * (1 + 1e-12)
        assert m["path_deviation_joint_space_m"] <= math.hypot(*per_joint) * (1 + 1e-12)
        assert m["path_points_passed_m"] <= m["path_deviation_joint_space_m"]
    # a longer filter strays further from the path
    assert moves[("zv", "x")]["path_deviation_joint_space_m"] < moves[("zvd", "x")]["path_deviation_joint_space_m"]
    stream = part["stream"]
    # realtime pacing: the monitor records best effort; at most a tenth of the segment's window lost
    window = (stream["duration_s"] + 1.5) / 1e-3
    assert stream["lost_setpoints"] <= 0.1 * window and stream["unshaped_offline_residual_m"] > 2e-5, stream
    assert stream["residual_vibration_m"] <= 0.02 * stream["unshaped_offline_residual_m"], stream
    # the lag is the filter's mean delay plus the hold: lines through ~130 cruise commands at their publish times
    # and through the setpoints at their stamps, one clock (the tick that takes a command waits < 1 ms, DDS < 1 ms);
    # no less than that less half a command period while at most a fifth of the commands were superseded (a late tick
    # takes the newer of two, up to a period early), and no more than that plus half a period and the planner's worst
    # lateness during the segment (a late tick takes its command late). More superseded: the planner's ticks ran in
    # bursts and the stream it shaped is not the one sent.
    if stream["superseded"] <= 0.2 * stream["commands"]:
        expected = stream["filter_mean_delay_s"] + stream["hold_s"]
        half = 0.5 * stream["period_s"]
        assert expected - half <= stream["lag_s"] <= expected + half + float(stream["worst_lateness_s"]), stream


@pytest.mark.timeout(LOAD_SLOWDOWN * QUIET_TIMEOUT_S + 60)
def test_demo_under_cpu_load_equals_the_quiet_run_bit_for_bit(quiet_demo, tmp_path):
    _, quiet_dir, quiet_s = quiet_demo
    bound_s = LOAD_SLOWDOWN * quiet_s
    with CpuHogs(max_s=bound_s + 30) as hogs:
        _, loaded_dir, loaded_s = run_demo(tmp_path, timeout_s=bound_s)
        assert hogs.running() == hogs.count  # the load lasted the whole run
    quiet = json.loads((quiet_dir / "summary.json").read_text())["moves"]
    loaded = json.loads((loaded_dir / "summary.json").read_text())["moves"]
    assert len(loaded) == len(LAWS) * 3
    assert differing_moves(quiet, loaded) == [], f"quiet {quiet_s:.1f} s, loaded {loaded_s:.1f} s"
    quiet_parts = json.loads((quiet_dir / "summary.json").read_text())["parts"]
    loaded_parts = json.loads((loaded_dir / "summary.json").read_text())["parts"]
    for part in ("learn", "machine", "paths"):  # the paths part's moves in lockstep; its stream runs in realtime
        assert quiet_parts[part]["moves"] == loaded_parts[part]["moves"], part
    # The moves ran from different wall-clock stamps: the equality is not one run read twice.
    assert {m["start_stamp_ns"] for m in quiet}.isdisjoint(m["start_stamp_ns"] for m in loaded)
