"""``run_study``: every sweep, the claims, the figures and the files of ``flexaxis study``."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from flexaxis_sim.study.band_frontier import sweep_band_frontier
from flexaxis_sim.study.claims import Claim, evaluate_claims
from flexaxis_sim.study.cycle_times import sweep_cycle_times
from flexaxis_sim.study.design_sweep import shaper_robustness, sweep_design_ratio
from flexaxis_sim.study.figure_builders import build_figures
from flexaxis_sim.study.figure_data import FigureData
from flexaxis_sim.study.plant_sweep import band_robustness, period_uncertainty
from flexaxis_sim.study.progress import Progress
from flexaxis_sim.study.report import claims_markdown, json_ready, study_markdown, write_json
from flexaxis_sim.study.scenario import Scenario, StudyGrid, paper_scenario
from flexaxis_sim.study.smooth_sweep import sweep_smooth_laws

__all__ = ["StudyResult", "compute_numbers", "run_study", "STUDY_FILES"]

STUDY_FILES = ("study.json", "claims.md", "study.md")


@dataclass
class StudyResult:
    """What a study run produced: its numbers, claims, figures and the files written."""

    out_dir: Path
    numbers: dict[str, Any]
    claims: list[Claim]
    figures: list[FigureData]
    files: dict[str, Path] = field(default_factory=dict)
    elapsed_s: float = 0.0
    quick: bool = False

    def claim(self, key: str) -> Claim:
        for c in self.claims:
            if c.key == key:
                return c
        raise KeyError(f"no claim {key!r}; known: {[c.key for c in self.claims]}")


def compute_numbers(scenario: Scenario, grid: StudyGrid, progress: Progress) -> dict[str, Any]:
    """Every sweep of the study (no files): the dict ``study.json`` stores, claims aside."""
    return {
        "scenario": scenario.as_dict(),
        "grid": json_ready(grid.__dict__),
        "design_sweep": sweep_design_ratio(scenario, grid, progress),
        "shaper_robustness": shaper_robustness(scenario, grid, progress),
        "period_uncertainty": period_uncertainty(scenario, grid, progress),
        "band_robustness": band_robustness(scenario, grid, progress),
        "cycle_times": sweep_cycle_times(scenario, progress),
        "smooth_laws": sweep_smooth_laws(scenario, grid, progress),
        "band_frontier": sweep_band_frontier(scenario, grid, progress),
    }


def run_study(out_dir: str | Path, quick: bool = False, progress: Progress | None = None,
              scenario: Scenario | None = None) -> StudyResult:
    """Run the study into ``out_dir`` (created): PNG figures, study.json, claims.md, study.md."""
    from flexaxis_sim.study.figures import render_all  # matplotlib only when figures are drawn

    start = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    progress = progress or Progress()
    scenario = scenario or paper_scenario()
    grid = StudyGrid.quick() if quick else StudyGrid()
    numbers = compute_numbers(scenario, grid, progress)
    claims = evaluate_claims(numbers)
    figures = build_figures(numbers)
    with progress.stage("figures", len(figures)) as stage:
        files = {f"{name}.png": path for name, path in render_all(figures, out, stage.advance).items()}
    elapsed = time.perf_counter() - start
    numbers["claims"] = [c.to_dict() for c in claims]
    numbers["figures"] = [f.to_dict() for f in figures]
    numbers["run"] = {"quick": quick, "elapsed_s": elapsed}
    files["study.json"] = write_json(out / "study.json", numbers)
    files["claims.md"] = out / "claims.md"
    files["claims.md"].write_text(claims_markdown(claims, numbers["scenario"], quick), encoding="utf-8")
    files["study.md"] = out / "study.md"
    files["study.md"].write_text(study_markdown(numbers, figures, claims, quick, elapsed), encoding="utf-8")
    return StudyResult(out, numbers, claims, figures, files, elapsed, quick)
