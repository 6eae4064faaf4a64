"""Retune offline: the convergence table and the decision's cost per move report, against its peers.

The table: the -30 % and +30 % stiffness two-mass axes, the planner tuned to 9.8 Hz, six moves
0 <-> 0.9 m (2 m/s, 4 m/s^2) with ``retune: apply`` (``flexaxis_sim.study.learning.learn``): the
residual per move (the axis's own mode at T_f), on the load (the monitor's default measure) and on
the motor encoder, move 3 / move 1, the monitor's residual, and the
identified frequency's offset from the closed-loop mode on the untuned move.

The cost: :func:`flexaxis_planner.retune.decide_retune` on one report, against the two things a
retune adds it to: the monitor's measurement of the move (``measure_move``) and planning the next
move (``plan``), all measured in this run. Run: ``.venv/bin/python bench/bench_retune.py``
"""

from __future__ import annotations

import time

import numpy as np

from flexaxis_msgs_py.mode_description import JointModes
from flexaxis_msgs_py.moves import MoveStart
from flexaxis_planner import plan
from flexaxis_planner.machine import Limits, Mode
from flexaxis_planner.retune import RetuneSettings, decide_retune
from flexaxis_sim.measure.move_tracker import measure_move
from flexaxis_sim.plant.two_mass import TwoMassAxis
from flexaxis_sim.study.learning import learn

NOMINAL = JointModes("x", ((9.8, 0.0132),))
LAWS = ("jerk", "zv", "zvd", "damped_jerk")


def convergence_table(output: str) -> None:
    print(f"\nmeasured: {output}")
    print("| law | case | residual per move, um | move 3 / move 1 | monitor's residual per move, um | identified - closed-loop f |")
    print("|---|---|---|---|---|---|")
    for scale, case in ((0.7, "-30 %"), (1.3, "+30 %")):
        axis = TwoMassAxis(stiffness_scale=scale)
        f, _ = axis.closed_loop_mode()
        for law in LAWS:
            moves = learn(axis, law, NOMINAL, RetuneSettings(mode="apply"), output=output)
            residuals = " ".join(f"{m.residual_m * 1e6:.4f}" for m in moves)
            monitor = " ".join(f"{m.report['residual_vibration_m'] * 1e6:.3f}" for m in moves)
            bias = float(moves[0].report["identified_frequency_hz"]) - f
            print(f"| {law} | {case} ({f:.4f} Hz) | {residuals} | {moves[2].residual_m / moves[0].residual_m:.2%} "
                  f"| {monitor} | {bias:+.2e} Hz ({bias / f:+.1e}) |")


def cost() -> None:
    axis = TwoMassAxis(stiffness_scale=0.7)
    (first,) = learn(axis, "zv", NOMINAL, RetuneSettings(mode="apply"), moves=1, output="motor")
    settings = RetuneSettings(mode="apply")
    n = 20000
    started = time.perf_counter()
    for _ in range(n):
        decide_retune(settings, NOMINAL, 0.9, (9.8, 0.0132), first.report)
    decide = (time.perf_counter() - started) / n

    trajectory = plan("zv", 0.0, 0.9, Limits(2.0, 4.0), Mode(9.8, 0.0132), 1e-3)
    samples = trajectory.position.size + 1500
    reference = np.concatenate([trajectory.position, np.full(samples - trajectory.position.size, 0.9)])
    motor = axis.simulate(reference, 1e-3)
    move = MoveStart(1, "zv", 0, trajectory.duration_s, ("x",), np.array([0.9]), frequency_hz=9.8, damping_ratio=0.0132)
    t = np.arange(samples) * 1e-3
    started = time.perf_counter()
    for _ in range(10):
        measure_move(t, reference, motor, move, 0, 2e-4, 14.0)
    monitor = (time.perf_counter() - started) / 10
    started = time.perf_counter()
    for _ in range(50):
        plan("zv", 0.0, 0.9, Limits(2.0, 4.0), Mode(8.24, 0.0111), 1e-3)
    planning = (time.perf_counter() - started) / 50
    print(f"\ndecide_retune per report: {decide * 1e6:.1f} us; / the monitor's measure_move of the move "
          f"({monitor * 1e3:.1f} ms): {decide / monitor:.2e}; / plan('zv') of the next move ({planning * 1e3:.2f} ms): "
          f"{decide / planning:.2e}")


if __name__ == "__main__":
    convergence_table("load")  # the monitor's default measure
    convergence_table("motor")
    cost()
