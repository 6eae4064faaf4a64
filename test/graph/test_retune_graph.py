"""Retune over the graph: a planner tuned 30 % off the axis's stiffness learns the mode from the monitor's reports."""

from __future__ import annotations

import pytest

from flexaxis_sim.plant import TwoMassAxis
from flexaxis_sim.plant.two_mass import closed_loop_mode

pytestmark = pytest.mark.graph

JOINTS = ["minus30", "plus30", "untuned"]
SCALES = [0.7, 1.3, 0.7]
RETUNE = ["apply", "apply", "off"]


def wait_retune(client, move_id: int, joints, timeout_s: float = 15.0) -> dict:
    def found():
        got = {r.values.get("joint"): r.values for r in client.statuses
               if r.values.get("event") == "retune" and r.values.get("reported_move_id") == str(move_id)}
        return got if all(j in got for j in joints) else None

    result = client.spin_until(found, timeout_s)
    assert result is not None, f"no retune status for move {move_id}"
    return result


@pytest.mark.parametrize("law", ["zv", "jerk"])
def test_a_mistuned_planner_converges_on_the_axis_mode_within_two_moves(start_graph, law):
    true = [closed_loop_mode(TwoMassAxis(stiffness_scale=s)) for s in SCALES]
    _, client = start_graph({
        "/**": {"pacing": "lockstep", "joints": JOINTS, "max_jerk": [0.0]},
        "axis": {"stiffness_scale": SCALES, "model": "two_mass"},
        "planner": {"law": law, "frequency_hz": 9.8, "damping_ratio": 0.0132, "retune": RETUNE, "lockstep_hold_s": 2.5},
        "monitor": {"settle_s": 2.0},
    })
    residual: dict[str, list[float]] = {j: [] for j in JOINTS}
    tuned: dict[str, list[float]] = {j: [] for j in JOINTS}
    for k, target in enumerate([0.9, 0.0, 0.9, 0.0], start=1):
        client.reset_axis()
        move = client.send_goal(JOINTS, [target] * 3)
        reports = {r.hardware_id: r for r in client.wait_report(move, timeout_s=60)}
        statuses = wait_retune(client, move.move_id, ["minus30", "plus30"])
        for j in JOINTS:
            residual[j].append(reports[j].number("residual_vibration_m"))
            tuned[j].append(reports[j].number("tuned_frequency_hz"))
        if k == 1:
            assert {j: statuses[j]["decision"] for j in ("minus30", "plus30")} == {"minus30": "applied", "plus30": "applied"}
    assert not [r for r in client.statuses if r.values.get("event") == "retune" and r.values.get("joint") == "untuned"]
    # the planner ends tuned to each axis's true closed-loop mode; the untuned joint stays at 9.8 Hz
    assert tuned["minus30"][2] == pytest.approx(true[0][0], rel=0.01)
    assert tuned["plus30"][2] == pytest.approx(true[1][0], rel=0.01)
    assert tuned["untuned"] == [9.8] * 4
    # residual of the third and fourth moves: at most 10 % of the first (untuned) move's
    # (jerk at +30 %: the box leaves ζ-limited residual even at the right mode, see test_retune_convergence)
    for j in (["minus30", "plus30"] if law == "zv" else ["minus30"]):
        assert max(residual[j][2:]) <= 0.1 * residual[j][0], residual
    assert residual["plus30"][2] < residual["plus30"][0], residual
    # (the joint that does not retune keeps its mode, but not its residual: every joint of a move finishes
    # together, so it is stretched to the retuned joints' longer filters; the demo's learn part runs it apart)
