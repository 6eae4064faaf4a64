"""Figs. 9-12 (a): the jerk law, ZV and ZVD against a = ω₁/ω on the paper's axis.

a is the ratio of the frequency a law is designed for to the true mode: ω₁ for the
shapers, ω_j = 2π/T_j for the jerk law (T_j = T/a, T the true period). a = 1 is tuned.
The plant is fixed; the design is swept. For every law and a the sweep records

- the residual R at the law's own T_f and the cycle time (0.2 mm band);
- ``percent_of_bangbang`` = 100·R/R_bb, R_bb the time-optimal bang-bang move's residual at
  its own T_f (the paper's normalisation);
- ``standard_residual`` = R/R_base, R_base the residual of the law's own unfiltered base at
  the base's own end: the shaping literature's V = e^{−ζω·T_F}|F(p)|/F(0) (Singer and Seering;
  each move read after its own end);
- ``residual_ratio`` = R/R_base(T_f), the base read at the law's T_f instead: the filter ratio
  |F(p)|/F(0) (the law against its base at the same instant).

The same sweep runs on eq. (1) with k_fv = 0 and ζ = 0, shapers designed for ζ = 0 (what the
printed ZV/ZVD formulas of section 2.4 assume), and, on a coarser grid, on the two-mass axis
(load side) as a second set of points.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from flexaxis_planner import theory
from flexaxis_planner.filters import Filter, ImpulseShaper, mode_pole
from flexaxis_planner.law_table import LAWS, law_row
from flexaxis_planner.laws import Motion
from flexaxis_planner.machine import Mode
from flexaxis_sim.plant.two_mass import TwoMassAxis
from flexaxis_sim.study.closed_forms import law_residual_amplitude, servo_factor
from flexaxis_sim.study.measurement import MoveMeasure, measure, model_mode
from flexaxis_sim.study.progress import Progress, Stage
from flexaxis_sim.study.references import LawSpec
from flexaxis_sim.study.scenario import Scenario, StudyGrid

__all__ = ["COMPARED_LAWS", "design_spec", "sweep_design_ratio", "bangbang_limit", "simulate_design_sweep",
           "design_theory", "ratios", "base_null", "shaper_robustness", "FIG7_SHAPERS"]

COMPARED_LAWS = ("jerk", "zv", "zvd")
BASE_NULL_PSI = 1e-2
"""A base whose residual is below this fraction of 4A|L(p)|/ω² (its Ψ < 0.01) sits on one of its own
nulls: the filter ratio R/R_base is 0/0 there and is not reported."""


def base_null(base_residual_m: np.ndarray, scenario: Scenario, frequency_hz: np.ndarray | float) -> np.ndarray:
    """True where a bang-bang base's residual is a null of its Ψ (see ``BASE_NULL_PSI``)."""
    f = np.asarray(frequency_hz, dtype=float)
    p = mode_pole(f, scenario.damping_ratio)
    scale = 4.0 * scenario.max_acceleration / (2.0 * np.pi * f) ** 2 * np.abs(servo_factor(p, scenario.kv, scenario.kfv))
    return np.asarray(base_residual_m) < BASE_NULL_PSI * scale


def ratios(law_measures: list[MoveMeasure], base_measures: list[MoveMeasure], bangbang: list[MoveMeasure],
           scenario: Scenario, frequency_hz: np.ndarray | float) -> dict[str, list[float]]:
    """Residuals and both normalisations (module docstring) of one law over a sweep."""
    r = np.array([m.residual_m for m in law_measures])
    rb = np.array([m.residual_m for m in base_measures])
    rb_own = np.array([m.own_end_residual_m for m in base_measures])
    r_bb = np.array([m.residual_m for m in bangbang])
    null = base_null(rb, scenario, frequency_hz)
    bb_null = base_null(r_bb, scenario, frequency_hz)
    return {
        "residual_m": r.tolist(),
        "base_residual_at_t_final_m": rb.tolist(),
        "base_residual_at_own_end_m": rb_own.tolist(),
        "base_null": np.broadcast_to(null, r.shape).tolist(),
        "percent_of_bangbang": np.where(bb_null, np.nan, 100.0 * r / np.where(bb_null, 1.0, r_bb)).tolist(),
        "residual_ratio_percent": np.where(null, np.nan, 100.0 * r / np.where(null, 1.0, rb)).tolist(),
        "standard_residual_percent": np.where(null, np.nan, 100.0 * r / np.where(null, 1.0, rb_own)).tolist(),
        "cycle_time_s": [m.cycle_time_s for m in law_measures],
        "max_error_after_m": [m.max_error_after_m for m in law_measures],
        "duration_s": [m.duration_s for m in law_measures],
    }


def design_spec(law: str, a: float, scenario: Scenario) -> LawSpec:
    """``law`` designed for a·f (the jerk law: T_j = 1/(a·f), on the true mode)."""
    if not (math.isfinite(a) and a > 0):
        raise ValueError(f"a must be finite and > 0, got {a!r}")
    design = a * scenario.frequency_hz
    row = LAWS.get(law) if isinstance(law, str) else None
    if row is not None and row.family == "box":
        return LawSpec(law, None, {"jerk_time_s": 1.0 / design}, label=f"{law} a={a:.4g}")
    if row is not None and row.family == "shaper" and row.positive:
        return LawSpec(law, design, label=f"{law} a={a:.4g}")
    raise ValueError(f"law must be 'jerk' or a positive shaper, got {law!r}")


def _paper_ratio(law: str, a: float, scenario: Scenario) -> float:
    """The paper's closed forms (ζ = 0), as a fraction of the bang-bang's residual."""
    f = scenario.frequency_hz
    closed_form = law_row(law).closed_form_residual
    if closed_form is None:
        raise ValueError(f"no closed form of the paper for law {law!r}")
    return closed_form(scenario.distance_m, scenario.max_velocity, scenario.max_acceleration, f, a * f)


def _theory_filter(law: str, motion: Motion, a: float, nominal: Filter | None) -> Filter:
    """The law's filter designed for a·f: the jerk box T_j = 1/(a·f), or the nominal shaper with times/a.

    Every shaper design here is scale-free (impulse times ∝ 1/ω₁, amplitudes set by ζ and the
    tolerance), so the design for a·f is the nominal one time-scaled; this avoids one SI
    optimisation per theory point.
    """
    if law_row(law).family == "box":
        assert motion.filter is not None
        return motion.filter
    if not isinstance(nominal, ImpulseShaper):
        raise ValueError(f"law {law!r} needs its nominal impulse shaper, got {type(nominal).__name__}")
    return ImpulseShaper(nominal.amplitudes, nominal.times / a, name=law)


def _theory_duration(law: str, a: float, scenario: Scenario, filt: Filter) -> float:
    """T_f from the law's closed form (``flexaxis_planner.theory``, corrected); other shapers: base + shaper duration."""
    d, acc, f, z = scenario.distance_m, scenario.max_acceleration, scenario.frequency_hz, scenario.damping_ratio
    cycle_time = law_row(law).cycle_time
    if cycle_time is not None:
        return cycle_time(d, scenario.max_velocity, acc, filt, Mode(a * f, z))
    return theory.bangbang_cycle_time(d, acc, scenario.max_velocity) + filt.duration_s


def simulate_design_sweep(scenario: Scenario, model, a_values: np.ndarray, laws: tuple[str, ...], output: str,
                          stage: Stage) -> dict[str, Any]:
    """Plan, simulate and measure every law at every a on one model (plus the bang-bang)."""
    stage.expect(len(laws) * a_values.size * 3 + 1)
    bang = LawSpec("bangbang")
    refs = [bang.reference(scenario)]
    fits: list[float | None] = [None]
    index: dict[str, list[tuple[int, int]]] = {}
    for law in laws:
        index[law] = []
        for a in a_values:
            spec = design_spec(law, float(a), scenario)
            ref = spec.reference(scenario)
            base = spec.base_reference(scenario)
            refs += [ref, base]
            fits += [None, ref.duration_s]
            index[law].append((len(refs) - 2, len(refs) - 1))
            stage.advance(1)
    rows, _ = measure([model], refs, scenario, output=output, fit_from_s=fits, tick=stage.advance)
    row = rows[0]
    out: dict[str, Any] = {"bangbang": {"residual_m": row[0].residual_m, "cycle_time_s": row[0].cycle_time_s,
                                        "duration_s": row[0].duration_s}}
    for law in laws:
        out[law] = ratios([row[i] for i, _ in index[law]], [row[j] for _, j in index[law]], [row[0]], scenario,
                      model_mode(model)[0])
    return out


def design_theory(scenario: Scenario, a_values: np.ndarray, law: str) -> dict[str, list[float]]:
    """Theory lines over a: exact % of bang-bang, V and the filter ratio (ζ included), the paper's form, T_f."""
    f, z, kv, kfv = scenario.frequency_hz, scenario.damping_ratio, scenario.kv, scenario.kfv
    bang = LawSpec("bangbang").base_profile(scenario)
    r_bb = float(law_residual_amplitude(bang, None, f, z, kv, kfv))
    nominal = None if law_row(law).family == "box" else design_spec(law, 1.0, scenario).filter(scenario)
    exact, ratio, standard, paper, duration = [], [], [], [], []
    for a in a_values:
        motion = design_spec(law, float(a), scenario).bangbang_motion(scenario)  # one planned move per point
        filt = _theory_filter(law, motion, float(a), nominal)
        exact.append(100.0 * float(law_residual_amplitude(motion.bangbangs[0], filt, f, z, kv, kfv)) / r_bb)
        ratio.append(100.0 * float(filt.residual_ratio(f, z)))
        standard.append(100.0 * float(filt.standard_residual(f, z)))
        paper.append(100.0 * _paper_ratio(law, float(a), scenario) if law_row(law).closed_form_residual else math.nan)
        duration.append(_theory_duration(law, float(a), scenario, filt))
    return {"a": a_values.tolist(), "percent_of_bangbang": exact, "residual_ratio_percent": ratio,
            "standard_residual_percent": standard,
            "paper_closed_form_percent": paper, "duration_s": duration}


def sweep_design_ratio(scenario: Scenario, grid: StudyGrid, progress: Progress) -> dict[str, Any]:
    """The sweep's numbers (module docstring), JSON-ready."""
    a = grid.a_values()
    a_two_mass = grid.two_mass_a_values()
    a_theory = grid.theory_grid(*grid.A_RANGE)
    with progress.stage("figs. 9-12: jerk, ZV, ZVD against a") as stage:
        nominal = simulate_design_sweep(scenario, scenario.plant(), a, COMPARED_LAWS, "motor", stage)
        bare = replace(scenario, damping_ratio=0.0, kfv=0.0)
        no_feedforward = simulate_design_sweep(bare, bare.plant(), a, ("zv", "zvd"), "motor", stage)
        two_mass = simulate_design_sweep(scenario, TwoMassAxis(), a_two_mass, COMPARED_LAWS, "load", stage)
        theory_curves = {law: design_theory(scenario, a_theory, law) for law in COMPARED_LAWS}
        limit = bangbang_limit(scenario)
    return {
        "a": a.tolist(),
        "a_two_mass": a_two_mass.tolist(),
        "simulation": nominal,
        "simulation_undamped_kfv0": no_feedforward,
        "two_mass_load": two_mass,
        "theory": theory_curves,
        "theory_at_simulated_a": {law: design_theory(scenario, a, law) for law in COMPARED_LAWS},
        "bangbang_limit": limit,
    }


FIG7_SHAPERS = ("zv", "zvd", "ei", "si")


def shaper_robustness(scenario: Scenario, grid: StudyGrid, progress: Progress) -> dict[str, Any]:
    """Fig. 7 (a): ZV, ZVD, EI and SI designed for a·f on the paper's axis, filter ratio against a = ω₁/ω."""
    a = grid.shaper_a_values()
    with progress.stage("fig. 7(a): shapers against ω₁/ω") as stage:
        simulated = simulate_design_sweep(scenario, scenario.plant(), a, FIG7_SHAPERS, "motor", stage)
    a_theory = grid.theory_grid(*grid.SHAPER_A_RANGE)
    return {"a": a.tolist(), "simulation": simulated,
            "theory": {law: design_theory(scenario, a_theory, law) for law in FIG7_SHAPERS},
            "theory_at_simulated_a": {law: design_theory(scenario, a, law) for law in FIG7_SHAPERS}}


def bangbang_limit(scenario: Scenario, jerk_time_s: float | None = None) -> dict[str, float]:
    """The jerk law with a vanishing T_j (2 samples) and a ZV designed 50× above the mode: % of bang-bang."""
    tj = 2.0 * scenario.dt if jerk_time_s is None else jerk_time_s
    jerk = LawSpec("jerk", None, {"jerk_time_s": tj})
    zv = LawSpec("zv", 50.0 * scenario.frequency_hz)
    bang = LawSpec("bangbang")
    refs = [bang.reference(scenario), jerk.reference(scenario), zv.reference(scenario)]
    rows, _ = measure([scenario.plant()], refs, scenario)
    r_bb = rows[0][0].residual_m
    return {
        "jerk_time_s": tj,
        "jerk_a": 1.0 / (tj * scenario.frequency_hz),
        "jerk_percent_of_bangbang": 100.0 * rows[0][1].residual_m / r_bb,
        "zv_a": 50.0,
        "zv_percent_of_bangbang": 100.0 * rows[0][2].residual_m / r_bb,
        "jerk_standard_residual_theory_percent": 100.0 * float(jerk.filter(scenario).standard_residual(
            scenario.frequency_hz, scenario.damping_ratio)),
    }
