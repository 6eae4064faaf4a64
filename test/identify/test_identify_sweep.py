"""`flexaxis identify BAG --sweep` on a foreign recording (rosbags' writer): commanded positions on a
JointTrajectory topic, the tool's measured position on a JointState topic, a joint swept through two modes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from foreign_bags import TYPESTORE
from rosbags.rosbag2 import StoragePlugin, Writer
from sweep_data import CENTRE_M, DT, sweep_record

from flexaxis_planner.cli import main

T0_NS = 1_700_000_000_000_000_000
LAG_NS = 200_000  # the measurement is logged after the setpoint


def _write(path: Path, setpoints: dict[str, np.ndarray], measured: dict[str, np.ndarray]) -> Path:
    JointTrajectory = TYPESTORE.types["trajectory_msgs/msg/JointTrajectory"]
    Point = TYPESTORE.types["trajectory_msgs/msg/JointTrajectoryPoint"]
    JointState = TYPESTORE.types["sensor_msgs/msg/JointState"]
    Header = TYPESTORE.types["std_msgs/msg/Header"]
    Time = TYPESTORE.types["builtin_interfaces/msg/Time"]
    Duration = TYPESTORE.types["builtin_interfaces/msg/Duration"]
    names = list(setpoints)
    empty = np.array([], dtype=np.float64)
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        commands = writer.add_connection("/cell/commands", "trajectory_msgs/msg/JointTrajectory", typestore=TYPESTORE)
        states = writer.add_connection("/cell/joint_states", "sensor_msgs/msg/JointState", typestore=TYPESTORE)
        for k in range(next(iter(setpoints.values())).size):
            stamp = T0_NS + k * int(DT * 1e9)
            header = Header(stamp=Time(sec=stamp // 1_000_000_000, nanosec=stamp % 1_000_000_000), frame_id="")
            point = Point(positions=np.array([setpoints[n][k] for n in names]), velocities=empty, accelerations=empty,
                          effort=empty, time_from_start=Duration(sec=0, nanosec=0))
            writer.write(commands, stamp, TYPESTORE.serialize_cdr(
                JointTrajectory(header=header, joint_names=names, points=[point]), JointTrajectory.__msgtype__))
            state = JointState(header=header, name=names[::-1], position=np.array([measured[n][k] for n in names[::-1]]),
                               velocity=empty, effort=empty)
            writer.write(states, stamp + LAG_NS, TYPESTORE.serialize_cdr(state, JointState.__msgtype__))
    return path


@pytest.fixture(scope="module")
def bag(tmp_path_factory) -> Path:
    record = sweep_record((9.8, 0.013), ((23.0, 0.02, 0.3),), duration_s=40.0)
    still = np.full(record.setpoint.size, CENTRE_M)  # a joint that stands still: no excitation
    return _write(tmp_path_factory.mktemp("sweep") / "swept", {"x": record.setpoint, "z": still},
                  {"x": record.measured, "z": still + 5e-6 * np.random.default_rng(4).standard_normal(still.size)})


def test_sweep_finds_both_modes_and_writes_every_mode(bag: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "out"
    argv = ["identify", str(bag), "--sweep", "--setpoint-topic", "/cell/commands", "--topic", "/cell/joint_states",
            "--out", str(out), "--json"]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert data == json.loads((out / "identify.json").read_text())
    x = data["joints"]["x"]
    found = sorted((m["frequency_hz"], m["damping_ratio"]) for m in x["modes"])
    assert len(found) == 2
    for (f, z), (f0, z0) in zip(found, ((9.8, 0.013), (23.0, 0.02))):
        assert f == pytest.approx(f0, rel=0.02) and z == pytest.approx(z0, rel=0.3)
    assert x["median_coherence"] > 0.9
    laws = {row["law"]: row for row in x["laws"]}
    assert laws["bangbang"]["remaining_vibration"] == 1.0
    assert x["recommended"] is not None and laws[x["recommended"]]["meets"]
    assert "no power" in data["joints"]["z"]["note"] and data["joints"]["z"]["modes"] == []
    # the planner file carries every mode and the law recommended on the measured response
    params = yaml.safe_load(Path(data["files"]["params"]["x"]).read_text())["planner"]["ros__parameters"]
    assert params["law"] == x["recommended"]
    assert sorted(params["modes.x.frequency_hz"]) == pytest.approx([f for f, _ in found])
    assert [Path(p).name for p in data["files"]["figures"]] == ["sweep_x.png"]
    assert Path(data["files"]["figures"][0]).stat().st_size > 10_000


def test_sweep_table_names_the_modes_and_the_scores(bag: Path, tmp_path: Path, capsys) -> None:
    assert main(["identify", str(bag), "--sweep", "--setpoint-topic", "cell/commands", "--joint", "x",
                 "--no-figures", "--out", str(tmp_path / "t")]) == 0
    text = capsys.readouterr().out
    assert "9.8" in text and "23.0" in text and "recommended" in text and "planner_x.yaml" in text


@pytest.mark.parametrize("extra, says", [
    ([], "no flexaxis/setpoint topic: name the commanded positions with --setpoint-topic"),
    (["--setpoint-topic", "/nope"], "--setpoint-topic /nope: no such topic"),
    (["--setpoint-topic", "/cell/commands", "--resolution", "0"], "--resolution must be finite and > 0"),
    (["--setpoint-topic", "/cell/commands", "--joint", "z"], "no mode found in any joint's response"),
])
def test_sweep_refusals_are_one_line(bag: Path, tmp_path: Path, capsys, extra: list[str], says: str) -> None:
    assert main(["identify", str(bag), "--sweep", "--no-figures", "--out", str(tmp_path / "r"), *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert says in err and "\n" not in err
