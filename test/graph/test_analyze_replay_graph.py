"""`flexaxis analyze` and `flexaxis replay` against the real monitor over real DDS."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time

import pytest

from flexaxis_msgs_py.moves import REPORT_KEYS, parse_report_values
from flexaxis_sim.analysis import analyze_bag, compare_values
from flexaxis_sim.verbs.replay import REPLAY_NODE
from light_realtime import REALTIME

pytestmark = pytest.mark.graph

SETTLE_S = 1.0
LOCKSTEP = {"/**": {"pacing": "lockstep"}}
REPLAYED = {"planner_node": REPLAY_NODE}
"""A monitor replayed into takes the planner's events from the player."""


def flexaxis(*args: object, timeout: float = 180.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "flexaxis_planner.cli", *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, env=dict(os.environ))


def live_values(reports) -> dict[tuple[int, str], dict]:
    """The monitor's reports as received live, by (move_id, joint)."""
    return {(int(r.values["move_id"]), r.hardware_id): parse_report_values(r.values) for r in reports}


def test_analyze_gives_the_monitor_metrics(start_graph, bag_path, tmp_path):
    graph, client = start_graph({**LOCKSTEP, "planner": {"law": "zvd", "case": "nominal"}, "monitor": {"settle_s": SETTLE_S}})
    first = client.send_goal(["x"], [0.9])
    client.wait_report(first, timeout_s=60)
    ((ok, reason),) = client.set_parameters("planner", {"law": "jerk"})
    assert ok, reason
    second = client.send_goal(["x"], [0.1])
    client.wait_report(second, timeout_s=60)
    live = live_values(client.reports)
    assert graph.stop()["monitor"] == 0  # SIGINT: the monitor finishes its bag

    analysis = analyze_bag(bag_path)
    assert analysis.complete, analysis.problems
    assert [(m.values["move_id"], m.law) for m in analysis.moves] == [(1, "zvd"), (2, "jerk")]
    for move in analysis.moves:
        assert move.matches_monitor is True, move.mismatches
        assert compare_values(move.values, live[(move.values["move_id"], move.joint)]) == ()
        assert move.values["lost_setpoints"] == 0 and move.values["lost_encoder"] == 0
    assert [m.distance_m for m in analysis.moves] == pytest.approx([0.9, 0.8], abs=1e-12)

    result = flexaxis("analyze", bag_path, "--out", tmp_path / "out", "--max-move-figures", "1")
    assert result.returncode == 0 and "Traceback" not in result.stderr, result.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    config = summary["config"]
    assert (config["frequency_hz"], config["damping_ratio"], config["kv"], config["kfv"]) == (9.8, 0.0132, 14.0, 1.0)
    assert (config["distance_m"], config["max_velocity"], config["max_acceleration"]) == (0.9, 2.0, 4.0)
    assert config["plant"] == "two_mass"
    assert [m["matches_monitor"] for m in summary["moves"]] == [True, True]
    assert [m["case"] for m in summary["moves"]] == ["nominal", "nominal"]
    moves = [p.name for p in (tmp_path / "out" / "figures").glob("*.png") if p.name != "by_law.png"]
    assert moves == ["zvd_nominal_x.png"]  # named by law, case and joint


def test_replay_into_a_fresh_monitor_reproduces_its_report(start_graph, bag_path, tmp_path):
    graph, client = start_graph({**LOCKSTEP, "planner": {"law": "jerk"}, "monitor": {"settle_s": SETTLE_S}})
    move = client.send_goal(["x"], [0.5])
    (original,) = client.wait_report(move, timeout_s=60)
    assert graph.stop()["monitor"] == 0

    second, fresh = start_graph({**LOCKSTEP, "monitor": {**REPLAYED, "settle_s": SETTLE_S, "bag_name": "replayed"}}, nodes=("monitor",))
    result = flexaxis("replay", bag_path, "--rate", "0", "--wait-s", "20")
    assert result.returncode == 0 and "Traceback" not in result.stderr, result.stderr
    assert "published" in result.stdout
    assert "the live monitor reproduced all 1 recorded move report(s)" in result.stdout
    (replayed,) = fresh.wait_report(move, timeout_s=60)
    expected, got = parse_report_values(original.values), parse_report_values(replayed.values)
    assert compare_values(got, expected, REPORT_KEYS) == (), (got, expected)
    assert got["lost_setpoints"] == 0 and got["lost_encoder"] == 0 and got["preempted"] is False
    assert second.stop()["monitor"] == 0
    again = analyze_bag(bag_path.parent / "replayed")  # the fresh monitor's own recording of the replay
    assert again.complete and [m.matches_monitor for m in again.moves] == [True]


def test_replay_names_a_move_the_live_monitor_measures_differently(start_graph, bag_path):
    graph, client = start_graph({**LOCKSTEP, "planner": {"law": "zv"}, "monitor": {"settle_s": SETTLE_S}})
    move = client.send_goal(["x"], [0.4])
    client.wait_report(move, timeout_s=60)
    assert graph.stop()["monitor"] == 0
    # A monitor with a shorter window measures another residual: the replay must say so and fail.
    second, _ = start_graph({**LOCKSTEP, "monitor": {**REPLAYED, "settle_s": SETTLE_S / 2, "bag_name": "other"}}, nodes=("monitor",))
    result = flexaxis("replay", bag_path, "--rate", "0", "--wait-s", "20")
    assert result.returncode == 1, result.stdout + result.stderr
    assert f"differs: move {move.move_id} (zv) on x:" in result.stderr
    assert "1 problem(s) in 1 recorded move report(s)" in result.stderr
    assert second.stop()["monitor"] == 0


def test_a_fast_replay_into_a_realtime_monitor_slows_down_to_it_and_loses_nothing(start_graph, bag_path):
    realtime = {"/**": REALTIME, "monitor": {"settle_s": SETTLE_S}}
    graph, client = start_graph({**realtime, "planner": {"law": "zvd"}})
    for target in (0.5, 0.1):
        client.wait_report(client.send_goal(["x"], [target]), timeout_s=60)
    recorded = live_values(client.reports)
    assert graph.stop()["monitor"] == 0

    # A best-effort monitor fed as fast as possible: the player keeps within a window of its progress.
    second, _ = start_graph({**realtime, "monitor": {**REPLAYED, "settle_s": SETTLE_S, "bag_name": "fast"}}, nodes=("monitor",))
    result = flexaxis("replay", bag_path, "--fast", "--wait-s", "20")
    assert result.returncode == 0 and "Traceback" not in result.stderr, result.stdout + result.stderr
    assert "paced on the monitor's progress" in result.stdout and "warning" not in result.stderr, result.stdout + result.stderr
    assert "the live monitor reproduced all 2 recorded move report(s)" in result.stdout
    assert second.stop()["monitor"] == 0
    # what the fresh monitor reported, as it recorded it (its own reports are in its bag)
    replayed = {(m.move.move_id, m.joint): m.monitor for m in analyze_bag(bag_path.parent / "fast").moves}
    assert set(replayed) == set(recorded)
    for key, got in replayed.items():
        assert got["lost_setpoints"] == 0 and got["lost_encoder"] == 0, got
        assert all(got[k] == got[k] for k in ("residual_vibration_m", "max_error_after_m")), got  # no NaN
        assert compare_values(got, recorded[key], REPORT_KEYS) == (), (got, recorded[key])

    # Paced or not, a monitor that measures otherwise (a shorter window) is named and fails the replay.
    third, _ = start_graph({**realtime, "monitor": {**REPLAYED, "settle_s": SETTLE_S / 2, "bag_name": "other"}}, nodes=("monitor",))
    result = flexaxis("replay", bag_path, "--fast", "--wait-s", "20")
    assert result.returncode == 1, result.stdout + result.stderr
    assert "differs: move 1 (zvd) on x:" in result.stderr and "2 problem(s) in 2 recorded move report(s)" in result.stderr
    assert third.stop()["monitor"] == 0

    # The monitor replayed into dies mid-replay: the replay names it within a second.
    fourth, watcher = start_graph({**realtime, "monitor": {**REPLAYED, "settle_s": SETTLE_S, "bag_name": "killed"}},
                                  nodes=("monitor",))  # the recording's window: move 1 closes before move 2 starts
    replay = subprocess.Popen([sys.executable, "-m", "flexaxis_planner.cli", "replay", str(bag_path), "--wait-s", "20"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert watcher.spin_until(lambda: len(watcher.reports) >= 1, 30)  # the replay runs (move 1 reported)
    watcher.watch = None
    fourth.processes["monitor"].send_signal(signal.SIGKILL)
    killed = time.monotonic()
    out, err = replay.communicate(timeout=30)
    assert replay.returncode == 1, out + err
    found = re.search(r"node monitor is gone: its DDS liveliness lapsed .* its last heartbeat is ([0-9.]+) s old", err)
    assert found, out + err
    # named soon after the kill (its lease lapses 0.5 s after it; the heartbeat may already have been late, the
    # monitor busy with the stream), the replay's exit included: measured 0.54-0.84 s on a quiet machine since the player
    # goes on past a progress standing still (PROGRESS_NUDGE_S; 3.35 s was measured before)
    # (gone means its DDS liveliness lapsed and its process is not alive: `flexaxis move` and the replay wait for
    # a node that is only late)
    assert time.monotonic() - killed < 3.0, out + err
