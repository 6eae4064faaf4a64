"""The command-line entry points over a real graph: console scripts, `flexaxis launch`, `flexaxis move`."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from flexaxis_sim.bag.reader import open_bag
from flexaxis_sim.graph.client import GraphClient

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
