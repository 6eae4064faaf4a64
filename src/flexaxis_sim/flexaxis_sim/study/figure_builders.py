"""The study's figures as data: theory as lines, simulation as markers, on the same axes.

Each builder reads the study's numbers and returns a ``FigureData``; axes name their units
and normalisation (see ``claims`` for the normalisations).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from flexaxis_sim.study.figure_data import FigureData, Panel, Series

__all__ = ["build_figures", "PERCENT_OF_BANGBANG", "STANDARD_RESIDUAL", "FILTER_RATIO"]

PERCENT_OF_BANGBANG = "residual, % of the bang-bang move's"
STANDARD_RESIDUAL = "standard residual V = e^(−ζω·T_F)·|F(p)|/F(0), %"
"""The literature's V: the law and its base each read after its own end."""
FILTER_RATIO = "filter ratio |F(p)|/F(0), %"
"""The law against its base at the same instant (``residual_ratio``); V = e^(−ζω·T_F) times it."""
A_LABEL = "a = ω₁/ω (design / true frequency; jerk law: ω_j = 2π/T_j)"
NAMES = {"jerk": "jerk law", "damped_jerk": "damped jerk law", "zv": "ZV", "zvd": "ZVD", "ei": "EI", "si": "SI",
         "bangbang": "bang-bang", "sine": "sine", "square_sine": "square sine", "minjerk": "min-jerk (eq. 3)"}


def _name(law: str) -> str:
    return NAMES.get(law, law)


def _theory(label: str, x: Any, y: Any, law: str, style: str = "") -> Series:
    return Series(label, "theory", list(x), list(y), style, law)


def _sim(label: str, x: Any, y: Any, law: str, style: str = "") -> Series:
    return Series(label, "simulation", list(x), list(y), style, law)


def figure_04(numbers: dict[str, Any]) -> FigureData:
    pu = numbers["period_uncertainty"]
    th, sim = pu["theory"], pu["simulation"]
    e_th = 100.0 * np.asarray(th["period_error"])
    e_sim = 100.0 * np.asarray(pu["period_error"])
    ratio = Panel("(a) normalised to the law's own base", "natural-period error (T − T_j)/T_j, %", STANDARD_RESIDUAL, [
        _theory("V, ζ = 0.0132", e_th, th["standard_residual_percent"], "jerk"),
        _theory("|sinc(ωT_j/2)| (eq. 5, ζ = 0)", e_th, th["sinc_percent"], "jerk", "dashed"),
        _sim("eq. (1) simulated", e_sim, sim["standard_residual_percent"], "jerk"),
    ])
    metres = Panel("(b) residual amplitude after T_f", "natural-period error (T − T_j)/T_j, %", "residual, mm", [
        _theory("exact, ζ = 0.0132", e_th, 1e3 * np.asarray(th["residual_m"]), "jerk"),
        _theory("eq. (5), ζ = 0", e_th, 1e3 * np.asarray(th["eq5_residual_m"]), "jerk", "dashed"),
        _sim("eq. (1) simulated", e_sim, 1e3 * np.asarray(sim["residual_m"]), "jerk"),
    ])
    return FigureData("fig04_jerk_period_uncertainty", "Fig. 4: jerk law against natural-period uncertainty",
                      f"Jerk law tuned to the nominal period (T_j = {1e3 * pu['jerk_time_s']:.1f} ms) on eq. (1) whose"
                      " true period is T. (a) residual after the law's T_f / residual of the law's unfiltered base"
                      " (T1, T2 ≥ T_j) after its own end, the standard V; (b) amplitude in mm.", [ratio, metres])


def _jerk_marks(numbers: dict[str, Any]) -> list[tuple[float, str]]:
    sc = numbers["scenario"]
    j_opt = sc["max_acceleration"] * sc["frequency_hz"]
    return [(j / j_opt, f"J = {j:.0f} m/s³") for j in (30.0, 100.0)]


def figure_09(numbers: dict[str, Any]) -> FigureData:
    ds = numbers["design_sweep"]
    th, sim = ds["theory"]["jerk"], ds["simulation"]["jerk"]
    a_sim = ds["a"]
    a_th = np.asarray(th["a"])
    paper = Panel("(a) paper's normalisation", A_LABEL, PERCENT_OF_BANGBANG, [
        _theory("exact, ζ = 0.0132", a_th, th["percent_of_bangbang"], "jerk"),
        _theory("eq. (5) / sinc² (ζ = 0)", a_th, th["paper_closed_form_percent"], "jerk", "dashed"),
        _sim("eq. (1) simulated", a_sim, sim["percent_of_bangbang"], "jerk"),
    ], vlines=_jerk_marks(numbers))
    ratio = Panel("(b) normalised to the law's own base", A_LABEL, STANDARD_RESIDUAL, [
        _theory("V, ζ = 0.0132", a_th, th["standard_residual_percent"], "jerk"),
        _theory("|sinc(π/a)| (ζ = 0)", a_th, 100.0 * np.abs(np.sinc(1.0 / a_th)), "jerk", "dashed"),
        _sim("eq. (1) simulated", a_sim, sim["standard_residual_percent"], "jerk"),
    ], vlines=_jerk_marks(numbers))
    return FigureData("fig09_jerk_vs_a", "Fig. 9: jerk law's residual against a = ω_j/ω",
                      "T_j = T/a on the paper's axis (900 mm, 2 m/s, 4 m/s², 9.8 Hz, ζ = 0.0132). (a) % of the"
                      " time-optimal bang-bang's residual, each at its own T_f: the base's Ψ(T_j, T_a, T_v) modulates the"
                      " sinc; (b) the law / its own base, each after its own end (the standard V). Vertical lines: the paper's J = 30 and"
                      " 100 m/s³.", [paper, ratio])


def figure_07(numbers: dict[str, Any]) -> FigureData:
    sr = numbers["shaper_robustness"]
    series = []
    for law, th in sr["theory"].items():
        series.append(_theory(f"{_name(law)}: V", th["a"], th["standard_residual_percent"], law))
        series.append(_sim(f"{_name(law)}: simulated", sr["a"], sr["simulation"][law]["standard_residual_percent"], law))
    tol = 100.0 * numbers["band_robustness"]["tolerance"]
    design = Panel("(a) against the design ratio", "a = ω₁/ω (design / true frequency)", STANDARD_RESIDUAL, series,
                   hlines=[(tol, f"{tol:.0f} %")])
    br = numbers["band_robustness"]
    x_curve = 100.0 * np.asarray(br["curve_half_widths"])
    x_sim = 100.0 * np.asarray(br["half_widths"])
    worst = []
    for law, row in br["laws"].items():
        worst.append(_theory(f"{_name(law)}", x_curve, row["worst_standard_residual_curve_percent"], law))
        worst.append(_sim(f"{_name(law)}: simulated", x_sim, row["worst_standard_residual_percent_sim"], law))
    band = Panel("(b) worst case over a band of true frequencies", "band half-width X: true f in f₀(1 ± X), %",
                 "worst " + STANDARD_RESIDUAL, worst)
    return FigureData("fig07_shaper_robustness", "Fig. 7: robustness of ZV, ZVD, EI and SI",
                      "(a) Shapers designed for a·f on eq. (1) at the paper's mode; residual after the shaped law's"
                      " T_f / residual of the unshaped bang-bang after its own end (the standard V). (b) Laws tuned to f₀, worst case over f₀(1 ± X);"
                      " SI designed for ±20 %, EI and SI for 5 %.", [design, band])


def figure_10(numbers: dict[str, Any]) -> FigureData:
    ds = numbers["design_sweep"]
    th, sim = ds["theory"]["zvd"], ds["simulation"]["zvd"]
    zeta = numbers["scenario"]["damping_ratio"]
    panel = Panel("ZVD", A_LABEL, PERCENT_OF_BANGBANG, [
        _theory("exact, ζ = 0.0132", th["a"], th["percent_of_bangbang"], "zvd"),
        _theory("(1 + cos(π/a))/2 (ζ = 0)", th["a"], th["paper_closed_form_percent"], "zvd", "dashed"),
        _sim("eq. (1) simulated", ds["a"], sim["percent_of_bangbang"], "zvd"),
    ], vlines=[(1.0, "a = 1"), (1.0 / 3.0, "a = 1/3")],
        secondary_x=("paper's a′ = 2π/(T₁ω) = 2a·√(1 − ζ²)", 2.0 * float(np.sqrt(1.0 - zeta**2))))
    return FigureData("fig10_zvd_vs_a", "Fig. 10: ZVD against a = ω₁/ω",
                      "ZVD designed for a·f on the paper's axis; % of the bang-bang's residual, each at its own T_f."
                      " Zeros at a = 1, 1/3, 1/5 (top axis: the paper's a′ with ω₁ = 2π/T₁, T₁ the second impulse"
                      " time, whose zeros are a′ = 2, 2/3, 2/5).", [panel])


def figure_11(numbers: dict[str, Any]) -> FigureData:
    ds = numbers["design_sweep"]
    series = []
    for law in ("jerk", "zv", "zvd"):
        th = ds["theory"][law]
        series.append(_theory(f"{_name(law)}: exact", th["a"], th["percent_of_bangbang"], law))
        series.append(_sim(f"{_name(law)}: eq. (1)", ds["a"], ds["simulation"][law]["percent_of_bangbang"], law))
        series.append(_sim(f"{_name(law)}: two-mass load", ds["a_two_mass"],
                           ds["two_mass_load"][law]["percent_of_bangbang"], law, "hollow"))
    panel = Panel("jerk law, ZV and ZVD", A_LABEL, PERCENT_OF_BANGBANG, series, vlines=[(1.0, "a = 1")])
    return FigureData("fig11_law_comparison", "Fig. 11: jerk law, ZV and ZVD compared",
                      "% of the time-optimal bang-bang's residual on the same plant, each at its own T_f. Filled"
                      " markers: eq. (1); hollow: the two-mass axis, load side (normalised to its own bang-bang).",
                      [panel])


def figure_12(numbers: dict[str, Any]) -> FigureData:
    ds = numbers["design_sweep"]
    band_mm = 1e3 * numbers["cycle_times"]["band_m"]
    series = []
    for law in ("jerk", "zv", "zvd"):
        th = ds["theory"][law]
        series.append(_theory(f"{_name(law)}: T_f (closed form)", th["a"], th["duration_s"], law))
        series.append(_sim(f"{_name(law)}: cycle time", ds["a"], ds["simulation"][law]["cycle_time_s"], law))
    against_a = Panel(f"(a) cycle time ({band_mm:.1f} mm band) against a", A_LABEL, "time from the start of the move, s",
                      series, vlines=[(1.0, "a = 1")], legend_loc="outside")
    laws = numbers["cycle_times"]["laws"]
    names = list(laws)
    idx = list(range(len(names)))
    bars = Panel(f"(b) every law tuned to the mode ({band_mm:.1f} mm band)", "law", "time from the start of the move, s", [
        _theory("T_f, planned", idx, [laws[n]["duration_s"] for n in names], "theory"),
        _theory("T_f, closed form", idx, [laws[n]["closed_form_duration_s"] or np.nan for n in names], "closed", "dashed"),
        _theory("T_f, as printed", idx, [laws[n]["printed_duration_s"] or np.nan for n in names], "printed", "dotted"),
        _sim("cycle time, eq. (1) k_fv = 1", idx, [laws[n]["cycle_time_s"] for n in names], "kfv1"),
        _sim("cycle time, eq. (1) k_fv = 0", idx, [laws[n]["cycle_time_kfv0_s"] for n in names], "kfv0"),
        _sim("cycle time, two-mass load", idx, [laws[n]["two_mass_load_cycle_time_s"] for n in names], "load", "hollow"),
    ], categories=names, ylim=(0.85, 1.75), legend_loc="outside")
    traces = numbers["cycle_times"]["traces"]
    trace_series = [Series(_name(law), "trace", tr["t"], 1e3 * np.asarray(tr["abs_error_m"]), "", law)
                    for law, tr in traces.items()]
    zoom = Panel("(c) approach to the target, eq. (1) k_fv = 1", "time, s", "|x − x_target|, mm", trace_series,
                 yscale="log", hlines=[(band_mm, f"{band_mm:.1f} mm band")], ylim=(1e-4, 1e3), xlim=(0.6, 4.5),
                 legend_loc="outside")
    ratios = Panel("(d) over the zero-vibration bound (law optimal)", "law", "time over the bound's, s/s", [
        _theory("T_f / bound T_f", idx, [laws[n].get("duration_over_bound", np.nan) for n in names], "theory"),
        _sim("cycle time / bound's cycle time", idx, [laws[n].get("cycle_time_over_bound", np.nan) for n in names],
             "kfv1"),
    ], categories=names, hlines=[(1.0, "bound")], ylim=(0.95, 1.5), legend_loc="outside")
    return FigureData("fig12_cycle_time", "Fig. 12: cycle time of the laws",
                      "Cycle time: first instant after which |x − x_target| stays within 0.2 mm, from the start of the"
                      " move. Lines/ticks: T_f, when the reference stops (theory); markers: simulation. (d): every"
                      " law over the bound, the shortest move with zero residual at the mode (law optimal).",
                      [against_a, bars, zoom, ratios])


def figure_smooth(numbers: dict[str, Any]) -> FigureData:
    sm = numbers["smooth_laws"]
    th = sm["theory"]
    sine = Panel("(a) sine law, eq. (2)", "τ = T_f·f (duration in mode periods)", "residual / x̄_ref", [
        _theory("|sin(πτ)/(πτ(τ² − 1))| (corrected)", th["tau"], th["sine"], "sine"),
        _theory("eq. (2) as printed", th["tau"], th["sine_printed"], "printed", "dashed"),
        _sim("eq. (1), ζ = 0", sm["tau"], sm["laws"]["sine"]["undamped"], "sine"),
        _sim("eq. (1), ζ = 0.0132", sm["tau"], sm["laws"]["sine"]["damped"], "sine", "hollow"),
    ], yscale="log", ylim=(1e-5, 2.0))
    others = []
    closed_forms = {"square_sine": "16 sin²(πτ/2)/(π²τ²|τ² − 4|)", "minjerk": "eq. (4)"}
    for law, label in closed_forms.items():
        others.append(_theory(f"{_name(law)}: {label}", th["tau"], th[law], law))
        others.append(_sim(f"{_name(law)}: eq. (1), ζ = 0", sm["tau"], sm["laws"][law]["undamped"], law))
        others.append(_sim(f"{_name(law)}: ζ = 0.0132", sm["tau"], sm["laws"][law]["damped"], law, "hollow"))
    poly = Panel("(b) square sine and the min-jerk polynomial, eq. (4)", "τ = T_f·f (duration in mode periods)",
                 "residual / x̄_ref", others, yscale="log", ylim=(1e-5, 2.0))
    return FigureData("fig_eq2_eq4_smooth_laws", "Eqs. (2) and (4): smooth laws against duration",
                      "Residual amplitude after T_f as a fraction of the distance, on eq. (1) with k_fv = 1 (servo"
                      " factor 1). Each law lasts τ mode periods (its acceleration limit set to bind).", [sine, poly])


def figure_band_frontier(numbers: dict[str, Any]) -> FigureData:
    bf = numbers["band_frontier"]
    pct = 100 * bf["band_fraction"]
    series = [_theory(f"{_name(law)}: the shortest move for each tolerance (LP frontier)", f["worst"], f["duration_s"],
                      law) for law, f in bf["frontier"].items()]
    points: list[tuple[list[str], float, float]] = []  # laws at one spot (within 2 %) share a marker and a name
    for law, p in bf["laws"].items():
        if p["worst"] is None or not p["worst"] < 3.0:
            continue
        near = next((q for q in points if abs(q[1] / p["worst"] - 1) < 0.02 and abs(q[2] / p["duration_s"] - 1) < 0.02),
                    None)
        if near is None:
            points.append(([law], p["worst"], p["duration_s"]))
        else:
            near[0].append(law)
    series += [_sim(", ".join(_name(law) for law in laws), [worst], [duration], laws[0])
               for laws, worst, duration in points]
    panel = Panel(f"T_f against the worst residual over ±{pct:.0f} % of the mode",
                  f"worst residual over ±{pct:.0f} %, a_max/ω² (one unshaped acceleration jump = 1)",
                  "T_f, s", series, yscale="linear", legend_loc="upper right", xscale="log", label_points=True)
    return FigureData("fig_band_frontier", f"T_f against the band residual (±{pct:.0f} %)",
                      "Every law on the paper's move: its duration against its worst residual over the band (241"
                      " frequencies, the samples as streamed; flexaxis_planner.band_residual). Line: the band-robust"
                      " optimal law swept over its tolerance, the shortest move for each worst residual; markers:"
                      " every other law with its default options.", [panel])


def build_figures(numbers: dict[str, Any]) -> list[FigureData]:
    """Every figure of the study, in the paper's order."""
    return [figure_04(numbers), figure_07(numbers), figure_09(numbers), figure_10(numbers), figure_11(numbers),
            figure_12(numbers), figure_smooth(numbers), figure_band_frontier(numbers)]
