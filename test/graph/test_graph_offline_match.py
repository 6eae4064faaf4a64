"""A move through the ROS graph gives the numbers of the offline library."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexaxis_msgs_py.moves import MoveStart
from flexaxis_planner.laws import plan
from flexaxis_planner.machine import Limits, Mode
from flexaxis_sim.measure.move_tracker import measure_move
from flexaxis_sim.plant import TwoMassAxis

pytestmark = pytest.mark.graph

DT = 1e-3
SETTLE_S = 1.0


def offline_report(law: str, distance: float, options: dict) -> dict:
    """The library's answer: plan, simulate the two-mass axis, measure over the monitor's window."""
    traj = plan(law, 0.0, distance, Limits(2.0, 4.0, 100.0), Mode(9.8, 0.0132), DT, **options)
    n = round((traj.duration_s + SETTLE_S) / DT) + 1
    hold = n - traj.t.size  # the planner holds the target after T_f
    position = np.concatenate([np.ravel(traj.position), np.full(hold, distance)])
    velocity = np.concatenate([np.ravel(traj.velocity), np.zeros(hold)])
    acceleration = np.concatenate([np.ravel(traj.acceleration), np.zeros(hold)])
    t = np.arange(n) * DT
    reference = type("Ref", (), {"position": position, "velocity": velocity, "acceleration": acceleration})
    load = TwoMassAxis().simulate(reference, DT, output="load")  # the monitor measures the load
    move = MoveStart(1, law, 0, traj.duration_s, ("x",), np.array([distance]), frequency_hz=9.8, damping_ratio=0.0132)
    metrics = measure_move(t, position, load, move, 0, 2e-4, kv=14.0)
    return {"duration_s": traj.duration_s, **metrics}


@pytest.mark.parametrize("law", ["zvd", "jerk"])
def test_lockstep_move_matches_offline_library(start_graph, law):
    _, client = start_graph(
        {
            "/**": {"pacing": "lockstep"},
            "planner": {"law": law},
            "monitor": {"settle_s": SETTLE_S},
        }
    )
    move = client.send_goal(["x"], [0.9])
    (report,) = client.wait_report(move, timeout_s=60)
    expected = offline_report(law, 0.9, {"jerk_multiple": 1} if law == "jerk" else {})
    assert math.isclose(move.duration_s, expected["duration_s"], rel_tol=0, abs_tol=1e-12)
    assert int(report.number("lost_setpoints")) == 0 and int(report.number("lost_encoder")) == 0
    for key in ("residual_vibration_m", "max_error_after_m", "cycle_time_s"):
        assert math.isclose(report.number(key), float(expected[key]), rel_tol=1e-9, abs_tol=1e-12), key


def test_realtime_move_matches_offline_library_closely(start_graph):
    """Realtime pacing: the same samples, unless the best-effort monitor dropped a few."""
    _, client = start_graph({"/**": {"pacing": "realtime"}, "planner": {"law": "zvd"}, "monitor": {"settle_s": SETTLE_S}})
    move = client.send_goal(["x"], [0.9])
    (report,) = client.wait_report(move, timeout_s=60)
    expected = offline_report("zvd", 0.9, {})
    window = round((expected["duration_s"] + SETTLE_S) / DT) + 1
    assert int(report.number("lost_setpoints")) + int(report.number("lost_encoder")) <= 0.01 * window
    assert math.isclose(report.number("cycle_time_s"), expected["cycle_time_s"], abs_tol=2 * DT)
    assert math.isclose(report.number("residual_vibration_m"), expected["residual_vibration_m"], rel_tol=0.05, abs_tol=2e-7)
    assert math.isclose(report.number("max_error_after_m"), expected["max_error_after_m"], rel_tol=0.05, abs_tol=1e-6)
