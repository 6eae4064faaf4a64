"""The joint_trajectory path through the real graph against its offline twin, move by move.

planner (``outputs: [flexaxis, joint_trajectory]``, ZVD, 100 points a second) -> the axis as a
joint_trajectory_controller (``input: joint_trajectory``) -> ``joint_states`` -> the monitor (encoder, resampled onto
the setpoint stamps). Realtime pacing: lockstep does not apply to that input. The twin
(:func:`flexaxis_sim.study.interpolation.jtc_graph_twin`) is the planner's plan (pure) sent at the same rate,
interpolated on the controller's wall-clock tick grid at the phase the move's stamp gives, simulated on the same
plant, resampled as the monitor does and measured with its metric. The graph leaves what the twin leaves, within
10 % of the twin, on each of three 0.5 m moves. The axis's status says what late timer ticks of its JTC stand-in
did: each late tick is caught up on its own stamp (the commands and the plant are those of the grid), and a
trajectory whose first point had passed when it arrived is counted (``trajectories_late``)."""

from __future__ import annotations

import numpy as np
import pytest

from flexaxis_planner.laws import build_motion
from flexaxis_planner.machine import Limits, Mode
from flexaxis_sim.plant import TwoMassAxis
from flexaxis_sim.study.interpolation import jtc_graph_twin

pytestmark = pytest.mark.graph

LAW, RATE_HZ, SETTLE_S = "zvd", 100.0, 1.5
PERIOD_NS = 1_000_000
TARGETS = (0.5, 0.0, 0.5)
LIMITS = Limits(2.0, 4.0, 100.0)  # the shipped parameter file's
MODE = Mode(9.8, 0.0132)


def test_the_joint_trajectory_path_leaves_what_its_offline_twin_leaves(flexaxis_graph):
    graph = flexaxis_graph({
        "planner": {"law": LAW, "outputs": ["flexaxis", "joint_trajectory"], "trajectory_rate_hz": RATE_HZ},
        "axis": {"input": "joint_trajectory", "publish_load": False},
        "monitor": {"settle_s": SETTLE_S, "measure": "encoder", "feedback_topic": "joint_states"},
    })
    position = 0.0
    rows = []
    for target in TARGETS:
        move = graph.move([target])
        (report,) = graph.wait_report(move)
        motion = build_motion(LAW, np.array([position]), np.array([target]), [LIMITS], [MODE], {})
        assert motion.duration_s == pytest.approx(move.duration_s, abs=1e-9)  # the planner's plan, as offline
        twin = jtc_graph_twin(motion, RATE_HZ, move.start_ns, PERIOD_NS, SETTLE_S, TwoMassAxis(), 2e-4, 14.0,
                              (MODE.frequency_hz, MODE.damping_ratio))
        rows.append((report.number("residual_vibration_m"), twin.residual_m, report.number("lost_encoder"),
                     move.start_ns % PERIOD_NS))
        position = target
    statuses = [r.values for r in graph.client.axis_statuses if "trajectories_late" in r.values]
    timing = statuses[-1] if statuses else {}
    for residual, expected, lost, phase in rows:
        print(f"graph {residual * 1e6:.4f} um, twin {expected * 1e6:.4f} um ({residual / expected:.3f}), "
              f"grid phase {phase / 1e3:.0f} us, lost {lost:.0f}")
    print("axis: " + ", ".join(f"{k} {v}" for k, v in timing.items() if k.startswith("trajector")))
    for residual, expected, lost, _ in rows:
        assert lost == 0
        assert abs(residual - expected) <= 0.1 * expected, rows
