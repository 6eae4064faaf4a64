"""The joint_trajectory path through the real graph against its offline twin, move by move.

planner (``outputs: [flexaxis, joint_trajectory]``, ZVD, 100 points a second) -> the axis as a
joint_trajectory_controller (``input: joint_trajectory``) -> ``joint_states`` -> the monitor (encoder, resampled onto
the setpoint stamps). Realtime pacing: lockstep does not apply to that input. The twin
(:func:`flexaxis_sim.study.interpolation.jtc_graph_twin`) is the planner's plan (pure) sent at the same rate,
interpolated on the controller's wall-clock tick grid at the phase the move's stamp gives, simulated on the same
plant, resampled as the monitor does and measured with its metric; every move from the plant exactly at rest
(``~/reset``), as the twin starts. The graph leaves what the twin leaves, within 10 % of the twin and one encoder
count, on three 0.5 m ZVD moves and two jerk moves. The axis's status says what late timer ticks of its JTC stand-in
did: each late tick is caught up on its own stamp (the commands and the plant are those of the grid), and a
trajectory whose first point had passed when it arrived is counted (``trajectories_late``): its first ticks held
the start (``trajectory_last_start_late_ns``, read after each move), which the twin holds too. The planner sends
the trajectory on the tick the move begins, so a late planner tick delays it: 9 ms once beside the suite, which
moved the residual by a quarter against a twin that did not hold."""

from __future__ import annotations

import numpy as np
import pytest

from flexaxis_planner.laws import build_motion
from flexaxis_planner.machine import Limits, Mode
from flexaxis_sim.plant import TwoMassAxis
from flexaxis_sim.plant.two_mass import TwoMassParameters
from flexaxis_sim.study.interpolation import jtc_graph_twin

pytestmark = pytest.mark.graph

RATE_HZ, SETTLE_S = 100.0, 1.5
PERIOD_NS = 1_000_000
MOVES = (("zvd", 0.5), ("zvd", 0.0), ("zvd", 0.5), ("jerk", 0.0), ("jerk", 0.5))
"""The README's case, ZVD, then the shipped law, jerk: residuals of one to four encoder counts (38 nm) at this length."""
LIMITS = Limits(2.0, 4.0, 100.0)  # the shipped parameter file's
MODE = Mode(9.8, 0.0132)


def test_the_joint_trajectory_path_leaves_what_its_offline_twin_leaves(flexaxis_graph):
    graph = flexaxis_graph({
        "planner": {"law": MOVES[0][0], "outputs": ["flexaxis", "joint_trajectory"], "trajectory_rate_hz": RATE_HZ},
        "axis": {"input": "joint_trajectory", "publish_load": False},
        "monitor": {"settle_s": SETTLE_S, "measure": "encoder", "feedback_topic": "joint_states"},
    })
    position = 0.0
    rows = []
    client = graph.client
    for n, (law, target) in enumerate(MOVES, start=1):
        if n > 1 and law != MOVES[n - 2][0]:
            assert all(ok for ok, _ in graph.set_parameters("planner", {"law": law}))
        client.reset_axis()  # the plant exactly at rest where it holds, as the twin starts
        move = graph.move([target])
        (report,) = graph.wait_report(move)
        # the axis's status after it took this trajectory: how long its first ticks held the start
        assert client.spin_until(lambda: [r for r in client.axis_statuses
                                          if int(r.values.get("trajectories", 0)) == n], 10.0, extend=client.late_s)
        held_ns = int([r for r in client.axis_statuses if int(r.values.get("trajectories", 0)) == n][-1]
                      .values["trajectory_last_start_late_ns"])
        motion = build_motion(law, np.array([position]), np.array([target]), [LIMITS], [MODE], {})
        # the planner's plan, as offline; a move begun late is announced (and sent) from the tick it begins
        late_s = motion.duration_s - move.duration_s
        assert -1e-9 <= late_s and round(late_s / 1e-3) == pytest.approx(late_s / 1e-3, abs=1e-6)  # whole ticks
        twin = jtc_graph_twin(motion, RATE_HZ, move.start_ns, PERIOD_NS, SETTLE_S, TwoMassAxis(), 2e-4, 14.0,
                              (MODE.frequency_hz, MODE.damping_ratio), held_ns=held_ns, from_s=round(late_s / 1e-3) * 1e-3)
        rows.append((law, report.number("residual_vibration_m"), twin.residual_m, report.number("lost_encoder"),
                     move.start_ns % PERIOD_NS, held_ns))
        position = target
    statuses = [r.values for r in graph.client.axis_statuses if "trajectories_late" in r.values]
    timing = statuses[-1] if statuses else {}
    for law, residual, expected, lost, phase, held in rows:
        print(f"{law}: graph {residual * 1e6:.4f} um, twin {expected * 1e6:.4f} um ({residual / expected:.3f}), "
              f"grid phase {phase / 1e3:.0f} us, start held {held / 1e6:.3f} ms, lost {lost:.0f}")
    print("axis: " + ", ".join(f"{k} {v}" for k, v in timing.items() if k.startswith("trajector")))
    count = TwoMassParameters().encoder_resolution_m
    for _, residual, expected, lost, _, _ in rows:
        assert lost == 0
        # within 10 %, and a count of the quantised encoder the residual is fitted on (ZVD leaves about two counts:
        # a quantiser turns any difference, down to round-off, into a whole count somewhere in the record)
        assert abs(residual - expected) <= 0.1 * expected + count, rows
