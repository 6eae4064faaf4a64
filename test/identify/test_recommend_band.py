"""`identify --recommend` considers the band-robust optimal law, judged by its residual on the planned move."""

from __future__ import annotations

import numpy as np

from flexaxis_planner.band_residual import held_residual
from flexaxis_planner.laws import plan
from flexaxis_planner.machine import Limits, Mode
from flexaxis_sim.identify.figures import residual_figure
from flexaxis_sim.identify.recommend import recommend


def test_recommend_costs_optimal_robust_on_the_reference_move(tmp_path):
    """Fails on main: optimal_robust was no candidate. Its worst residual is recomputed here from the
    planned move (241 frequencies across the band) and must meet the tolerance; it beats SI's duration."""
    rec = recommend("x", 9.8, 0.0132, (9.8 * 0.8, 9.8 * 1.2), tolerance=0.05, distance_m=0.9, max_velocity=2.0,
                    max_acceleration=4.0, max_jerk=100.0)
    rows = {r.law: r for r in rec.rows if not r.options.get("jerk_multiple")}
    ours = rows["optimal_robust"]
    assert ours.options == {"tolerance": 0.05, "band_fraction": rec.insensitivity}
    traj = plan("optimal_robust", 0.0, 0.9, Limits(2.0, 4.0, 100.0), Mode(9.8, 0.0132), 1e-3, **ours.options)
    worst = float(np.max(held_residual(traj.position, 1e-3, np.linspace(*rec.band_hz, 241), 0.0132, 4.0)))
    assert ours.worst_residual == worst <= 0.05 * (1 + 1e-3)
    assert ours.meets_tolerance and ours.duration_s == traj.duration_s
    assert ours.duration_s < rows["si"].duration_s
    assert rec.recommended is not None and rec.recommended.duration_s <= ours.duration_s
    assert residual_figure(rec, tmp_path / "r.png").stat().st_size > 0
