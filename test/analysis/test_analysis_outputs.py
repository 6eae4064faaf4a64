"""summary.json, report.md, the table and the figures of an analysis."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from analysis_bags import MONITOR_DATA, Move, write_recording

from flexaxis_sim.analysis.figures import figure_names, file_label, move_title, pick_moves
from flexaxis_sim.analysis.recompute import analyze_bag
from flexaxis_sim.analysis.report import NULL_RULE, format_table, json_safe, summary, write_outputs
from flexaxis_sim.graph.demo import format_case_table

MOVES = [
    Move("zvd", 0.9, case="nominal"),
    Move("zvd", 0.0, case="stiffness +30%"),
    Move("jerk", 0.9, case="nominal", next_after_s=0.4),  # preempted: NaN residual, never settles
    Move("jerk", 0.0, case="stiffness +30%", tamper={"residual_vibration_m": 1.0}),
]
CONFIG_KEYS = ("frequency_hz", "damping_ratio", "kv", "kfv", "distance_m", "max_velocity", "max_acceleration", "plant")
MOVE_KEYS = ("law", "case", "duration_s", "residual_vibration_m", "max_error_after_m", "cycle_time_s", "lost_setpoints",
             "identified_frequency_hz", "identified_damping_ratio", "move_id", "joint", "target_m", "distance_m",
             "settled", "preempted", "lost_encoder", "monitor", "matches_monitor")


def _strict_json(text: str):
    def refuse(constant: str):
        raise AssertionError(f"{constant} is not JSON")

    return json.loads(text, parse_constant=refuse)


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    root = tmp_path_factory.mktemp("outputs")
    analysis = analyze_bag(write_recording(root / "bag", MOVES).path)
    written = write_outputs(analysis, root / "out", config_overrides={"plant": "two_mass (3 cases)", "distance_m": 0.9,
                                                                     "extra_key": [1, 2]}, max_move_figures=3)
    return analysis, written


def test_summary_json_is_valid_json_with_the_schema(outputs):
    analysis, written = outputs
    data = _strict_json(Path(written["summary"]).read_text())
    assert all(key in data["config"] for key in CONFIG_KEYS)
    assert data["config"]["plant"] == "two_mass (3 cases)" and data["config"]["extra_key"] == [1, 2]
    assert data["config"]["kv"] == 14.0 and data["config"]["max_velocity"] == 2.0
    assert len(data["moves"]) == len(MOVES)
    for entry, move in zip(data["moves"], analysis.moves):
        assert all(key in entry for key in MOVE_KEYS), set(MOVE_KEYS) - set(entry)
        assert entry["law"] == move.law and entry["case"] == move.case
        assert entry["monitor"]["move_id"] == entry["move_id"]
    assert [m["matches_monitor"] for m in data["moves"]] == [True, True, True, False]
    assert data["moves"][3]["mismatches"] == ["residual_vibration_m"]
    assert data["monitor"]["compared"] == 4 and data["monitor"]["matching"] == 3
    assert data["null_rule"] == NULL_RULE and data["bag"]["complete"] is True


def test_non_finite_numbers_are_null_and_settled_tells_why(outputs):
    _, written = outputs
    preempted = _strict_json(Path(written["summary"]).read_text())["moves"][2]
    assert preempted["preempted"] is True and preempted["settled"] is False
    assert preempted["cycle_time_s"] is None and preempted["residual_vibration_m"] is None
    assert preempted["monitor"]["cycle_time_s"] is None


def test_by_law_and_case_groups_law_and_case(outputs):
    analysis, _ = outputs
    rows = summary(analysis)["by_law_and_case"]
    assert [(r["law"], r["case"], r["moves"]) for r in rows] == [
        ("zvd", "nominal", 1), ("zvd", "stiffness +30%", 1), ("jerk", "nominal", 1), ("jerk", "stiffness +30%", 1)]
    jerk_nominal = rows[2]
    assert jerk_nominal["settled"] == 0 and jerk_nominal["cycle_time_s"]["count"] == 0
    zvd = rows[0]
    value = analysis.moves[0].values["residual_vibration_m"]
    assert zvd["residual_vibration_m"] == {"mean": value, "min": value, "max": value, "count": 1}


def test_report_and_table_name_the_moves_and_the_disagreement(outputs):
    analysis, written = outputs
    report = Path(written["report"]).read_text()
    assert "3 of 4 reported joint moves agree" in report
    assert "residual_vibration_m: recomputed" in report and re.search(r"reported 1$", report, re.MULTILINE)
    for path in [written["by_law"], *written["moves"]]:
        assert f"]({Path(path).relative_to(Path(written['report']).parent).as_posix()})" in report
    table = format_table(analysis)
    lines = table.splitlines()
    assert lines[-1] == "every move: joint x"  # one joint: said once, not on every row
    assert len(lines) == 3 + len(MOVES)
    assert lines[-2].split()[:2] == ["4", "jerk"] and "NO (1)" in lines[-2]
    assert Path(written["table"]).read_text().strip() == table


def test_figures_are_pngs_and_bounded(outputs):
    analysis, written = outputs
    assert len(written["moves"]) == 3
    for path in [written["by_law"], *written["moves"]]:
        assert Path(path).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    chosen = pick_moves(analysis.moves, 3)
    # the first move of each (law, case) comes first; move 3 (preempted) has samples, so it counts too
    assert [(m.law, m.case) for m in chosen] == [("zvd", "nominal"), ("zvd", "stiffness +30%"), ("jerk", "nominal")]
    assert pick_moves(analysis.moves, 0) == []
    assert len(pick_moves(analysis.moves, 100)) == len(MOVES)


def test_outputs_without_figures_and_bad_limits(outputs, tmp_path):
    analysis, _ = outputs
    written = write_outputs(analysis, tmp_path / "plain", figures=False)
    assert not (tmp_path / "plain" / "figures").exists() and "by_law" not in written
    assert "## Figures" not in Path(written["report"]).read_text()
    with pytest.raises(ValueError, match="max_move_figures must be"):
        write_outputs(analysis, tmp_path / "x", max_move_figures=-1)


def test_a_bag_without_moves_gives_empty_outputs(tmp_path):
    rec = write_recording(tmp_path / "idle", [], monitor_data=MONITOR_DATA)
    analysis = analyze_bag(rec.path)
    assert analysis.moves == [] and analysis.complete
    written = write_outputs(analysis, tmp_path / "out")
    data = _strict_json(Path(written["summary"]).read_text())
    assert data["moves"] == [] and data["config"]["distance_m"] is None and data["config"]["frequency_hz"] is None
    assert written["by_law"] is None and written["moves"] == []
    assert format_table(analysis) == "no moves found"


def test_figure_names_are_safe_file_names():
    assert file_label("stiffness-30%") == "stiffness-30pct" and file_label("stiffness+30%") == "stiffness+30pct"
    assert file_label("a b/c") == "a_b_c" and file_label("") == "_"


def test_figures_are_named_by_law_and_case_and_titled_once(outputs):
    analysis, written = outputs
    assert [Path(p).name for p in written["moves"]] == ["zvd_nominal_x.png", "zvd_stiffness_+30pct_x.png",
                                                       "jerk_nominal_x.png"]
    twice = [analysis.moves[0], analysis.moves[0]]
    assert figure_names(twice) == ["zvd_nominal_x.png", "zvd_nominal_x_move1.png"]
    title = move_title(analysis.moves[1], 2e-4)
    assert title.startswith("zvd, stiffness +30%, x (move 2): residual ") and title.count("stiffness") == 1
    assert "not settled" in move_title(analysis.moves[2], 2e-4) and "not measured" in move_title(analysis.moves[2], 2e-4)
    residual = analysis.moves[1].values["residual_vibration_m"]
    assert f"below the floor ({2 * residual * 1e3:.3g} mm)" in move_title(analysis.moves[1], 200 * residual)


def test_report_by_law_is_a_mean_over_the_cases_and_names_its_reference(tmp_path):
    moves = [Move("bangbang", 0.9, case="a", amplitude_m=2e-3), Move("bangbang", 0.0, case="b", amplitude_m=1e-3),
             Move("zv", 0.9, case="a", amplitude_m=1e-4, duration_s=0.9), Move("zv", 0.0, case="b", amplitude_m=0.0)]
    analysis = analyze_bag(write_recording(tmp_path / "bag", moves).path)
    written = write_outputs(analysis, tmp_path / "out", figures=False)
    data = _strict_json(Path(written["summary"]).read_text())
    values = {(m.law, m.case): m.values for m in analysis.moves}
    zv = next(r for r in data["by_law"] if r["law"] == "zv")
    residuals = [values["zv", c]["residual_vibration_m"] for c in "ab"]
    assert zv["moves"] == 2 and zv["cases"] == ["a", "b"]
    assert zv["residual_vibration_m"]["mean"] == pytest.approx(sum(residuals) / 2)
    assert zv["residual_vibration_m"]["mean"] < zv["residual_vibration_m"]["max"]
    cycles = {k: v["cycle_time_s"] for k, v in values.items()}
    expected = 100 * (cycles["zv", "a"] + cycles["zv", "b"]) / (cycles["bangbang", "a"] + cycles["bangbang", "b"])
    assert zv["cycle_time_percent_of_bangbang"] == pytest.approx(expected)
    report = Path(written["report"]).read_text()
    law_table = report.split("## By law", 1)[1].split("## Moves by law", 1)[0]
    assert "% of bang-bang" in law_table and f"| {expected:.0f} % |" in law_table
    assert "< 0.002 |" in report  # zv on case b does not vibrate: below the floor, not 1e-9 mm
    for section in report.split("### ")[1:]:
        header = section.splitlines()[2]
        columns = [c.strip() for c in header.strip("|").split("|")]
        assert len(columns) == len(set(columns)) and "law" not in columns


def test_no_number_in_the_report_is_unrounded(outputs):
    _, written = outputs
    report = Path(written["report"]).read_text()
    long_numbers = re.findall(r"\d+\.\d{7,}", report)
    assert not long_numbers, long_numbers[:5]


def test_demo_table_columns_line_up_with_their_headers():
    moves = [{"law": law, "case": case, "duration_s": 1.0416, "residual_vibration_m": 1.2e-4, "cycle_time_s": 1.5,
              "lost_setpoints": 0} for law in ("bangbang", "zv") for case in ("nominal", "stiffness-30%")]
    moves.append({"law": "ei", "case": "nominal", "duration_s": 1.1, "residual_vibration_m": None,
                  "cycle_time_s": None, "lost_setpoints": 3})
    lines = format_case_table(moves, ["nominal", "stiffness-30%"]).splitlines()
    bars = {tuple(i for i, ch in enumerate(line) if ch == "|") for line in lines if "|" in line}
    assert len(bars) == 1  # every row's separators sit where the header's do
    (positions,) = bars
    head = lines[0]
    for start, end, case in zip(positions, [*positions[1:], len(lines[1])], ["nominal", "stiffness-30%"]):
        group = head[start + 1 : end]
        assert group.strip() == case and abs(len(group) - len(group.lstrip()) - (len(group) - len(group.rstrip()))) <= 1
    assert all(len(line) == len(lines[1]) for line in lines[3:] if line.startswith(("bangbang", "zv")))


def test_json_safe_turns_every_number_into_json():
    value = {"a": np.float64("nan"), "b": [np.int64(3), math.inf, -math.inf], "c": (np.bool_(True), Path("/x")),
             "d": np.array([1.0, np.nan]), 4: "four"}
    safe = json_safe(value)
    assert safe == {"a": None, "b": [3, None, None], "c": [True, "/x"], "d": [1.0, None], "4": "four"}
    json.dumps(safe, allow_nan=False)


def test_demo_window_grows_only_for_a_move_that_needed_more():
    """Reports as on the wire (text): a settled move or a preempted one never asks for a longer window."""
    from flexaxis_sim.graph.demo import window_needed_s

    settled = {"settled": "True", "settle_window_needed_s": "3.302", "preempted": "False"}
    truncated = {"settled": "False", "settle_window_needed_s": "5.2", "preempted": "False"}
    preempted = {"settled": "False", "settle_window_needed_s": "9.0", "preempted": "True"}
    assert window_needed_s([settled, preempted], 5.0) is None
    assert window_needed_s([settled, truncated, preempted], 5.0) == pytest.approx(5.2)
    assert window_needed_s([truncated], 6.0) is None  # it fits a 6 s window: no rerun


def test_the_bound_lies_between_bang_bang_and_zv():
    """The paper's move: no zero-vibration move beats bang-bang (D/v + v/a) and ZV (+ half a period) is one."""
    from flexaxis_sim.analysis.bound import zero_vibration_bound_s

    bound = zero_vibration_bound_s(0.9, 2.0, 4.0, None, 9.8, 0.0132)
    bang = 0.9 / 2.0 + 2.0 / 4.0
    assert bang < bound < bang + 0.5 / (9.8 * math.sqrt(1 - 0.0132**2))
    assert zero_vibration_bound_s(0.9, 2.0, 4.0, 0.0, 9.8, 0.0132) == bound  # max_jerk 0: no jerk limit
    assert math.isnan(zero_vibration_bound_s(0.9, 2.0, 4.0, None, math.nan, 0.0132))  # no mode, no bound


def test_band_residual_of_a_recorded_move_reads_the_setpoints_at_their_last_step():
    """The report's band column: the rest recorded after the move must not decay the residual (it is read at the
    last setpoint that moves), and a lost setpoint counts as the previous one held (what the axis ran)."""
    from types import SimpleNamespace

    from flexaxis_planner.band_residual import held_residual
    from flexaxis_planner.laws import plan
    from flexaxis_planner.machine import Limits, Mode
    from flexaxis_sim.analysis.bound import band_residual_of
    from flexaxis_sim.analysis.samples import MoveSamples

    x = plan("zv", 0.0, 0.9, Limits(2.0, 4.0), Mode(9.8, 0.0132), 1e-3).position
    grid = np.linspace(9.8 * 0.8, 9.8 * 1.2, 241)
    expected = float(np.max(held_residual(x, 1e-3, grid, 0.0132, 4.0)))
    rest = np.concatenate([x, np.full(3000, x[-1])])
    t = np.arange(rest.size) * 1e-3

    def move(t, ref):
        return SimpleNamespace(move=SimpleNamespace(frequency_hz=9.8, damping_ratio=0.0132),
                               limit=lambda name: 4.0, samples=MoveSamples(t, ref, ref))

    assert band_residual_of(move(t, rest)) == pytest.approx(expected, rel=1e-12)
    assert expected == pytest.approx(0.761, abs=2e-3)  # ZV's over ±20 % (the table)
    keep = np.ones(rest.size, bool)
    keep[400] = False  # lost: sample 399 held for two periods
    held = rest.copy()
    held[400] = held[399]
    assert band_residual_of(move(t[keep], rest[keep])) == pytest.approx(
        float(np.max(held_residual(held[:x.size], 1e-3, grid, 0.0132, 4.0))), rel=1e-12)
