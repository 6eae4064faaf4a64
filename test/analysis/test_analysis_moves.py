"""analyze_bag on synthetic recordings: moves, metrics, the check against the monitor, settings."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest
from analysis_bags import (
    BAND_M,
    DT,
    ENCODER,
    KFV,
    KV,
    LOAD,
    MONITOR_DATA,
    REPORT,
    SETPOINT,
    SETTLE_S,
    STATUS,
    Move,
    residual_error,
    signals,
    write_recording,
)

from flexaxis_msgs_py.moves import REPORT_KEYS, parse_report_values
from flexaxis_sim.analysis.compare import compare_values
from flexaxis_sim.analysis.recompute import analyze_bag
from flexaxis_sim.analysis.results import most_common
from flexaxis_sim.analysis.settings import MONITOR_DEFAULTS
from flexaxis_sim.bag.topics import NoFlexaxisTopicsError, find_topics
from flexaxis_sim.bag.writer import BagWriter
from flexaxis_sim.measure.move_tracker import measure_move

MOVES = [
    Move("zvd", 0.9),
    Move("jerk", 0.2, case="stiffness -30%", drop_measured=(5, 6, 7, 500)),
    Move("ei", 0.5, next_after_s=0.5),  # preempted by the next move
    Move("sine", 0.1, amplitude_m=5e-5, damping_ratio=0.0132, tamper={"cycle_time_s": 1.0}),
]


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    return write_recording(tmp_path_factory.mktemp("moves") / "bag", MOVES)


@pytest.fixture(scope="module")
def analysis(recording):
    return analyze_bag(recording.path)


def test_every_move_is_recomputed_with_the_monitor_numbers(recording, analysis):
    assert analysis.complete and analysis.notes == []
    assert [(m.values["move_id"], m.joint) for m in analysis.moves] == [(r.values["move_id"], r.joint) for r in recording.results]
    for move, result in zip(analysis.moves, recording.results):
        assert compare_values(move.values, result.values) == (), move.values["move_id"]


def test_residual_mode_and_cycle_time_follow_the_synthetic_signal(analysis):
    """The error after T_f is A exp(-zeta w tau) cos(w_d tau): residual A, mode (f, zeta), envelope settling."""
    for move, spec in zip(analysis.moves[:2], MOVES[:2]):
        values = move.values
        assert values["residual_vibration_m"] == pytest.approx(spec.amplitude_m, rel=1e-6)
        assert values["identified_frequency_hz"] == pytest.approx(spec.frequency_hz, rel=1e-6)
        assert values["identified_damping_ratio"] == pytest.approx(spec.damping_ratio, rel=1e-5)
        assert values["max_error_after_m"] == pytest.approx(spec.amplitude_m, rel=1e-9)
        sigma = spec.damping_ratio * 2 * math.pi * spec.frequency_hz
        envelope_in_band = spec.duration_s + math.log(spec.amplitude_m / BAND_M) / sigma
        half_period = 0.5 / (spec.frequency_hz * math.sqrt(1 - spec.damping_ratio**2))
        assert envelope_in_band - half_period - 2 * DT <= values["cycle_time_s"] <= envelope_in_band + DT
        assert values["settled"] is True and values["preempted"] is False


def test_distances_are_target_minus_first_setpoint(analysis):
    starts = [0.0, 0.9, 0.2]
    for move, spec, start in zip(analysis.moves, MOVES, starts):
        assert move.distance_m == pytest.approx(abs(spec.target - start), abs=1e-15)
    reference, _ = signals(MOVES[2], 0.2, round(0.5 / DT))
    assert analysis.moves[3].distance_m == pytest.approx(abs(0.1 - reference[-1]), abs=1e-15)


def test_lost_samples_and_preemption_are_counted(analysis):
    jerk, ei = analysis.moves[1], analysis.moves[2]
    assert jerk.values["lost_encoder"] == 4 and jerk.values["lost_setpoints"] == 0
    assert ei.values["preempted"] is True
    # cut after 0.5 s: only what was sent before the next move is expected of it (issue 16, item 9)
    assert ei.values["lost_setpoints"] == 0 and ei.values["lost_encoder"] == 0


def test_monitor_reports_are_matched_and_a_wrong_one_is_named(analysis):
    assert [m.matches_monitor for m in analysis.moves] == [True, True, True, False]
    assert analysis.moves[3].mismatches == ("cycle_time_s",)
    assert analysis.moves[3].monitor["cycle_time_s"] == 1.0
    assert analysis.unmatched_reports == []


def test_samples_for_figures_are_the_move_window(analysis):
    zvd = analysis.moves[0]
    window = round((MOVES[0].duration_s + SETTLE_S) / DT) + 1
    assert zvd.samples.t.size == window
    assert np.allclose(zvd.samples.t, np.arange(window) * DT, atol=1e-12)
    reference, position = signals(MOVES[0], 0.0, window)
    assert np.array_equal(zvd.samples.reference, reference) and np.array_equal(zvd.samples.position, position)
    jerk = analysis.moves[1]
    assert jerk.samples.t.size == window - 4  # only stamps both streams hold
    ei = analysis.moves[2]
    assert ei.samples.t[-1] < 0.5  # cut where the next move starts


def test_settings_come_from_the_bag_and_stream_counts_match_the_recorded_ones(analysis):
    assert analysis.settings == {
        "settle_s": SETTLE_S, "band_m": BAND_M, "kv": KV,
        "measure": "load", "pacing": "lockstep", "servo_rate_hz": 1000.0, "feedback_topic": "", "joints": [""],
    }
    assert analysis.plant == "two_mass"
    counts = analysis.streams["measured"]["recomputed"]
    assert counts["lost"] == 4 and counts["duplicates"] == 0


def test_config_states_the_run(analysis):
    config = analysis.config
    assert config["frequency_hz"] == 9.8 and config["damping_ratio"] == 0.0132
    assert config["kv"] == KV and config["kfv"] == KFV
    assert config["max_velocity"] == 2.0 and config["max_acceleration"] == 4.0 and config["max_jerk"] == 100.0
    assert config["plant"] == "two_mass"
    assert config["distance_m"] == 0.9  # 0.9, 0.7, 0.3, 0.32...: each once, the first wins
    assert config["laws"] == ["zvd", "jerk", "ei", "sine"]
    assert config["cases"] == ["", "stiffness -30%"]


def test_overridden_settings_change_the_numbers_and_the_check_says_so(recording):
    longer = analyze_bag(recording.path, settle_s=SETTLE_S + 0.5)
    assert longer.settings["settle_s"] == SETTLE_S + 0.5
    # the ei move, preempted in the recording, ends at the next move whatever settle_s is: it alone still matches
    assert [m.matches_monitor for m in longer.moves] == [False, False, True, False]
    assert all(m.mismatches for m in longer.moves[:2])  # now cut by the next move: metrics differ, losses not
    wider = analyze_bag(recording.path, band_m=1e-3)
    assert wider.moves[0].values["cycle_time_s"] < recording.results[0].values["cycle_time_s"]
    with pytest.raises(ValueError, match="settle_s must be"):
        analyze_bag(recording.path, settle_s=-1.0)
    with pytest.raises(ValueError, match="measure must be"):
        analyze_bag(recording.path, measure="torque")


def test_single_file_and_split_bags_give_the_same_moves(recording, analysis, tmp_path):
    single = analyze_bag(recording.path / "bag_0.mcap")  # settings from the metadata.yaml beside it
    assert single.complete and single.settings == analysis.settings
    alone = tmp_path / "alone.mcap"
    shutil.copy(recording.path / "bag_0.mcap", alone)  # settings from the file's own metadata record
    split = write_recording(tmp_path / "split", MOVES, writer_options={"max_bytes": 40_000, "chunk_size": 8_000})
    assert len(list((tmp_path / "split").glob("*.mcap"))) > 3
    for other in (single, analyze_bag(alone), analyze_bag(split.path)):
        assert other.settings == analysis.settings
        assert len(other.moves) == len(analysis.moves)
        assert all(compare_values(a.values, b.values) == () for a, b in zip(other.moves, analysis.moves))
        assert [m.matches_monitor for m in other.moves] == [True, True, True, False]


def test_missing_settings_fall_back_to_the_monitor_defaults(tmp_path):
    bare = write_recording(tmp_path / "bare", MOVES[:1], monitor_data={})
    result = analyze_bag(bare.path)
    assert result.settings["settle_s"] == MONITOR_DEFAULTS["settle_s"]
    assert any("monitor.settle_s" in note for note in result.notes)
    window = round((MOVES[0].duration_s + MONITOR_DEFAULTS["settle_s"]) / DT) + 1
    assert result.moves[0].samples.t.size == window  # cut with the default window, not the 2.5 s one


def test_monitor_defaults_are_the_monitor_node_parameter_defaults():
    from flexaxis_sim.nodes.monitor_params import MONITOR_PARAMS

    defaults = {p.name: p.default for p in MONITOR_PARAMS}
    assert {k: defaults[k] for k in MONITOR_DEFAULTS} == MONITOR_DEFAULTS


def test_a_bag_without_settings_is_measured_with_the_monitor_table_defaults(tmp_path):
    """Every setting the monitor records falls back to its parameter table's default, and only those."""
    from flexaxis_sim.analysis.settings import SILENT_DEFAULTS, TRACKER_SETTINGS
    from flexaxis_sim.nodes.monitor_params import MONITOR_PARAMS, RECORDED_SETTINGS

    table = {p.name: p.default for p in MONITOR_PARAMS}
    expected = {name: table[name] for name in RECORDED_SETTINGS}
    assert sorted(TRACKER_SETTINGS) == sorted(RECORDED_SETTINGS)
    assert MONITOR_DEFAULTS == expected
    result = analyze_bag(write_recording(tmp_path / "bare", MOVES[:1], monitor_data={}).path)
    assert result.settings == expected
    for name in set(RECORDED_SETTINGS) - SILENT_DEFAULTS:
        assert f"the bag does not record monitor.{name}; using the monitor default {table[name]!r}" in result.notes
    assert not any(f"monitor.{name}" in note for note in result.notes for name in SILENT_DEFAULTS)  # an older bag


def test_an_older_bag_that_records_kfv_still_analyses_and_kfv_changes_no_metric(tmp_path):
    """``monitor.kfv`` (an older monitor's) is the plant's for the config; the metrics never depended on it."""
    full = analyze_bag(write_recording(tmp_path / "kfv1", MOVES[:2]).path)
    none = analyze_bag(write_recording(tmp_path / "kfv0", MOVES[:2], monitor_data={**MONITOR_DATA, "monitor.kfv": "0.0"}).path)
    assert [m.values for m in full.moves] == [m.values for m in none.moves]
    assert all(m.matches_monitor for m in full.moves + none.moves)
    assert (full.config["kfv"], none.config["kfv"]) == (1.0, 0.0)
    assert "kfv" not in full.settings


def test_encoder_measurement_reads_joint_states(tmp_path):
    rec = write_recording(tmp_path / "enc", MOVES[:1], monitor_data={**MONITOR_DATA, "monitor.measure": "encoder"})
    result = analyze_bag(rec.path)
    assert result.topics.measured == ENCODER and result.topics.setpoint == SETPOINT
    (move,) = result.moves  # the synthetic bag declares joint_states but holds none: nothing measured
    window = round((MOVES[0].duration_s + SETTLE_S) / DT) + 1
    assert move.values["lost_encoder"] == window and move.values["lost_setpoints"] == 0
    assert math.isnan(move.values["residual_vibration_m"]) and move.values["settled"] is False
    assert move.matches_monitor is False and "lost_encoder" in move.mismatches


def _copy_without(source, destination, skip):
    """Copy a bag, leaving out the messages for which ``skip(message, seen)`` is true (seen: count per topic)."""
    from collections import Counter

    from flexaxis_sim.bag.reader import open_bag

    seen: Counter[str] = Counter()
    with BagWriter(destination, custom_data=MONITOR_DATA) as writer:
        for message in open_bag(source):
            seen[message.topic] += 1
            if message.topic not in writer.message_counts:
                writer.add_topic(message.topic, message.type_name)
            if not skip(message, seen):
                writer.write(message.topic, message.data, message.log_time_ns)
    return destination


def test_a_move_without_report_and_a_report_without_move(tmp_path):
    source = write_recording(tmp_path / "bag", MOVES[:2]).path
    no_report = analyze_bag(_copy_without(source, tmp_path / "a", lambda m, seen: m.topic == REPORT and seen[REPORT] == 2))
    assert [m.matches_monitor for m in no_report.moves] == [True, None]
    assert no_report.unmatched_reports == []
    no_event = analyze_bag(_copy_without(source, tmp_path / "b", lambda m, seen: m.topic == STATUS and seen[STATUS] == 2))
    assert [m.values["move_id"] for m in no_event.moves] == [1]
    assert [(r["move_id"], r["joint"]) for r in no_event.unmatched_reports] == [(2, "x")]


def test_moves_of_several_joints_are_measured_per_joint(tmp_path):
    rec = write_recording(tmp_path / "xyz", MOVES[:2], joints=("x", "y", "z"))
    result = analyze_bag(rec.path)
    assert [(m.values["move_id"], m.joint) for m in result.moves] == [(i, j) for i in (1, 2) for j in "xyz"]
    assert all(m.matches_monitor for m in result.moves)
    for move in result.moves[:3]:
        scale = "xyz".index(move.joint) + 1
        assert move.values["residual_vibration_m"] == pytest.approx(MOVES[0].amplitude_m * scale, rel=1e-6)
        assert move.case == move.joint  # unlabelled moves of several joints take the joint as their case
        assert move.distance_m == pytest.approx(0.9, abs=1e-15)
    assert result.moves[4].samples.position.size == result.moves[4].samples.t.size


def test_find_topics_picks_the_monitor_namespace():
    names = ["/a/flexaxis/setpoint", "/b/flexaxis/setpoint", "/b/flexaxis/move_report", "/b/flexaxis/load_states",
             "/b/flexaxis/joint_states", "/b/flexaxis/planner_status", "/a/flexaxis/planner_status"]
    topics = find_topics(names)
    assert topics.namespace == "/b/" and topics.setpoint == "/b/flexaxis/setpoint"
    assert find_topics(names, "encoder").measured == "/b/flexaxis/joint_states"
    assert find_topics([SETPOINT, LOAD]).planner_status is None
    with pytest.raises(NoFlexaxisTopicsError, match="not a flexaxis recording"):
        find_topics(["/chatter", "/rosout"])
    with pytest.raises(ValueError, match="measure must be"):
        find_topics(names, "motor")


def test_report_values_parse_to_python_types_and_compare_with_tolerance():
    parsed = parse_report_values({"move_id": "3", "settled": "true", "preempted": "false", "law": "zvd",
                                  "residual_vibration_m": "nan", "cycle_time_s": "inf", "target_m": "0.9"})
    assert parsed["move_id"] == 3 and parsed["settled"] is True and parsed["preempted"] is False
    assert math.isnan(parsed["residual_vibration_m"]) and parsed["cycle_time_s"] == math.inf
    base = {"a": 1.0, "b": math.nan, "c": math.inf, "d": "zvd", "e": True}
    assert compare_values(base, dict(base), keys=tuple(base)) == ()
    assert compare_values(base, {**base, "a": 1.0 + 2e-9}, keys=tuple(base)) == ("a",)
    assert compare_values(base, {**base, "a": 1.0 + 5e-10}, keys=tuple(base)) == ()
    assert compare_values(base, {**base, "b": 0.0, "e": False}, keys=tuple(base)) == ("b", "e")
    assert compare_values(base, {k: v for k, v in base.items() if k != "c"}, keys=tuple(base)) == ("c",)
    assert set(REPORT_KEYS) >= {"residual_vibration_m", "cycle_time_s", "lost_setpoints"}


def test_most_common():
    assert most_common([]) is None
    assert most_common([1.0, 2.0, 2.0]) == 2.0
    assert most_common([3.0, 1.0]) == 3.0
    assert math.isnan(most_common([math.nan, math.nan, 1.0]))


def test_measure_move_reference_agrees_with_the_closed_form_residual():
    """The synthetic oscillation through measure_move directly (no bag): the helper's premise."""
    spec = MOVES[0]
    n = round((spec.duration_s + SETTLE_S) / DT) + 1
    reference, position = signals(spec, 0.0, n)
    t = np.arange(n) * DT
    tau = t[t >= spec.duration_s - 1e-12] - spec.duration_s
    assert np.allclose((reference - position)[-tau.size:], residual_error(tau, spec), atol=1e-15)
    from flexaxis_msgs_py.moves import MoveStart

    move = MoveStart(1, "zvd", 0, spec.duration_s, ("x",), np.array([spec.target]), frequency_hz=9.8, damping_ratio=0.0132)
    values = measure_move(t, reference, position, move, 0, BAND_M, KV)
    assert values["residual_vibration_m"] == pytest.approx(spec.amplitude_m, rel=1e-6)
