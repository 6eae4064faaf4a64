"""The time-optimal zero-vibration law ``optimal``: planning time, duration against the bound, residual.

- planning time per move, cold (the move cache cleared, a distinct distance per move; the LP
  starts from the basis of the previous LP of its shape, as in service), and without any basis,
  against ZV planning the same moves in the same run (ratio optimal / ZV), and warm
  (the same move again: cached);
- duration on the paper's 900 mm move (2 m/s, 4 m/s², 9.8 Hz, ζ 0.0132), with and without
  j_max = 100 m/s³, over the independent bound (``test/planner/planner_reference``: a
  programme formulated apart, finer discretisation, plain bisection);
- residual after the move on the project's plant simulation (eq. (1), ``ReducedModel``,
  k_v 14, k_fv 1), fitted by the project's metrics with the mode known, over bang-bang's;
- the band-robust law ``optimal_robust``: the frontier (T_f against the worst residual over ±20 % of the
  mode, ``band_residual``, in units of a_max/ω², 241 frequencies, on the streamed samples) with every
  shaper's point beside it; at SI's (EI's) own worst residual over ±20 % and ZVD's over ±10 %, the
  duration over the shaper's and over an independent bound (``planner_reference.band_bound``: velocity
  nodes, Gauss-Legendre integrals, a 24-gon around the circle at 61 frequencies, bisection).

Run: ``.venv/bin/python bench/bench_optimal.py [--moves N] [--hogs N]`` (``--hogs``: that many
bounded CPU hogs, ``flexaxis_sim.graph.load.CpuHogs``, run beside it).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from flexaxis_planner.band_residual import worst_band_residual
from flexaxis_planner.bases import highs_lp
from flexaxis_planner.bases import optimal as optimal_base
from flexaxis_planner.laws import plan
from flexaxis_planner.machine import Limits, Mode
from flexaxis_sim.graph.load import CpuHogs
from flexaxis_sim.measure.metrics import move_metrics
from flexaxis_sim.plant.reduced import ReducedModel

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "test" / "planner"))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "test"))
from planner_reference import band_bound, zero_vibration_bound  # noqa: E402

DISTANCE = 0.9
DT = 1e-3
MODE = Mode(9.8, 0.0132)


def _clear(bases: bool = False) -> None:
    """Forget planned moves (and with ``bases`` the LP's warm-start bases too: a first move ever)."""
    optimal_base._shortest.cache_clear()
    optimal_base._at_duration.cache_clear()
    optimal_base._band_limited.cache_clear()
    if bases:
        highs_lp._BASES.clear()


def _counting_lps() -> list[int]:
    """Count the LPs (``peak_scale`` calls) the optimal laws solve: a load-free measure of planning work."""
    count = [0]
    solve = optimal_base.peak_scale

    def counted(*args, **kwargs):
        count[0] += 1
        return solve(*args, **kwargs)

    optimal_base.peak_scale = counted
    return count


def planning_times(moves: int) -> dict[str, float]:
    """Median cold planning time (ms) of optimal, optimal_robust and ZV on the same distinct moves; LPs per move."""
    out: dict[str, list[float]] = {"optimal": [], "optimal_robust": [], "zv": []}
    lps: dict[str, list[int]] = {"optimal": [], "optimal_robust": [], "zv": []}
    count = _counting_lps()
    distances = np.linspace(0.3, 0.95, moves)
    for law in out:
        plan(law, 0.0, 0.5, Limits(2.0, 4.0), MODE, DT)  # imports, first call
    for d in distances:
        for law in out:
            _clear()
            count[0] = 0
            start = time.perf_counter()
            plan(law, 0.0, float(d), Limits(2.0, 4.0), MODE, DT)
            out[law].append(time.perf_counter() - start)
            lps[law].append(count[0])
    res = {f"cold_ms[{law}]": statistics.median(v) * 1e3 for law, v in out.items()}
    res |= {f"lps[{law}]": statistics.median(v) for law, v in lps.items()}
    res |= {f"ms_per_lp[{law}]": statistics.median(v) * 1e3 / max(statistics.median(lps[law]), 1)
            for law, v in out.items() if law != "zv"}
    res["cold_max_ms[optimal]"] = max(out["optimal"]) * 1e3
    for law in ("optimal", "optimal_robust"):
        first = []
        for d in distances:
            _clear(bases=True)
            start = time.perf_counter()
            plan(law, 0.0, float(d), Limits(2.0, 4.0), MODE, DT)
            first.append(time.perf_counter() - start)
        res[f"first_ms[{law}]"] = statistics.median(first) * 1e3
    samples = []
    for _ in range(moves):
        start = time.perf_counter()
        plan("optimal", 0.0, DISTANCE, Limits(2.0, 4.0), MODE, DT)
        samples.append(time.perf_counter() - start)
    res["warm_ms[optimal]"] = statistics.median(samples) * 1e3
    return res


def _residual(position: np.ndarray, t_f: float) -> float:
    model = ReducedModel(9.8, 0.0132, kv=14.0, kfv=1.0)
    tail = np.full(int(3.0 / DT), position[-1])
    ref = np.concatenate([position, tail])
    x = model.simulate(ref, DT)
    t = np.arange(ref.size) * DT
    m = move_metrics(t, ref, x, float(position[-1]), frequency_hz=9.8, damping_ratio=0.0132, kv=14.0,
                     t_final=t_f)
    return float(m.residual_vibration_m)


def bound_and_residual() -> list[dict[str, float | str | None]]:
    rows: list[dict[str, float | str | None]] = []
    bang = plan("bangbang", 0.0, DISTANCE, Limits(2.0, 4.0), dt=DT)
    bang_residual = _residual(bang.position, bang.duration_s)
    for law, robust in (("optimal", False),):
        for jerk in (None, 100.0):
            traj = plan(law, 0.0, DISTANCE, Limits(2.0, 4.0, jerk), MODE, DT)
            bound = zero_vibration_bound(DISTANCE, 2.0, 4.0, jerk, [(9.8, 0.0132)], robust, lower=0.9, upper=1.2)
            rows.append({"law": law, "max_jerk": jerk, "duration_s": traj.duration_s, "bound_s": bound,
                         "ratio": traj.duration_s / bound,
                         "residual_over_bangbang": _residual(traj.position, traj.duration_s) / bang_residual})
    return rows


FRONTIER_TOLERANCES = (0.01, 0.02, 0.03, 0.05, 0.08, 0.134, 0.2, 0.35, 0.6)
POINT_LAWS = ("bangbang", "zv", "zvd", "zvdd", "mzv", "ei", "2hump_ei", "si", "optimal", "jerk")


def _band(fraction: float) -> list[tuple[float, float, float]]:
    return [(MODE.frequency_hz * (1 - fraction), MODE.frequency_hz * (1 + fraction), MODE.damping_ratio)]


def band_frontier(fraction: float = 0.2) -> tuple[list[dict[str, float]], list[dict[str, float | str]]]:
    """The paper's move: optimal_robust's (T_f, worst residual) per tolerance, and every other law's point."""
    curve = []
    for tol in FRONTIER_TOLERANCES:
        tr = plan("optimal_robust", 0.0, DISTANCE, Limits(2.0, 4.0), MODE, DT, tolerance=tol, band_fraction=fraction)
        curve.append({"tolerance": tol, "duration_s": tr.duration_s,
                      "worst": worst_band_residual(tr.position, DT, _band(fraction), 4.0),
                      "fallback": tr.metadata.get("fallback", {}).get("law")})
    points: list[dict[str, float | str]] = []
    for law in POINT_LAWS:
        tr = plan(law, 0.0, DISTANCE, Limits(2.0, 4.0), MODE, DT)
        points.append({"law": law, "duration_s": tr.duration_s,
                       "worst": worst_band_residual(tr.position, DT, _band(fraction), 4.0)})
    return curve, points


def band_comparison() -> list[dict[str, float | str]]:
    """At each shaper's own worst band residual: optimal_robust's duration over the shaper's and the bound."""
    rows: list[dict[str, float | str]] = []
    for shaper, fraction in (("si", 0.2), ("ei", 0.2), ("zvd", 0.1)):
        shaped = plan(shaper, 0.0, DISTANCE, Limits(2.0, 4.0), MODE, DT)
        worst = worst_band_residual(shaped.position, DT, _band(fraction), 4.0)
        ours = plan("optimal_robust", 0.0, DISTANCE, Limits(2.0, 4.0), MODE, DT, tolerance=worst,
                    band_fraction=fraction)
        bound = band_bound(DISTANCE, 2.0, 4.0, _band(fraction), worst, lower=0.95, upper=1.1)
        rows.append({"shaper": shaper, "fraction": fraction, "tolerance": worst, "shaper_s": shaped.duration_s,
                     "ours_s": ours.duration_s, "ours_worst": worst_band_residual(ours.position, DT, _band(fraction), 4.0),
                     "bound_s": bound, "shorter": 1.0 - ours.duration_s / shaped.duration_s,
                     "over_bound": ours.duration_s / bound - 1.0})
    return rows


def demo_cases() -> list[dict[str, float | str]]:
    """The demo's three stiffness cases offline (``TwoMassAxis``, stiffness ×0.7, ×1, ×1.3, the load's residual and
    cycle time): SI at the demo's settings (tolerance 0.05, insensitivity 0.3) against optimal_robust over the
    same ±30 % at tolerance 0.05 and 0.02."""
    from flexaxis_sim.plant.two_mass import TwoMassAxis
    from flexaxis_sim.study.measurement import measure
    from flexaxis_sim.study.scenario import paper_scenario

    sc = paper_scenario()
    mode, limits = Mode(sc.frequency_hz, sc.damping_ratio), Limits(sc.max_velocity, sc.max_acceleration)
    refs = {f"{law} {tol:g}": plan(law, 0.0, sc.distance_m, limits, mode, sc.dt, tolerance=tol, band_fraction=0.3)
            for law, tol in (("si", 0.05), ("optimal_robust", 0.05), ("optimal_robust", 0.02))}
    rows: list[dict[str, float | str]] = []
    for scale in (0.7, 1.0, 1.3):
        m, _ = measure([TwoMassAxis(stiffness_scale=scale)], list(refs.values()), sc, output="load")
        for (name, ref), mm in zip(refs.items(), m[0]):
            rows.append({"law": name, "stiffness_scale": scale, "duration_s": ref.duration_s,
                         "residual_m": mm.residual_m, "cycle_time_s": mm.cycle_time_s})
    return rows


def robust_planning_ms(moves: int) -> dict[str, float]:
    """optimal_robust on the paper's move: median cold (caches cleared, learned cuts kept), and cached."""
    cold = []
    for _ in range(moves):
        _clear()
        start = time.perf_counter()
        plan("optimal_robust", 0.0, DISTANCE, Limits(2.0, 4.0), MODE, DT)
        cold.append(time.perf_counter() - start)
    warm = []
    for _ in range(moves):
        start = time.perf_counter()
        plan("optimal_robust", 0.0, DISTANCE, Limits(2.0, 4.0), MODE, DT)
        warm.append(time.perf_counter() - start)
    return {"cold_ms": statistics.median(cold) * 1e3, "cached_ms": statistics.median(warm) * 1e3}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--moves", type=int, default=12)
    parser.add_argument("--hogs", type=int, default=0, help="CPU hogs beside the planning-time measurement")
    args = parser.parse_args()
    if args.hogs > 0:
        with CpuHogs(args.hogs, max_s=120.0):
            times = planning_times(args.moves)
    else:
        times = planning_times(args.moves)
    print(f"optimal law: {args.moves} distinct moves 0.3..0.95 m, median cold planning time "
          f"({args.hogs} CPU hogs beside it; load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores)")
    for law in ("optimal", "optimal_robust", "zv"):
        lp = "" if law == "zv" else (f"  ({times[f'lps[{law}]']:g} LPs per move, "
                                      f"{times[f'ms_per_lp[{law}]']:.1f} ms per LP with its set-up)")
        print(f"  {law:<15} {times[f'cold_ms[{law}]']:8.2f} ms{lp}")
    print(f"  optimal / zv = {times['cold_ms[optimal]'] / times['cold_ms[zv]']:.1f}, "
          f"optimal_robust / zv = {times['cold_ms[optimal_robust]'] / times['cold_ms[zv]']:.1f}; "
          f"slowest optimal move {times['cold_max_ms[optimal]']:.1f} ms; cached (same move again) "
          f"{times['warm_ms[optimal]']:.3f} ms")
    print(f"  without a warm-start basis (the first move of its LP shape): optimal {times['first_ms[optimal]']:.2f} ms, "
          f"optimal_robust {times['first_ms[optimal_robust]']:.2f} ms")
    print(f"{DISTANCE * 1e3:.0f} mm move: duration over the independent bound, residual (eq. (1) simulated, "
          f"fitted) over bang-bang's")
    for row in bound_and_residual():
        jerk = "none" if row["max_jerk"] is None else f"{row['max_jerk']:g}"
        print(f"  {row['law']:<15} j_max {jerk:>5}: T {row['duration_s']:.4f} s, bound {row['bound_s']:.4f} s, "
              f"ratio {row['ratio']:.4f}, residual / bang-bang {row['residual_over_bangbang']:.2e}")
    robust = robust_planning_ms(args.moves)
    print(f"optimal_robust on the {DISTANCE * 1e3:.0f} mm move: median cold {robust['cold_ms']:.1f} ms, "
          f"cached {robust['cached_ms']:.3f} ms")
    curve, points = band_frontier()
    print("frontier over ±20 % (worst residual in a_max/omega^2 on the streamed samples, 241 frequencies):")
    for c in curve:
        note = f" (fell back on {c['fallback']})" if c["fallback"] else ""
        print(f"  optimal_robust tolerance {c['tolerance']:<6g} T_f {c['duration_s']:.4f} s, worst {c['worst']:.4f}{note}")
    for pnt in points:
        print(f"  {pnt['law']:<14} T_f {pnt['duration_s']:.4f} s, worst {pnt['worst']:.4f}")
    print("at the shaper's own worst band residual (bound: planner_reference.band_bound):")
    for r in band_comparison():
        print(f"  {r['shaper']:<4} ±{r['fraction'] * 100:.0f} %: tolerance {r['tolerance']:.4f}, {r['shaper']} "
              f"{r['shaper_s']:.4f} s, optimal_robust {r['ours_s']:.4f} s (worst {r['ours_worst']:.4f}), "
              f"{100 * r['shorter']:.1f} % shorter; bound {r['bound_s']:.4f} s, {100 * r['over_bound']:+.2f} % over it")
    print("the demo's stiffness cases offline (two-mass axis, load), band ±30 %:")
    for r in demo_cases():
        print(f"  {r['law']:<20} stiffness ×{r['stiffness_scale']:.1f}: T_f {r['duration_s']:.4f} s, "
              f"residual {r['residual_m'] * 1e3:.4f} mm, cycle {r['cycle_time_s']:.3f} s")
    if not math.isfinite(times["cold_ms[optimal]"]):
        raise SystemExit(1)


if __name__ == "__main__":
    main()
