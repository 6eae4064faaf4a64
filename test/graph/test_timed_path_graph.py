"""A timed path through the real graph (issue 29): planner, axis and monitor as processes, lockstep pacing.

One graph: a multi-point goal whose times do not increase is refused with the rule, a path out of stroke is
refused naming its point, then a path with three via points, shaped with ZVD, is announced with its path
deviation, measured by the monitor as one move (its report carries the deviation) and recorded as setpoints
equal, sample for sample, to the offline shaped path; ``analyze`` recomputes its report from the bag."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from flexaxis_msgs_py.cdr import decode_setpoint
from flexaxis_msgs_py.convert import PathGoal
from flexaxis_msgs_py.path_bounds import PATH_RULE
from flexaxis_planner.bases.timed_path import shape_path, timed_path
from flexaxis_planner.filters.shapers import make_shaper
from flexaxis_sim.analysis import analyze_bag
from flexaxis_sim.graph.client import GoalRejected

pytestmark = pytest.mark.graph

DT = 1e-3
F_HZ, ZETA = 9.8, 0.0132  # the shipped parameter file's mode
VIA = PathGoal(("x",), np.array([0.5, 1.1, 1.7, 2.4]), np.array([[0.2], [0.5], [0.35], [0.6]]),
               np.array([[0.5], [0.0], [0.0], [0.0]]))
"""Out to 0.2 m, on to 0.5 m, back to 0.35 m (the three via points), then to 0.6 m at rest: cubic."""


def test_a_timed_path_through_the_graph_is_the_offline_shaped_path(flexaxis_graph):
    running = flexaxis_graph({"/**": {"pacing": "lockstep"}, "planner": {"law": "zvd"}, "monitor": {"settle_s": 1.0}})
    client = running.client

    untimed = JointTrajectory(joint_names=["x"])
    untimed.points = [JointTrajectoryPoint(positions=[0.3]), JointTrajectoryPoint(positions=[0.6])]
    untimed.points[0].time_from_start.sec = 1  # the second point has no time: not increasing
    with pytest.raises(GoalRejected) as refused:
        client.send_trajectory(untimed)
    assert PATH_RULE in str(refused.value) and "points[1].time_from_start is 0 s" in str(refused.value)

    outside = PathGoal(("x",), np.array([0.5, 1.1, 1.7, 3.5]), VIA.positions + np.array([[0.0], [0.0], [0.0], [0.5]]),
                       VIA.velocities)  # its last point at 1.1 m, past the stroke's end at 1 m
    with pytest.raises(GoalRejected, match=r"timed path refused: point 3 at 3.5 s: position .* of joint 'x' .* above "
                                           r"the stroke's end \(1\)"):
        client.send_path(outside)

    move = client.send_path(VIA)
    for key in ("path_points", "path_deviation_m", "path_deviation_joint_space_m", "path_added_s"):
        assert key in move.extra, key
    zvd = make_shaper("zvd", F_HZ, ZETA)
    assert float(move.extra["path_added_s"]) == pytest.approx(zvd.duration_s, rel=1e-12)
    assert int(move.extra["path_points"]) == 4
    (report,) = client.wait_report(move, timeout_s=60)
    assert report.number("path_deviation_m") == float(move.extra["path_deviation_m"])
    assert report.number("path_added_s") == float(move.extra["path_added_s"])
    assert int(report.number("lost_setpoints")) == 0 and int(report.number("lost_encoder")) == 0

    recorded = [decode_setpoint(m.data) for m in running.recording() if m.topic.endswith("flexaxis/setpoint")]
    path = timed_path(VIA.times_s, VIA.positions, VIA.velocities, start=np.array([[0.0], [0.0], [0.0]]))
    offline = shape_path(path, [zvd], DT)
    first = next(k for k, s in enumerate(recorded) if s.stamp_ns == move.start_ns)
    streamed = np.array([[s.position[0], s.velocity[0], s.acceleration[0]] for s in recorded[first:first + len(offline)]])
    assert streamed.shape == (len(offline), 3)
    # one filter, the same knots, evaluated in two processes: O(1) values, round-off ~1e-15
    np.testing.assert_allclose(streamed, offline[:, :, 0], rtol=0, atol=1e-12)
    dev = np.abs(offline[:, 0, 0] - path.at(np.arange(len(offline)) * DT - float(zvd.amplitudes @ zvd.times))[:, 0, 0])
    assert float(move.extra["path_deviation_m"]) == pytest.approx(dev.max(), abs=1e-12)

    # the bag of such a move: analyze recomputes the monitor's report, the path values included
    analysis = analyze_bag(running.bag_path)
    assert analysis.complete, analysis.problems
    (analysed,) = [m for m in analysis.moves if m.values["move_id"] == move.move_id]
    assert analysed.matches_monitor is True, analysed.mismatches
    assert analysed.values["path_deviation_m"] == float(move.extra["path_deviation_m"])
    out = running.bag_path.parent / "analysis"
    result = subprocess.run([sys.executable, "-m", "flexaxis_planner.cli", "analyze", str(running.bag_path), "--out",
                             str(out), "--max-move-figures", "1"], capture_output=True, text=True, timeout=180,
                            env=dict(os.environ))
    assert result.returncode == 0 and "Traceback" not in result.stderr, result.stderr
    (entry,) = json.loads((out / "summary.json").read_text())["moves"]
    assert entry["path_deviation_m"] == float(move.extra["path_deviation_m"]) and entry["matches_monitor"] is True


def test_a_replayed_timed_path_is_reported_again_with_its_deviation(flexaxis_graph):
    from flexaxis_msgs_py.moves import REPORT_KEYS, parse_report_values
    from flexaxis_sim.analysis import compare_values
    from flexaxis_sim.verbs.replay import REPLAY_NODE

    running = flexaxis_graph({"/**": {"pacing": "lockstep"}, "planner": {"law": "jerk"}, "monitor": {"settle_s": 1.0}})
    move = running.client.send_path(VIA)
    (original,) = running.wait_report(move, timeout_s=60)
    assert running.stop()["monitor"] == 0

    fresh = flexaxis_graph({"/**": {"pacing": "lockstep"},
                            "monitor": {"planner_node": REPLAY_NODE, "settle_s": 1.0, "bag_name": "replayed"}},
                           nodes=("monitor",))
    result = subprocess.run([sys.executable, "-m", "flexaxis_planner.cli", "replay", str(running.bag_path), "--rate", "0",
                             "--wait-s", "20"], capture_output=True, text=True, timeout=180, env=dict(os.environ))
    assert result.returncode == 0 and "Traceback" not in result.stderr, result.stdout + result.stderr
    assert "the live monitor reproduced all 1 recorded move report(s)" in result.stdout
    (replayed,) = fresh.wait_report(move, timeout_s=60)
    expected, got = parse_report_values(original.values), parse_report_values(replayed.values)
    assert compare_values(got, expected, REPORT_KEYS) == (), (got, expected)  # the path keys too (compare_values)
    assert got["path_deviation_m"] == float(move.extra["path_deviation_m"])
