"""Fig. 12: the cycle time of every law, tuned to the paper's mode, with the 0.2 mm band.

Every law's T_f and cycle time are also given over the zero-vibration bound: the
``optimal`` law's T_f (the shortest move with zero residual at the mode under the same
v_max, a_max) and its cycle time.

The cycle time is the first instant after which |x − x_target| stays inside 0.2 mm,
from the start of the move (``measure.metrics.move_metrics``). It is measured on eq. (1) with
k_fv = 1 and k_fv = 0 and on the two-mass axis (motor encoder and load). The theory
beside it is T_f, the instant the reference stops: the corrected closed forms of
``flexaxis_planner.theory`` and, for ZV and ZVD, the paper's printed ones.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from flexaxis_planner.law_table import law_row
from flexaxis_planner.laws import LAW_NAMES
from flexaxis_planner.machine import Mode
from flexaxis_sim.plant.two_mass import TwoMassAxis
from flexaxis_sim.study.measurement import measure
from flexaxis_sim.study.printed import printed_zv_cycle_time, printed_zvd_cycle_time
from flexaxis_sim.study.progress import Progress
from flexaxis_sim.study.references import LawSpec
from flexaxis_sim.study.scenario import Scenario

__all__ = ["PAPER_JERK", "cycle_time_specs", "closed_form_duration", "sweep_cycle_times"]

PAPER_JERK = 30.0
"""m/s³: the jerk the paper's section 3.1 reports as optimal for its axis."""

TRACE_LAWS = ("bangbang", "jerk", "zv", "zvd")
TRACE_STEP_S = 5e-3


def cycle_time_specs(scenario: Scenario) -> list[LawSpec]:
    """Every law of ``LAW_NAMES`` tuned to the scenario's mode, and the jerk law at the paper's J = 30 m/s³."""
    specs = [LawSpec(law) for law in LAW_NAMES]
    specs.append(LawSpec("jerk", None, {"jerk_time_s": scenario.max_acceleration / PAPER_JERK}, label="jerk_J30"))
    return specs


def closed_form_duration(spec: LawSpec, scenario: Scenario) -> float | None:
    """T_f from the law's corrected closed form, where the law table has one (bang-bang, ZV, ZVD, jerk)."""
    row = law_row(spec.law)
    if row.cycle_time is None:
        return None
    filt = spec.filter(scenario) if row.filtered else None
    return row.cycle_time(scenario.distance_m, scenario.max_velocity, scenario.max_acceleration, filt,
                          Mode(scenario.frequency_hz, scenario.damping_ratio))


PRINTED_CYCLE_TIMES = {"zv": printed_zv_cycle_time, "zvd": printed_zvd_cycle_time}
"""The paper's cycle times as printed (section 2.4), by the law they are printed for."""


def _printed_duration(spec: LawSpec, scenario: Scenario) -> float | None:
    printed = PRINTED_CYCLE_TIMES.get(spec.law)
    if printed is None:
        return None
    return printed(scenario.distance_m, scenario.max_acceleration, scenario.frequency_hz, scenario.damping_ratio)


def sweep_cycle_times(scenario: Scenario, progress: Progress) -> dict[str, Any]:
    """Cycle times, T_f and residuals of every law; error traces of a few laws for the figure."""
    specs = cycle_time_specs(scenario)
    models = [scenario.plant(kfv=scenario.kfv), scenario.plant(kfv=0.0)]
    two_mass = TwoMassAxis()
    with progress.stage("fig. 12: cycle time of every law") as stage:
        stage.expect(len(specs) * 5)
        refs = []
        for spec in specs:
            refs.append(spec.reference(scenario))
            stage.advance(1)
        reduced, positions = measure(models, refs, scenario, tick=stage.advance, keep_positions=True)
        load, _ = measure([two_mass], refs, scenario, output="load", tick=stage.advance)
        motor, _ = measure([two_mass], refs, scenario, output="motor", tick=stage.advance)
    laws: dict[str, Any] = {}
    for j, (spec, ref) in enumerate(zip(specs, refs)):
        laws[spec.name] = {
            "law": spec.law,
            "options": dict(spec.options),
            "duration_s": ref.duration_s,
            "closed_form_duration_s": closed_form_duration(spec, scenario),
            "printed_duration_s": _printed_duration(spec, scenario),
            "needs_headroom": bool(ref.metadata.get("needs_headroom", False)),
            "cycle_time_s": reduced[0][j].cycle_time_s,
            "cycle_time_kfv0_s": reduced[1][j].cycle_time_s,
            "residual_m": reduced[0][j].residual_m,
            "residual_kfv0_m": reduced[1][j].residual_m,
            "max_error_after_m": reduced[0][j].max_error_after_m,
            "max_error_after_kfv0_m": reduced[1][j].max_error_after_m,
            "two_mass_load_cycle_time_s": load[0][j].cycle_time_s,
            "two_mass_motor_cycle_time_s": motor[0][j].cycle_time_s,
            "two_mass_load_residual_m": load[0][j].residual_m,
            "two_mass_motor_residual_m": motor[0][j].residual_m,
        }
    bound = laws["optimal"]
    for row in laws.values():  # every law against the zero-vibration bound (the ``optimal`` law)
        row["duration_over_bound"] = row["duration_s"] / bound["duration_s"]
        row["cycle_time_over_bound"] = row["cycle_time_s"] / bound["cycle_time_s"]
    step = max(int(round(TRACE_STEP_S / scenario.dt)), 1)
    t = np.arange(positions.shape[2]) * scenario.dt
    traces = {}
    for name in TRACE_LAWS:
        j = [s.name for s in specs].index(name)
        error = np.abs(positions[0, j] - scenario.distance_m)[::step]
        traces[name] = {"t": t[::step].tolist(), "abs_error_m": error.tolist()}
    return {"laws": laws, "traces": traces, "band_m": scenario.band_m, "paper_jerk": PAPER_JERK,
            "kfv": scenario.kfv, "zero_vibration_bound_s": bound["duration_s"],
            "zero_vibration_bound_cycle_time_s": bound["cycle_time_s"]}
