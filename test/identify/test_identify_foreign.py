"""`identify` on recordings written with rosbags' writer (MCAP and sqlite3), truth from the plant simulation.

Each joint is the project's two-mass axis in its cascaded loop, tuned to its own closed-loop
mode; the recorded position is the load's (a linear scale) with 5 um of white noise and 1 um
quantisation, joints listed in a different order in every message, on a topic that is not
ours. The truth is the closed loop's lightest pole pair (``closed_loop_mode``).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from foreign_bags import JointTruth, simulate, stroke_mode, write_bag

from flexaxis_sim.identify.run import IdentifyOptions, NoMoveError, identify_recording

NOISE_M, QUANTUM_M = 5e-6, 1e-6
JOINTS = [JointTruth("shoulder", 9.8, 0.0132), JointTruth("elbow", 16.0, 0.03), JointTruth("wrist", 5.5, 0.04),
          JointTruth("gripper", 7.0, 0.02, moves=False)]
TARGETS = {"shoulder": [0.3, 0.7, 0.1], "elbow": [0.2, 0.5, 0.05], "wrist": [0.4, 0.1, 0.6]}


def assert_close_to_truth(mode, truth: tuple[float, float]) -> None:
    assert mode.frequency_hz == pytest.approx(truth[0], rel=0.02)
    assert mode.damping_ratio == pytest.approx(truth[1], rel=0.25)


@pytest.fixture(scope="module")
def machine():
    return simulate(JOINTS, TARGETS, noise_m=NOISE_M, quantum_m=QUANTUM_M, seed=11)


@pytest.fixture(scope="module")
def bags(machine, tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("foreign")
    return {
        "mcap": write_bag(root / "mcap", machine, storage="mcap", topic="/robot/joint_states", imu_topic="/tool/imu",
                          imu_joint="shoulder", imu_noise=0.02, order_seed=5, with_velocity=True),
        "sqlite3": write_bag(root / "sqlite3", machine, storage="sqlite3", topic="/arm/joint_states", order_seed=9,
                             extra_topics={"/diagnostics": "diagnostic_msgs/msg/DiagnosticArray"}),
    }


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_each_joint_within_2_percent_and_25_percent(bags, machine, storage: str) -> None:
    ident = identify_recording(bags[storage])
    assert ident.reader == "rosbags" and ident.moves_from == "data"
    assert ident.topic == ("/robot/joint_states" if storage == "mcap" else "/arm/joint_states")
    for joint in TARGETS:
        result = ident.joints[joint]
        assert len(result.moves) == 3 and result.modes, (joint, result.note)
        mode = result.modes[0]
        assert mode.moves == 3
        assert_close_to_truth(mode, machine.truths[joint])
        for move in result.moves:  # every move on its own, too
            assert_close_to_truth(move.modes[0], machine.truths[joint])
        # The band is the estimates' spread: narrow (the mode does not move), and it holds every move's estimate.
        assert mode.band_hz[1] - mode.band_hz[0] < 0.01 * mode.frequency_hz
        assert all(mode.band_hz[0] <= f <= mode.band_hz[1] for f in mode.frequencies_hz)
        assert mode.band_hz[0] <= machine.truths[joint][0] <= mode.band_hz[1]
        assert not mode.varies_over_stroke
    still = ident.joints["gripper"]
    assert not still.moves and not still.modes and still.note == "does not move"


def test_single_files_and_a_directory_without_metadata(bags, machine, tmp_path: Path) -> None:
    reference = identify_recording(bags["sqlite3"]).joints["elbow"].modes[0].frequency_hz
    db3 = next(bags["sqlite3"].glob("*.db3"))
    mcap = next(bags["mcap"].glob("*.mcap"))
    bare = tmp_path / "bare"
    shutil.copytree(bags["sqlite3"], bare)
    (bare / "metadata.yaml").unlink()
    for path in (db3, bare):
        ident = identify_recording(path)
        assert ident.joints["elbow"].modes[0].frequency_hz == reference
    assert "metadata.yaml is missing" in identify_recording(bare).problems[0]
    ident = identify_recording(mcap)
    assert_close_to_truth(ident.joints["elbow"].modes[0], machine.truths["elbow"])


def test_joint_selection_velocity_field_and_time_range(bags, machine) -> None:
    ident = identify_recording(bags["mcap"], IdentifyOptions(joints=("wrist",), quantity="velocity"))
    assert list(ident.joints) == ["wrist"] and ident.quantity == "velocity"
    assert_close_to_truth(ident.joints["wrist"].modes[0], machine.truths["wrist"])
    later = identify_recording(bags["mcap"], IdentifyOptions(joints=("shoulder",), t_from=2.0))
    assert len(later.joints["shoulder"].moves) == 2
    assert all(m.window.start_s >= 2.0 for m in later.joints["shoulder"].moves)


def test_imu_axis_cut_by_the_joint_moves(bags, machine) -> None:
    ident = identify_recording(bags["mcap"], IdentifyOptions(imu="/tool/imu", axis="x"))
    result = ident.joints["imu_x"]
    assert ident.quantity == "acceleration" and result.modes
    assert_close_to_truth(result.modes[0], machine.truths["shoulder"])


def test_a_move_cut_short_is_counted_and_the_others_identified(tmp_path: Path) -> None:
    joints = [JointTruth("x", 12.0, 0.02)]
    recorded = simulate(joints, {"x": [0.3, 0.8, 0.2]}, noise_m=NOISE_M, quantum_m=QUANTUM_M, end_cut_s=2.3)
    ident = identify_recording(write_bag(tmp_path / "cut", recorded, storage="mcap"))
    result = ident.joints["x"]
    assert result.cut_short == 1 and len(result.moves) == 2
    assert_close_to_truth(result.modes[0], recorded.truths["x"])


def test_a_mode_that_moves_over_the_stroke(tmp_path: Path) -> None:
    variation = 0.3
    joints = [JointTruth("z", 9.8, 0.0132, stiffness_variation=variation)]
    recorded = simulate(joints, {"z": [0.1, 0.5, 0.9]}, noise_m=NOISE_M, quantum_m=QUANTUM_M)
    ident = identify_recording(write_bag(tmp_path / "stroke", recorded, storage="sqlite3"))
    mode = ident.joints["z"].modes[0]
    assert mode.moves == 3 and mode.varies_over_stroke
    truths = [stroke_mode(recorded.parameters["z"], variation, p) for p in mode.positions_m]
    for f, truth in zip(mode.frequencies_hz, truths):
        assert f == pytest.approx(truth[0], rel=0.02)
    assert mode.frequency_min_hz == pytest.approx(min(t[0] for t in truths), rel=0.02)
    assert mode.frequency_max_hz == pytest.approx(max(t[0] for t in truths), rel=0.02)
    assert mode.band_hz[0] <= mode.frequency_min_hz and mode.band_hz[1] >= mode.frequency_max_hz


def test_no_move_found(tmp_path: Path) -> None:
    recorded = simulate([JointTruth("x", 9.8, 0.0132, moves=False), JointTruth("y", 9.8, 0.0132)], {"y": [0.4]},
                        noise_m=NOISE_M, quantum_m=QUANTUM_M)
    recorded.positions.pop("y")  # only the joint at rest is recorded
    with pytest.raises(NoMoveError, match="no move"):
        identify_recording(write_bag(tmp_path / "still", recorded))
