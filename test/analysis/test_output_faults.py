"""The small output faults a new user met (issue 25, item 4), each pinned by what the output must say."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from analysis_bags import PERIOD_NS, TYPES, Move, write_recording

from flexaxis_msgs_py.moves import parse_report_values


def test_counts_of_a_report_are_integers():
    from flexaxis_msgs_py.moves import COUNT_KEYS

    # the planner's late and stalled ticks and the axis's bridged setpoints, as the monitor copies them
    values = {"late_ticks": "515", "stalled_ticks": "2", "bridged_setpoints": "0", "lost_setpoints": "0",
              "lost_encoder": "3", "worst_lateness_s": "0.0123"}
    parsed = parse_report_values(values)
    for key in ("late_ticks", "stalled_ticks", "bridged_setpoints", "lost_setpoints", "lost_encoder"):
        assert key in COUNT_KEYS
        assert type(parsed[key]) is int, (key, parsed[key])  # before: late_ticks 515.0, bridged_setpoints 0.0
    assert parsed["late_ticks"] == 515 and isinstance(parsed["worst_lateness_s"], float)


@pytest.fixture(scope="module")
def analysed(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("faults")
    bag = write_recording(tmp / "bag", [Move("zvd", 0.9), Move("jerk", 0.1)]).path
    run = subprocess.run([sys.executable, "-m", "flexaxis_planner.cli", "analyze", str(bag), "--out", str(tmp / "out"),
                          "--no-figures"], capture_output=True, text=True, timeout=180)
    assert run.returncode == 0, run.stderr
    return run.stdout, json.loads((tmp / "out" / "summary.json").read_text())


def test_summary_lists_every_topic_of_the_bag(analysed):
    _, data = analysed
    assert sorted(data["bag"]["topics"]) == sorted(TYPES)  # before: 5 of 6 (the encoder's, not analysed, missing)
    assert set(data["bag"]["analysed_topics"]) <= set(TYPES) and set(data["bag"]["message_counts"]) <= set(TYPES)


def test_summary_says_which_end_time_the_tables_print(analysed):
    stdout, data = analysed
    assert "the tables' T_f is duration_s" in data["times_rule"]  # before: no word on duration_s vs t_final_s
    rows = [line.split() for line in stdout.splitlines() if line[:1].isdigit()]
    header = next(line.split() for line in stdout.splitlines() if line.startswith("move"))
    for row, move in zip(rows, data["moves"]):
        assert float(row[header.index("T_f_s")]) == pytest.approx(move["duration_s"], rel=1e-3)  # 4 digits printed
        # t_final_s: the first setpoint at or after T_f, so later by less than one servo period
        assert 0.0 <= move["t_final_s"] - move["duration_s"] < PERIOD_NS / 1e9


def test_the_printed_table_says_a_shared_joint_and_case_once(analysed):
    stdout, _ = analysed
    lines = stdout.splitlines()
    assert lines[4] == "every move: joint x, case -"  # before: a joint and a case column repeated on every row
    header = lines[0].split()
    assert "joint" not in header and "case" not in header and header[:2] == ["move", "law"]


def test_the_learn_table_shows_the_floor_as_the_other_tables_do():
    from flexaxis_sim.analysis.figures import measurement_floor_m
    from flexaxis_sim.graph.demo_learn import MONITOR_BAND_M, convergence, learn_table

    floor_m = measurement_floor_m(MONITOR_BAND_M)
    rows = [{"law": "zv", "retune": "on", "move": k, "joint": "plus30", "residual_vibration_m": r}
            for k, r in ((1, 3e-4), (2, 4e-7), (3, 4e-7))]
    table = learn_table({"moves": rows, "convergence": convergence(rows)})
    (row,) = [line for line in table if line.startswith("| zv")]
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert 4e-7 < floor_m  # 0.0004 mm under the 0.002 mm floor
    assert cells[3:6] == ["0.3", f"< {floor_m * 1e3:.3g}", f"< {floor_m * 1e3:.3g}"]  # before: 0.0004


def test_a_band_asked_is_echoed_as_asked_and_the_judged_band_named():
    from flexaxis_sim.identify.recommend import recommend
    from flexaxis_sim.identify.report import format_recommendations

    rec = recommend("x", 7.3, 0.02, (6.5, 8.0))
    text = format_recommendations([rec])
    assert "6.5..8 Hz asked" in text  # before: band 6.5000..8.1000 Hz, as if asked so
    low, high = rec.band_hz  # symmetric about 7.3 Hz, covering both ends asked
    assert low == pytest.approx(6.5) and high == pytest.approx(8.1) and f"judged over {low:.6g}..{high:.6g} Hz" in text
