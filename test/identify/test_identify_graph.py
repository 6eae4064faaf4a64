"""The planner parameter file `flexaxis recommend` writes is accepted as is by a running planner node.

Two ways a user starts it: ``ros2 run flexaxis_planner planner --ros-args --params-file FILE``
(here its module), and
``flexaxis launch --params FILE`` (the Graph launcher, which rewrites the file), both for a joint
named ``y``, which rcl reads as a boolean unless quoted. Each runs in a
ROS domain of its own; the planner must then plan a goal for that joint with the law,
mode and limits the file sets.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from foreign_bags import JointTruth, simulate, write_bag

from flexaxis_planner.cli import main

pytestmark = pytest.mark.graph


def _recommended(tmp_path: Path, joint: str) -> tuple[Path, dict]:
    recorded = simulate([JointTruth(joint, 9.8, 0.0132)], {joint: [0.3, 0.7, 0.1]}, noise_m=5e-6, quantum_m=1e-6)
    bag = write_bag(tmp_path / "bag", recorded, storage="sqlite3")
    out = tmp_path / "out"
    assert main(["recommend", str(bag), "--out", str(out), "--band", "9.0,10.6", "--max-velocity", "1.5"]) == 0
    path = out / f"planner_{joint}.yaml"
    return path, yaml.safe_load(path.read_text())["planner"]["ros__parameters"]


def _check_goal(joint: str, expected: dict) -> None:
    from flexaxis_sim.graph.client import GraphClient

    with GraphClient("identify_test_client") as client:
        client.wait_for_nodes(("planner",), timeout_s=30.0)
        move = client.send_goal([joint], [0.4], timeout_s=15.0)
    assert move.law == expected["law"]
    assert move.joint_names == (joint,) or list(move.joint_names) == [joint]
    assert move.frequency_hz == pytest.approx(expected["frequency_hz"])
    assert move.damping_ratio == pytest.approx(expected["damping_ratio"])
    assert float(move.extra["max_velocity"]) == pytest.approx(1.5)


def test_planner_takes_the_file_with_params_file(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("ROS_DOMAIN_ID", "55")
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    path, expected = _recommended(tmp_path, "y")
    log = open(tmp_path / "planner.log", "w")
    proc = subprocess.Popen([sys.executable, "-m", "flexaxis_planner.ros.node", "--ros-args", "--params-file", str(path)],
                            env=dict(os.environ), stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        _check_goal("y", expected)
        assert proc.poll() is None, (tmp_path / "planner.log").read_text()
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        log.close()


def test_flexaxis_launch_takes_the_file(tmp_path: Path, monkeypatch) -> None:
    from flexaxis_sim.graph.launcher import Graph

    monkeypatch.setenv("ROS_DOMAIN_ID", "56")
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    path, expected = _recommended(tmp_path, "y")
    graph = Graph(params_file=path, nodes=("planner",), log_dir=tmp_path / "logs").start()
    try:
        _check_goal("y", expected)
        graph.check_alive()
    finally:
        graph.stop(timeout_s=10.0)
