"""PNG figures of an analysis: each move against time, and the metrics by law.

Drawn with matplotlib's object API on the Agg canvas (no pyplot, no global state), with a
fixed layout (matplotlib's automatic layouts double the drawing time):

- ``<law>_<case>.png`` (:func:`figure_names`): reference and measured position; the error
  x_ref - x in mm with T_f marked; x - target in mm with the cycle-time band (0.2 mm) and
  the cycle time.
- ``by_law.png``: residual vibration, cycle time and cycle time over the zero-vibration bound
  (:mod:`flexaxis_sim.analysis.bound`) per law, bars grouped by case when
  there are several; a bar is the mean over the moves, its whisker spans min to max (drawn
  when there are several). The residual panel draws the band as a line, and a residual
  below the measurement floor (:func:`measurement_floor_m`) as a marker on the floor instead
  of a bar, so that round-off on a log scale does not pass for a vibration.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from flexaxis_sim.analysis.bound import over_bound
from flexaxis_sim.analysis.results import Analysis, MoveAnalysis

__all__ = ["figure_names", "file_label", "law_figure", "measurement_floor_m", "move_figure", "move_title",
           "pick_moves", "write_figures"]

DPI = 100
FLOOR_FRACTION_OF_BAND = 0.01
"""The measurement floor as a fraction of the cycle-time band: 2 µm with the paper's 0.2 mm band.
A residual below it is a hundred times too small to decide a cycle time, and under the resolution of
a typical machine's encoder: the chart marks it as below the floor instead of drawing its size."""


def measurement_floor_m(band_m: float) -> float:
    """Residual vibration below which the by-law chart draws a 'below floor' marker: 1 % of the band."""
    return FLOOR_FRACTION_OF_BAND * band_m


def move_title(move: MoveAnalysis, band_m: float) -> str:
    """'law, case' (the joint too when it is not the case's name), the move number, residual (or that it is
    below the measurement floor) and cycle time."""
    where = ", ".join(part for part in (move.case, move.joint if move.joint != move.case else "") if part)
    residual = float(move.values["residual_vibration_m"])
    cycle = float(move.values["cycle_time_s"])
    floor = measurement_floor_m(band_m)
    residual_text = f"{residual * 1e3:.3g} mm" if math.isfinite(residual) else "not measured"
    if residual < floor:
        residual_text = f"below the floor ({floor * 1e3:.3g} mm)"
    cycle_text = f"{cycle:.3f} s" if math.isfinite(cycle) else "not settled"
    return (f"{move.law}" + (f", {where}" if where else "") + f" (move {move.values['move_id']}): "
            f"residual {residual_text}, cycle time {cycle_text}")


def pick_moves(moves: Sequence[MoveAnalysis], limit: int) -> list[MoveAnalysis]:
    """At most ``limit`` moves with samples: the first of each (law, case) first, then the others, in order."""
    candidates = [m for m in moves if m.samples is not None and m.samples.t.size]
    chosen: list[int] = []
    seen: set[tuple[str, str]] = set()
    for i, move in enumerate(candidates):
        key = (move.law, move.case)
        if key not in seen and len(chosen) < limit:
            seen.add(key)
            chosen.append(i)
    for i in range(len(candidates)):
        if len(chosen) >= limit:
            break
        if i not in chosen:
            chosen.append(i)
    return [candidates[i] for i in sorted(chosen)]


def _save(figure: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(figure)
    figure.savefig(path, dpi=DPI)
    return path


def move_figure(move: MoveAnalysis, band_m: float, path: Path) -> Path:
    """One move's reference, measured position, error and band (module docstring)."""
    samples = move.samples
    if samples is None or not samples.t.size:
        raise ValueError(f"move {move.values['move_id']} ({move.joint}) has no samples to plot")
    t, ref, pos = samples.t, samples.reference, samples.position
    target = float(move.values["target_m"])
    t_final = float(move.values["duration_s"])
    cycle = float(move.values["cycle_time_s"])
    figure = Figure(figsize=(8, 7.5))
    figure.subplots_adjust(left=0.1, right=0.97, top=0.94, bottom=0.07, hspace=0.1)
    top, middle, bottom = figure.subplots(3, 1, sharex=True)
    top.plot(t, ref, "--", lw=1.2, label="reference")
    top.plot(t, pos, lw=1.0, label="measured")
    top.set_ylabel("position (m)")
    top.legend(loc="lower right")
    middle.plot(t, (ref - pos) * 1e3, lw=1.0, color="C2")
    middle.set_ylabel("x_ref - x (mm)")
    deviation = (pos - target) * 1e3
    bottom.plot(t, deviation, lw=1.0, color="C1")
    band_mm = band_m * 1e3
    bottom.axhspan(-band_mm, band_mm, color="C2", alpha=0.2, label=f"band ±{band_mm:g} mm")
    after = deviation[t >= t_final] if np.any(t >= t_final) else deviation
    span = max(5 * band_mm, float(np.max(np.abs(after))) * 1.2 if after.size else 0.0)
    bottom.set_ylim(-span, span)
    bottom.set_ylabel("x - target (mm)")
    bottom.set_xlabel("time from the move's first setpoint (s)")
    for axes in (top, middle, bottom):
        axes.axvline(t_final, color="k", lw=0.8, ls=":", label="T_f")
        axes.grid(True, alpha=0.3)
    if math.isfinite(cycle):
        bottom.axvline(cycle, color="C3", lw=0.8, label=f"cycle time {cycle:.3f} s")
    bottom.legend(loc="upper right", fontsize="small")
    figure.suptitle(move_title(move, band_m))
    return _save(figure, path)


def _grouped(analysis: Analysis, key: str | Callable[[MoveAnalysis], float]
             ) -> tuple[list[str], list[str], dict[tuple[str, str], list[float]]]:
    laws = list(dict.fromkeys(m.law for m in analysis.moves))
    cases = list(dict.fromkeys(m.case for m in analysis.moves))
    values: dict[tuple[str, str], list[float]] = {}
    for m in analysis.moves:
        value = float(key(m) if callable(key) else m.values[key])
        if math.isfinite(value):
            values.setdefault((m.law, m.case), []).append(value)
    return laws, cases, values


def _bars(axes: Any, analysis: Analysis, key: str | Callable[[MoveAnalysis], float], scale: float, label: str,
          floor: float | None = None) -> None:
    """Bars of ``key`` per law, grouped by case; with ``floor`` (in mm, the scaled unit), a log axis on
    which a mean below the floor is a marker on it instead of a bar."""
    laws, cases, values = _grouped(analysis, key)
    width = 0.8 / max(len(cases), 1)
    x = np.arange(len(laws))
    below: list[tuple[float, str]] = []
    for c, case in enumerate(cases):
        means, low, high = [], [], []
        centres = x + (c - (len(cases) - 1) / 2) * width
        for i, law in enumerate(laws):
            group = np.array(values.get((law, case), []), dtype=float) * scale
            mean = float(np.mean(group)) if group.size else math.nan
            if floor is not None and mean < floor:
                below.append((float(centres[i]), f"C{c}"))
                mean = math.nan
            spread = group.size > 1 and math.isfinite(mean)
            means.append(mean)
            low.append(mean - float(np.min(group)) if spread else 0.0)
            high.append(float(np.max(group)) - mean if spread else 0.0)
        axes.bar(centres, means, width, yerr=[low, high] if any(low) or any(high) else None, capsize=2,
                 label=case or "(no case)", color=f"C{c}")
    axes.set_xticks(x, laws, rotation=30, ha="right")
    axes.set_ylabel(label)
    axes.grid(True, axis="y", alpha=0.3)
    if floor is not None:
        axes.set_yscale("log")
        axes.axhline(floor, color="0.4", lw=0.8, ls=":", label=f"floor {floor:.3g} mm")
        for centre, color in below:
            axes.plot(centre, floor, marker="v", ms=8, color=color, ls="none")
            axes.annotate("below floor", (centre, floor), xytext=(0, 7), textcoords="offset points", ha="center",
                          va="bottom", rotation=90, fontsize="x-small", color="0.25")
        axes.set_ylim(bottom=floor / 2)
    axes.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)


def law_figure(analysis: Analysis, path: Path) -> Path:
    """Residual vibration (mm) and cycle time (s) per law, grouped by case (module docstring)."""
    if not analysis.moves:
        raise ValueError("the analysis has no moves to plot")
    band_mm = analysis.settings["band_m"] * 1e3
    figure = Figure(figsize=(max(7.5, 3.0 + 0.9 * len({m.law for m in analysis.moves})), 10))
    figure.subplots_adjust(left=0.1, right=0.72, top=0.94, bottom=0.09, hspace=0.55)
    top, bottom, ratio = figure.subplots(3, 1)
    top.axhline(band_mm, color="C3", lw=1.0, ls="--", label=f"band ±{band_mm:g} mm")
    _bars(top, analysis, "residual_vibration_m", 1e3, "residual vibration (mm)",
          floor=measurement_floor_m(analysis.settings["band_m"]) * 1e3)
    _bars(bottom, analysis, "cycle_time_s", 1.0, "cycle time (s)")
    ratio.axhline(1.0, color="0.3", lw=1.0, ls="--", label="bound (law optimal's T_f)")
    _bars(ratio, analysis, lambda m: over_bound(m, "cycle_time_s"), 1.0, "cycle time / bound")
    ratio.set_ylim(bottom=0.0)
    unsettled = sum(1 for m in analysis.moves if not m.values.get("settled"))
    figure.suptitle("Residual vibration, cycle time and cycle time over the zero-vibration bound by law"
                    + (f" ({unsettled} moves not settled, left out of the cycle times)" if unsettled else ""))
    return _save(figure, path)


def file_label(text: str) -> str:
    """``text`` as a file-name part, one rule for every sign: '%' -> 'pct'; letters, digits, '+', '-',
    '.' and '_' kept; any other run -> '_' ('stiffness-30%' -> 'stiffness-30pct', 'stiffness+30%' ->
    'stiffness+30pct')."""
    return re.sub(r"[^A-Za-z0-9_.+-]+", "_", text.replace("%", "pct")) or "_"


def figure_names(moves: Sequence[MoveAnalysis]) -> list[str]:
    """A file name per move: '<law>_<case>' (the joint added when it is not the case's name), then
    '_move<id>' for a name already taken, '.png'."""
    names, taken = [], set()
    for move in moves:
        parts = [move.law, move.case, move.joint if move.joint != move.case else ""]
        stem = "_".join(file_label(p) for p in parts if p)
        if stem in taken:
            stem = f"{stem}_move{move.values['move_id']}"
        taken.add(stem)
        names.append(f"{stem}.png")
    return names


def write_figures(analysis: Analysis, directory: Path, *, max_move_figures: int = 16) -> dict[str, Any]:
    """by_law.png and at most ``max_move_figures`` move figures; {'by_law': path or None, 'moves': [...]}."""
    out: dict[str, Any] = {"by_law": None, "moves": []}
    if analysis.moves:
        out["by_law"] = law_figure(analysis, directory / "by_law.png")
    chosen = pick_moves(analysis.moves, max_move_figures)
    for move, name in zip(chosen, figure_names(chosen)):
        out["moves"].append(move_figure(move, analysis.settings["band_m"], directory / name))
    return out
