"""The command-line entry points over a real graph: console scripts, `flexaxis launch`, `flexaxis move`."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from flexaxis_sim.bag.reader import open_bag
from flexaxis_sim.graph.client import GraphClient
from light_realtime import REALTIME

pytestmark = pytest.mark.graph
BIN = Path(sys.executable).parent


def test_console_script_passes_ros_args_to_rclpy():
    proc = subprocess.Popen(
        [str(BIN / "flexaxis-planner"), "--ros-args", "-r", "__node:=renamed_planner", "-p", "law:=zvd"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        with GraphClient("cli_probe") as client:
            law = client.spin_until(
                lambda: "renamed_planner" in client.node.get_node_names()
                and next((r.values["law"] for r in reversed(client.statuses)), None),
                20.0,
            )
        assert law == "zvd"
    finally:
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=15) == 0


def test_launch_starts_three_nodes_move_reports_and_ctrl_c_stops_all(tmp_path):
    launch = subprocess.Popen(
        [str(BIN / "flexaxis"), "launch", "--output-dir", str(tmp_path), "--ros-args", "-p", "pacing:=lockstep", "-p", "settle_s:=0.5"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True,
    )
    try:
        with GraphClient("cli_probe") as client:
            client.wait_for_nodes(timeout_s=30)
        move = subprocess.run(
            [str(BIN / "flexaxis"), "move", "0.3", "--law", "zv", "--json"], capture_output=True, text=True, timeout=60
        )
        assert move.returncode == 0, move.stderr
        (report,) = json.loads(move.stdout)["reports"]
        assert report["law"] == "zv" and report["joint"] == "x" and report["target_m"] == 0.3
        refused = subprocess.run([str(BIN / "flexaxis"), "move", "1.7"], capture_output=True, text=True, timeout=60)
        assert refused.returncode == 1 and "outside the stroke" in refused.stderr
    finally:
        launch.send_signal(signal.SIGINT)
        out, _ = launch.communicate(timeout=30)
    assert launch.returncode == 0, out
    assert "stopped planner (0), axis (0), monitor (0)" in out
    (bag_dir,) = [p.parent for p in tmp_path.glob("*/metadata.yaml")]
    bag = open_bag(bag_dir)
    assert sum(1 for _ in bag) > 0 and bag.complete, bag.problems  # the monitor finished its file


def _node_pids(launch: subprocess.Popen) -> dict[str, int]:
    """The pids `flexaxis launch` prints on its first line."""
    line = launch.stdout.readline()
    found = dict(re.findall(r"(\w+) \(pid (\d+)\)", line))
    assert set(found) == {"planner", "axis", "monitor"}, line
    return {name: int(pid) for name, pid in found.items()}


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as stat:  # a zombie is dead, only not yet reaped
        return stat.read().rsplit(")", 1)[1].split()[0] != "Z"


def test_kill_9_of_launch_leaves_no_node_running(tmp_path):
    launch = subprocess.Popen(
        [str(BIN / "flexaxis"), "launch", "--output-dir", str(tmp_path)],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True,
    )
    pids = _node_pids(launch)
    with GraphClient("cli_probe") as client:
        client.wait_for_nodes(timeout_s=30)
    launch.kill()
    launch.wait(timeout=5)
    deadline = time.monotonic() + 5.0
    while any(_alive(pid) for pid in pids.values()) and time.monotonic() < deadline:
        time.sleep(0.05)
    left = {name: pid for name, pid in pids.items() if _alive(pid)}
    for pid in left.values():
        os.kill(pid, signal.SIGKILL)
    assert not left, f"nodes still running after kill -9 of flexaxis launch: {left}"
    (bag_dir,) = [p.parent for p in tmp_path.glob("*/metadata.yaml")]
    assert open_bag(bag_dir).complete  # the monitor got SIGTERM and finished its file


def test_launch_names_a_node_that_dies_within_a_second(tmp_path):
    launch = subprocess.Popen(
        [str(BIN / "flexaxis"), "launch", "--output-dir", str(tmp_path)],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True,
    )
    pids = _node_pids(launch)
    try:
        with GraphClient("cli_probe") as client:
            client.wait_for_nodes(timeout_s=30)
        os.kill(pids["axis"], signal.SIGKILL)
        killed = time.monotonic()
        lines = iter(launch.stdout.readline, "")
        noticed = next((line for line in lines if "exited with status" in line), "")
        noticed_s = time.monotonic() - killed
        out, _ = launch.communicate(timeout=15)
    finally:
        if launch.poll() is None:
            launch.kill()
    assert f"node axis (pid {pids['axis']}) exited with status -9" in noticed, out
    assert noticed_s < 1.0, noticed_s
    assert launch.returncode == 1, out
    assert not any(_alive(pid) for pid in pids.values())


@pytest.mark.parametrize("victim", ["planner", "monitor"])
def test_move_names_a_dead_planner_or_monitor_within_a_second(start_graph, victim):
    graph, client = start_graph({"/**": REALTIME, "planner": {"law": "zvd"}})
    move = subprocess.Popen([str(BIN / "flexaxis"), "move", "0.8", "--timeout", "60"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert client.spin_until(lambda: any(r.values.get("event") == "move_started" for r in client.statuses), 30)
    time.sleep(0.5)  # the move's watches have heard both heartbeats (it waits for them before the goal)
    client.watch = None  # the node dies on purpose
    graph.processes[victim].send_signal(signal.SIGKILL)
    killed = time.monotonic()
    out, err = move.communicate(timeout=30)
    elapsed = time.monotonic() - killed
    assert move.returncode == 1, out + err
    found = re.search(rf"node {victim} is gone: its DDS liveliness lapsed .* its last heartbeat is ([0-9.]+) s old", err)
    assert found, err
    assert float(found.group(1)) <= 1.0  # noticed within a second of its last sign of life
    assert elapsed < 3.0, elapsed  # and the verb ended soon after (its own shutdown included), not at the time-out


def test_move_without_a_monitor_says_so_instead_of_waiting_for_a_report(start_graph):
    start_graph({"/**": {"pacing": "realtime"}}, nodes=("planner", "axis"))
    started = time.monotonic()
    move = subprocess.run([str(BIN / "flexaxis"), "move", "0.3", "--timeout", "8"], capture_output=True, text=True, timeout=60)
    assert move.returncode == 1, move.stdout + move.stderr
    assert "node monitor is late: no heartbeat yet" in move.stdout  # said while it waits
    assert "no heartbeat from monitor within 8 s" in move.stderr, move.stderr  # the wait is --timeout's
    assert time.monotonic() - started < 30.0  # not T_f + the report's time-out on top
    assert "move 1" not in move.stdout  # no goal was sent


STOP_BEFORE_S = 12.0
"""A node stopped before the move for longer than the 10 s heartbeat wait `flexaxis move` had."""
STOP_DURING_S = 3.0
"""A node stopped during the move for six liveliness leases: long enough to be taken for gone before."""


def _lines_until(stream, text: str) -> list[str]:
    """The lines of ``stream`` up to the first holding ``text`` (all of them if it never comes)."""
    lines = []
    for line in iter(stream.readline, ""):
        lines.append(line)
        if text in line:
            break
    return lines


@pytest.mark.timeout(420)  # the graph's start, then the verb's own bound (communicate below)
@pytest.mark.parametrize("phase", ["before", "during"])
@pytest.mark.parametrize("victim", ["planner", "monitor"])
def test_move_waits_for_a_stopped_node_beside_cpu_hogs_and_says_it_was_late(start_graph, victim, phase):
    """SIGSTOP, then SIGCONT: the node's DDS liveliness lapses but its process lives; the move waits,
    succeeds and says the node was late (before: "gone" and exit 1, or "no heartbeat within 10 s")."""
    from flexaxis_sim.graph.load import CpuHogs

    # REALTIME's 250 Hz (at 1 kHz a starved axis fell 49 s behind its setpoints, so no report could come): the test
    # is of the verb's wait, not the CPU
    graph, client = start_graph({"/**": REALTIME, "planner": {"law": "zvd"}})
    client.watch = None  # a node is stopped on purpose
    victim_proc = graph.processes[victim]
    with CpuHogs(1, max_s=120):  # one hog: the node starves for seconds, the graph keeps a share of a core
        if phase == "before":
            victim_proc.send_signal(signal.SIGSTOP)
        move = subprocess.Popen([str(BIN / "flexaxis"), "move", "0.8", "--timeout", "60"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            if phase == "before":
                seen = _lines_until(move.stdout, f"node {victim} is late")
                time.sleep(STOP_BEFORE_S)  # the stop's length is the test's input
            else:
                seen = _lines_until(move.stdout, "move 1:")  # the goal is out: the move runs
                victim_proc.send_signal(signal.SIGSTOP)
                time.sleep(STOP_DURING_S)
            victim_proc.send_signal(signal.SIGCONT)
            # The verb waits --timeout per step plus the time a watched node was late, up to as much again:
            # its own bound is 60 s + T_f + 60 s for the report, under the test's 240 s.
            out, err = move.communicate(timeout=240)
        finally:
            victim_proc.send_signal(signal.SIGCONT)
            if move.poll() is None:
                move.kill()
                move.wait()
    out = "".join(seen) + out
    assert move.returncode == 0, out + err
    assert f"node {victim} is late" in out, out
    assert re.search(rf"node {victim} was late", out), out
    assert "settled" in out or "residual" in out, out  # the report came
