"""PNG figures of an analysis: each move against time, and the metrics by law.

Drawn with matplotlib's object API on the Agg canvas (no pyplot, no global state), with a
fixed layout (matplotlib's automatic layouts double the drawing time):

- ``move_<id>_<joint>.png``: reference and measured position; the error x_ref - x in mm
  with T_f marked; x - target in mm with the cycle-time band (0.2 mm) and the cycle time.
- ``by_law.png``: residual vibration and cycle time per law, bars grouped by case when
  there are several; a bar is the mean over the moves, its whisker spans min to max.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from flexaxis_sim.analysis.results import Analysis, MoveAnalysis

__all__ = ["file_label", "law_figure", "move_figure", "pick_moves", "write_figures"]

DPI = 100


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
    residual = float(move.values["residual_vibration_m"])
    case = f", {move.case}" if move.case else ""
    figure.suptitle(
        f"move {move.values['move_id']} {move.law}{case} ({move.joint}): "
        f"residual {residual * 1e3:.3g} mm, cycle " + (f"{cycle:.3f} s" if math.isfinite(cycle) else "not settled")
    )
    return _save(figure, path)


def _grouped(analysis: Analysis, key: str) -> tuple[list[str], list[str], dict[tuple[str, str], list[float]]]:
    laws = list(dict.fromkeys(m.law for m in analysis.moves))
    cases = list(dict.fromkeys(m.case for m in analysis.moves))
    values: dict[tuple[str, str], list[float]] = {}
    for m in analysis.moves:
        value = float(m.values[key])
        if math.isfinite(value):
            values.setdefault((m.law, m.case), []).append(value)
    return laws, cases, values


def _bars(axes: Any, analysis: Analysis, key: str, scale: float, label: str) -> None:
    laws, cases, values = _grouped(analysis, key)
    width = 0.8 / max(len(cases), 1)
    x = np.arange(len(laws))
    positive: list[float] = []
    for c, case in enumerate(cases):
        means, low, high = [], [], []
        for law in laws:
            group = np.array(values.get((law, case), []), dtype=float) * scale
            mean = float(np.mean(group)) if group.size else math.nan
            means.append(mean)
            low.append(mean - float(np.min(group)) if group.size else 0.0)
            high.append(float(np.max(group)) - mean if group.size else 0.0)
            positive += [v for v in group.tolist() if v > 0]
        axes.bar(x + (c - (len(cases) - 1) / 2) * width, means, width, yerr=[low, high], capsize=2,
                 label=case or "(no case)")
    axes.set_xticks(x, laws, rotation=30, ha="right")
    axes.set_ylabel(label)
    axes.grid(True, axis="y", alpha=0.3)
    if positive and max(positive) > 100 * min(positive):
        axes.set_yscale("log")
    if len(cases) > 1:
        axes.legend(fontsize="small")


def law_figure(analysis: Analysis, path: Path) -> Path:
    """Residual vibration (mm) and cycle time (s) per law, grouped by case (module docstring)."""
    if not analysis.moves:
        raise ValueError("the analysis has no moves to plot")
    figure = Figure(figsize=(max(6.0, 1.0 + 0.9 * len({m.law for m in analysis.moves})), 7))
    figure.subplots_adjust(left=0.14, right=0.97, top=0.93, bottom=0.12, hspace=0.45)
    top, bottom = figure.subplots(2, 1)
    _bars(top, analysis, "residual_vibration_m", 1e3, "residual vibration (mm)")
    _bars(bottom, analysis, "cycle_time_s", 1.0, "cycle time (s)")
    unsettled = sum(1 for m in analysis.moves if not m.values.get("settled"))
    figure.suptitle("by law" + (f" ({unsettled} moves not settled, left out of the cycle times)" if unsettled else ""))
    return _save(figure, path)


def file_label(text: str) -> str:
    """``text`` as a file-name part: '%' -> 'pct', '+' -> 'plus', other unsafe runs -> '_'."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text.replace("%", "pct").replace("+", "plus")) or "_"


def write_figures(analysis: Analysis, directory: Path, *, max_move_figures: int = 16) -> dict[str, Any]:
    """by_law.png and at most ``max_move_figures`` move figures; {'by_law': path or None, 'moves': [...]}."""
    out: dict[str, Any] = {"by_law": None, "moves": []}
    if analysis.moves:
        out["by_law"] = law_figure(analysis, directory / "by_law.png")
    for move in pick_moves(analysis.moves, max_move_figures):
        name = f"move_{move.values['move_id']}_{file_label(move.joint)}.png"
        out["moves"].append(move_figure(move, analysis.settings["band_m"], directory / name))
    return out
