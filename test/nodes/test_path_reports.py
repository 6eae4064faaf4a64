"""A timed path is one move for the monitor (issue 29, items 3 and 6): its move_started event carries the path
deviation and the time the filter added, the report of each joint carries its share, the residual is measured
after the shaped path ends, and an analysis compares the path values like the others."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexaxis_msgs_py.convert import EncoderSample, Setpoint
from flexaxis_msgs_py.moves import (
    PATH_REPORT_KEYS,
    MoveStart,
    move_start_from_report,
    path_extra_values,
    path_report_values,
)
from flexaxis_planner.bases.timed_path import PathPoints
from flexaxis_planner.ros.planner_params import PLANNER_PARAMS, build_streamer
from flexaxis_sim.analysis.compare import compare_values
from flexaxis_sim.measure.move_tracker import MoveTracker
from flexaxis_sim.plant import ReducedModel

PERIOD_NS = 1_000_000
T0 = 7_000_000_000
DEFAULTS = {p.name: p.default for p in PLANNER_PARAMS}
VIA = PathPoints(np.array([0.5, 1.2, 1.9, 2.5]), np.array([[0.1, 0.2], [0.4, 0.35], [0.7, 0.2], [0.7, 0.05]]),
                 np.array([[0.2, 0.2], [0.4, 0.0], [0.2, -0.25], [0.0, 0.0]]))


def planned_path(law: str = "zvd"):
    streamer = build_streamer({**DEFAULTS, "law": law, "joints": ["x", "y"], "initial_position": [0.0, 0.0]})
    info = streamer.set_path(VIA)
    values = info.metadata["timed_path"]
    out = []
    while streamer.is_moving:
        out.append(np.stack(streamer.step()))
    return info, values, np.array(out)


def event_of(info, values) -> MoveStart:
    extra = path_extra_values(values["points"], values["deviation_m"], values["deviation_joint_space_m"],
                              max(values["points_passed_m"]), values["added_s"], values["mean_delay_s"])
    move = MoveStart(3, "zvd", T0, info.duration_s, ("x", "y"), VIA.positions[-1], frequency_hz=9.8,
                     damping_ratio=0.0132, extra=extra)
    back = move_start_from_report(move.to_report())  # through the event's text values
    assert back is not None
    return back


def test_the_event_carries_the_path_values_and_each_joint_s_report_its_share():
    info, values, samples = planned_path()
    move = event_of(info, values)
    for j in range(2):
        report = path_report_values(move, j)
        assert set(report) == set(PATH_REPORT_KEYS)
        assert report["path_deviation_m"] == values["deviation_m"][j]  # repr round trip: exact
        assert report["path_deviation_joint_space_m"] == values["deviation_joint_space_m"]
        assert report["path_added_s"] == values["added_s"]
    point_move = MoveStart(4, "zvd", T0, 1.0, ("x",), np.array([0.5]))
    assert path_report_values(point_move, 0) == {}


def test_the_monitor_measures_a_timed_path_as_one_move_and_reports_its_deviation():
    info, values, samples = planned_path()
    settle = 1500
    reference = np.concatenate([samples[:, 0], np.repeat(samples[-1:, 0], settle, axis=0)])
    measured = np.stack([ReducedModel(9.8, 0.0132, 14.0, 1.0).simulate(reference[:, j], 1e-3) for j in range(2)], axis=1)
    move = event_of(info, values)
    tracker = MoveTracker(PERIOD_NS, settle_s=1.2)
    results = tracker.start(move)
    for k in range(reference.shape[0]):
        stamp = T0 + k * PERIOD_NS
        results += tracker.add_setpoint(Setpoint(stamp, ("x", "y"), reference[k], np.zeros(2), np.zeros(2)))
        results += tracker.add_encoder(EncoderSample(stamp, ("x", "y"), measured[k]))
    results += tracker.finish()
    assert [r.joint for r in results] == ["x", "y"]
    for j, result in enumerate(results):
        assert result.values["path_deviation_m"] == values["deviation_m"][j]
        assert result.values["path_added_s"] == values["added_s"]
        assert result.values["duration_s"] == info.duration_s  # the move ends when the shaped path does
        assert math.isfinite(result.values["residual_vibration_m"]) and not result.values["preempted"]


def test_an_analysis_compares_the_path_values_where_either_side_has_them():
    recomputed = {"move_id": 1, "path_deviation_m": 0.01, "path_deviation_joint_space_m": 0.012, "path_added_s": 0.1}
    assert compare_values(recomputed, dict(recomputed), keys=("move_id",)) == ()
    assert compare_values(recomputed, {**recomputed, "path_deviation_m": 0.02}, keys=("move_id",)) == ("path_deviation_m",)
    missing = {k: v for k, v in recomputed.items() if k != "path_added_s"}
    assert compare_values(recomputed, missing, keys=("move_id",)) == ("path_added_s",)
    assert compare_values({"move_id": 1}, {"move_id": 1}, keys=("move_id",)) == ()  # a point move: none compared
