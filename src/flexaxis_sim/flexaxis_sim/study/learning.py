"""Retuning offline: moves back and forth on a simulated axis, each identified and fed to the retune decision.

Per move: plan ``law`` with the joint's mode at the move's end (``JointModes.at``), simulate it on
the axis (``output``: the load, the monitor's default ``measure``, or the motor encoder), measure it as the monitor does
(:func:`flexaxis_sim.measure.move_tracker.measure_move`: the identified mode and its uncertainty,
the monitor's residual), then :func:`flexaxis_planner.retune.decide_retune` gives the modes of the
next move. The residual compared across moves is the amplitude of the axis's own closed-loop mode
(at the move's end: ``TwoMassAxis.mode_at``) in x_ref - x at T_f, fitted with the loop's real poles
(:func:`flexaxis_sim.study.measurement.lag_rates`): the truth, which a fit on an
identified pole or on the planned mode (the monitor's fallback when the residual is too small to
identify) only approximates.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from flexaxis_msgs_py.mode_description import JointModes
from flexaxis_msgs_py.moves import REPORT_KEYS, MoveStart
from flexaxis_planner import plan
from flexaxis_planner.machine import Limits, Mode
from flexaxis_planner.retune import RetuneDecision, RetuneSettings, decide_retune
from flexaxis_sim.measure.metrics import fit_residual_vibration
from flexaxis_sim.measure.move_tracker import measure_move
from flexaxis_sim.plant.model import AxisModel
from flexaxis_sim.plant.two_mass import TwoMassAxis
from flexaxis_sim.study.measurement import lag_rates, measure, model_gains, model_mode
from flexaxis_sim.study.scenario import Scenario

__all__ = ["LearnedMove", "learn"]


@dataclass(frozen=True)
class LearnedMove:
    """One move of :func:`learn`: the tuning it was planned with, what it left, what the retune decided."""

    start_m: float
    target_m: float
    planned: tuple[float, float]
    residual_m: float
    """Amplitude of the axis's own mode at T_f (m)."""
    report: dict[str, object]
    """The monitor's values for the move (``REPORT_KEYS`` it measures), incl. its residual and the identified mode."""
    decision: RetuneDecision
    decision_time_s: float


def learn(axis: AxisModel, law: str, modes: JointModes, settings: RetuneSettings, *, moves: int = 6,
          low_m: float = 0.0, high_m: float = 0.9, scenario: Scenario | None = None,
          band_m: float = 2e-4, output: str = "load") -> list[LearnedMove]:
    """``moves`` rest-to-rest moves low -> high -> low ... on ``axis``, retuned after each (see the module docstring)."""
    scenario = scenario or Scenario(distance_m=abs(high_m - low_m), tail_s=1.5)
    kv, _ = model_gains(axis)
    out = []
    position = low_m
    nominal = modes  # a learned mode stays within retune_max_from_nominal of the starting one, as in the planner
    for k in range(moves):
        target = high_m if k % 2 == 0 else low_m
        f, z = modes.at(target)[0]
        trajectory = plan(law, position, target, Limits(scenario.max_velocity, scenario.max_acceleration),
                          Mode(f, z), scenario.dt)
        _, positions = measure([axis], [trajectory], scenario, keep_positions=True, output=output)
        assert positions is not None
        t = np.arange(positions.shape[2]) * scenario.dt
        reference = np.concatenate([trajectory.position, np.full(t.size - trajectory.position.size, target)])
        after = t >= trajectory.duration_s
        true_f, true_z = axis.mode_at(target) if isinstance(axis, TwoMassAxis) else model_mode(axis)
        residual = fit_residual_vibration(t[after] - t[after][0], reference[after] - positions[0, 0, after],
                                          true_f, true_z, lag_rates(axis, scenario.dt))["residual_vibration_m"]
        move = MoveStart(k + 1, law, 0, trajectory.duration_s, (modes.joint,), np.array([target]),
                         frequency_hz=f, damping_ratio=z)
        values = measure_move(t, reference, positions[0, 0], move, 0, band_m, kv)
        report = {"preempted": False, "lost_setpoints": 0, "lost_encoder": 0, **values}
        report = {key: report[key] for key in REPORT_KEYS if key in report}
        began = time.perf_counter()
        decision = decide_retune(settings, modes, target, (f, z), report, nominal)
        elapsed = time.perf_counter() - began
        out.append(LearnedMove(position, target, (f, z), residual, report, decision, elapsed))
        modes = decision.modes
        position = target
    return out
