"""T_f against the worst residual over a band (±20 % of the mode) for every law on the scenario's move.

The residual is ``flexaxis_planner.band_residual``'s: the mode's residual amplitude after the move over
a_max/ω², the worst of 241 frequencies across the band, on the samples as streamed. The band-robust optimal
law (the table's optimal row that takes a band) is swept over its tolerance: the frontier, the shortest move
for each worst residual; every other law (default options) is one point.
"""

from __future__ import annotations

from typing import Any

from flexaxis_planner.band_residual import worst_band_residual
from flexaxis_planner.law_table import LAWS
from flexaxis_planner.laws import plan
from flexaxis_planner.machine import Limits, Mode
from flexaxis_sim.study.progress import Progress
from flexaxis_sim.study.scenario import Scenario, StudyGrid

__all__ = ["sweep_band_frontier", "BAND_FRACTION"]

BAND_FRACTION = 0.2
TOLERANCES = (0.01, 0.02, 0.03, 0.05, 0.08, 0.134, 0.2, 0.35, 0.6)
QUICK_TOLERANCES = (0.02, 0.05, 0.134, 0.35)


def sweep_band_frontier(scenario: Scenario, grid: StudyGrid, progress: Progress) -> dict[str, Any]:
    """{"band_fraction", "frontier": {law: {tolerance, duration_s, worst}}, "laws": {law: {duration_s, worst}}}."""
    mode = Mode(scenario.frequency_hz, scenario.damping_ratio)
    limits = Limits(scenario.max_velocity, scenario.max_acceleration)
    band = [(mode.frequency_hz * (1 - BAND_FRACTION), mode.frequency_hz * (1 + BAND_FRACTION), mode.damping_ratio)]
    tolerances = QUICK_TOLERANCES if grid.theory_points < StudyGrid().theory_points else TOLERANCES
    swept = [row for row in LAWS.values() if row.family == "optimal" and row.takes_band]
    points = [row for row in LAWS.values() if row not in swept]

    def measured(law: str, **options: Any) -> dict[str, Any]:
        traj = plan(law, 0.0, scenario.distance_m, limits, mode if LAWS[law].uses_mode else None, scenario.dt,
                    **options)
        return {"duration_s": traj.duration_s,
                "worst": worst_band_residual(traj.position, scenario.dt, band, scenario.max_acceleration),
                "fallback": (traj.metadata.get("fallback") or {}).get("law")}

    out: dict[str, Any] = {"band_fraction": BAND_FRACTION, "frontier": {}, "laws": {}}
    with progress.stage("band frontier: T_f against the worst residual over ±20 %") as stage:
        stage.expect(len(swept) * len(tolerances) + len(points))
        for row in swept:
            out["frontier"][row.name] = {"tolerance": list(tolerances), "duration_s": [], "worst": []}
            for tol in tolerances:
                m = measured(row.name, tolerance=tol, band_fraction=BAND_FRACTION)
                out["frontier"][row.name]["duration_s"].append(m["duration_s"])
                out["frontier"][row.name]["worst"].append(m["worst"])
                stage.advance(1)
        for row in points:
            out["laws"][row.name] = measured(row.name)
            stage.advance(1)
    return out
