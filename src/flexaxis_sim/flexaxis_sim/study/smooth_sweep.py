"""Eqs. (2) and (4): the smooth laws' residual against their duration τ = T_f·f (in mode periods).

Each law is planned with the acceleration limit that makes it last exactly τ periods and
simulated on eq. (1) with k_fv = 1 (servo factor 1, so the bare-mode closed forms apply),
once undamped (what the closed forms assume) and once with the paper's ζ. The residual is
given as a fraction of the distance x̄_ref, as in eqs. (2) and (4).
"""

from __future__ import annotations

from typing import Any

from flexaxis_planner import theory
from flexaxis_sim.study.measurement import measure
from flexaxis_sim.study.printed import printed_sine_law_ratio
from flexaxis_sim.study.progress import Progress
from flexaxis_sim.study.references import smooth_reference
from flexaxis_sim.study.scenario import Scenario, StudyGrid

__all__ = ["SMOOTH_CLOSED_FORMS", "sweep_smooth_laws"]

SMOOTH_CLOSED_FORMS = {
    "sine": theory.sine_law_residual_ratio,
    "square_sine": theory.square_sine_residual_ratio,
    "minjerk": theory.minjerk_residual_ratio,
}


def sweep_smooth_laws(scenario: Scenario, grid: StudyGrid, progress: Progress) -> dict[str, Any]:
    """Residual/x̄_ref of every smooth law over τ, simulated (ζ = 0 and the paper's ζ) and closed form."""
    taus = grid.tau_values()
    f = scenario.frequency_hz
    plants = {"undamped": scenario.plant(damping_ratio=0.0, kfv=1.0), "damped": scenario.plant(kfv=1.0)}
    out: dict[str, Any] = {"tau": taus.tolist(), "laws": {}}
    with progress.stage("eqs. (2), (4): smooth laws against duration") as stage:
        stage.expect(len(SMOOTH_CLOSED_FORMS) * taus.size * (1 + len(plants)))
        for law in SMOOTH_CLOSED_FORMS:
            refs = []
            for tau in taus:
                refs.append(smooth_reference(scenario, law, float(tau) / f))
                stage.advance(1)
            rows, _ = measure(list(plants.values()), refs, scenario, tick=stage.advance)
            out["laws"][law] = {name: [m.residual_m / scenario.distance_m for m in row]
                                for name, row in zip(plants, rows)}
    tau_theory = grid.theory_grid(*grid.TAU_RANGE)
    out["theory"] = {"tau": tau_theory.tolist()}
    for law, form in SMOOTH_CLOSED_FORMS.items():
        out["theory"][law] = [form(float(tau) / f, f) for tau in tau_theory]
    out["theory"]["sine_printed"] = [printed_sine_law_ratio(float(tau)) for tau in tau_theory]
    out["closed_form_at_simulated_tau"] = {law: [form(float(tau) / f, f) for tau in taus]
                                           for law, form in SMOOTH_CLOSED_FORMS.items()}
    out["sine_printed_at_simulated_tau"] = [printed_sine_law_ratio(float(tau)) for tau in taus]
    return out
