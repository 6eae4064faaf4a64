"""Retune over the graph: a planner tuned 30 % off the axis's stiffness learns the mode from the monitor's reports."""

from __future__ import annotations

import pytest

from flexaxis_sim.plant import TwoMassAxis
from flexaxis_sim.plant.two_mass import closed_loop_mode

pytestmark = pytest.mark.graph

JOINTS = ["minus30", "plus30", "untuned"]
SCALES = [0.7, 1.3, 0.7]
RETUNE = ["apply", "apply", "off"]
REALTIME_OPTIONS = {"realtime.scheduling_policy": "fifo", "realtime.priority": 30, "realtime.lock_memory": True}
"""The README's real-time deployment; a machine that refuses it runs the nodes as they are and says so."""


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


def retune_of(client, move_id: int, joint: str, timeout_s: float = 15.0) -> dict:
    """The ``retune`` status of ``joint`` for the report of move ``move_id`` (waited for)."""
    def found():
        return next((r.values for r in client.statuses if r.values.get("event") == "retune"
                     and r.values.get("joint") == joint and r.values.get("reported_move_id") == str(move_id)), None)

    result = client.spin_until(found, timeout_s)
    assert result is not None, f"no retune status for move {move_id}"
    return result


def test_realtime_retune_plans_each_goal_with_the_report_before_it(start_graph):
    """Realtime pacing (at FIFO priority where allowed), ZV, an axis 30 % softer than the planner assumes, each goal sent as soon as the previous
    move's report arrives: the goal is planned with the mode that report retuned, so the third move leaves at most
    10 % of the first's residual, as in lockstep (issue 27)."""
    softer_hz = 9.8 * 0.7**0.5  # the axis's own mode: stiffness 0.7 of nominal
    _, client = start_graph({  # the README's real-time deployment where the machine allows it (else refused, named)
        "/**": {"pacing": "realtime", "max_jerk": [0.0], **REALTIME_OPTIONS},
        "axis": {"model": "two_mass", "frequency_hz": [softer_hz]},
        "planner": {"law": "zv", "frequency_hz": 9.8, "damping_ratio": 0.0132, "retune": "apply"},
        "monitor": {"realtime.priority": 10},
    })
    residual: list[float] = []
    tuned: list[float] = []
    lost: list[tuple[str, str]] = []
    moves = []
    for target in [0.9, 0.0, 0.9]:  # the claim's three moves: the fewer, the less a busy host can spoil
        move = client.send_goal(["x"], [target])  # sent the moment the previous report arrived
        (report,) = client.wait_report(move, timeout_s=60)
        moves.append(move)
        residual.append(report.number("residual_vibration_m"))
        tuned.append(report.number("tuned_frequency_hz"))
        lost.append((report.values["lost_setpoints"], report.values["lost_encoder"]))
    print("residuals, mm:", [round(r * 1e3, 4) for r in residual], "tuned, Hz:", tuned)
    # the claim is a quiet machine's: a move that lost samples is never learnt from (its report is refused)
    # (the last move's report retunes nothing the test uses: only the two before it must be whole)
    assert all(n == ("0", "0") for n in lost[:-1]), f"not a quiet machine: (setpoints, measurements) lost per move {lost}"
    # each goal planned with the mode the report of the move before it left (applied: the proposed one), compared
    # exactly (statuses and reports carry a float's repr): once converged a step is below 1e-9, and on main a goal
    # that overtook its report was planned at 8.199268263283194 Hz where the report proposed 8.199268258932234
    for k in range(1, len(moves)):
        status = retune_of(client, moves[k - 1].move_id, "x")
        after = float(status["frequency_hz_proposed"]) if status.get("decision") == "applied" else tuned[k - 1]
        assert tuned[k] == after, (k, status, tuned)
    assert retune_of(client, moves[0].move_id, "x")["decision"] == "applied"
    assert residual[2] <= 0.1 * residual[0], residual
