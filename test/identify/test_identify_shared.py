"""The monitor's identification and `identify` are one implementation: a flexaxis bag gives the same numbers.

The recording is written as the monitor writes it (``analysis_bags``): every message
recorded, then handed to the monitor's MoveTracker, whose reports are recorded. With the
planner's events in the bag, ``identify`` cuts the monitor's windows and identifies the
same free response (the error after T_f); its dominant mode per move must be the
monitor's identified mode, to the last bit.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parents[1] / "analysis"))

from analysis_bags import Move, write_recording  # noqa: E402

from flexaxis_sim.identify.run import identify_recording  # noqa: E402


@pytest.mark.parametrize("joints", [("x",), ("x", "y")])
def test_flexaxis_bag_gives_the_monitors_numbers(tmp_path: Path, joints: tuple[str, ...]) -> None:
    moves = [Move("bangbang", 0.4, frequency_hz=9.8, damping_ratio=0.03),
             Move("zv", 0.8, frequency_hz=10.5, damping_ratio=0.02),
             Move("jerk", 0.2, frequency_hz=9.2, damping_ratio=0.04)]
    recording = write_recording(tmp_path / "bag", moves, joints=joints)
    ident = identify_recording(recording.path)
    assert ident.moves_from == "planner events"
    assert ident.topic == "/flexaxis/load_states"
    for joint in joints:
        monitor = [r.values for r in recording.results if r.joint == joint]
        found = ident.joints[joint].moves
        assert len(found) == len(monitor) == len(moves)
        for move, values, truth in zip(found, monitor, moves):
            assert move.modes[0].frequency_hz == values["identified_frequency_hz"]
            assert move.modes[0].damping_ratio == values["identified_damping_ratio"]
            assert move.modes[0].frequency_hz == pytest.approx(truth.frequency_hz, rel=1e-3)


def test_a_cut_off_flexaxis_bag_is_read_by_the_tolerant_reader(tmp_path: Path, capsys) -> None:
    from flexaxis_planner.cli import main

    moves = [Move("bangbang", 0.4), Move("zv", 0.8), Move("jerk", 0.2), Move("zvd", 0.6)]
    # chunks by size alone: chunked by wall time, as the monitor is, the cut would fall elsewhere on a busy machine
    recording = write_recording(tmp_path / "bag", moves, writer_options={"chunk_size": 20_000, "chunk_interval_s": 1e9})
    whole = identify_recording(recording.path).joints["x"].moves
    file = next(recording.path.glob("*.mcap"))
    data = file.read_bytes()
    file.write_bytes(data[: int(0.7 * len(data))])  # the monitor was killed: no summary, no footer
    ident = identify_recording(recording.path)
    assert ident.reader == "tolerant" and ident.moves_from == "planner events"
    assert any("cut off" in p for p in ident.problems)
    kept = ident.joints["x"].moves
    assert 1 <= len(kept) < len(moves), len(kept)
    for move, before in zip(kept[:-1], whole):  # the moves read whole give the same numbers as before
        assert move.modes[0].frequency_hz == before.modes[0].frequency_hz
    assert kept[-1].modes[0].frequency_hz == pytest.approx(9.8, rel=1e-6)  # the last one may be cut
    assert main(["identify", str(recording.path), "--no-figures", "--out", str(tmp_path / "out")]) == 1
    assert "is damaged" in capsys.readouterr().err
