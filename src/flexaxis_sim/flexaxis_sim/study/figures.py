"""Render ``FigureData`` to PNG with matplotlib (Agg): theory as lines, simulation as markers."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from flexaxis_sim.study.figure_data import FigureData, Panel, Series  # noqa: E402

__all__ = ["render", "render_all"]

_PALETTE = {"jerk": "C0", "zv": "C1", "zvd": "C2", "ei": "C3", "si": "C4", "damped_jerk": "C5",
            "sine": "C0", "square_sine": "C1", "minjerk": "C2", "printed": "C3", "bangbang": "0.4",
            "theory": "k", "closed": "C2", "kfv1": "C0", "kfv0": "C1", "load": "C3"}
_LINESTYLES = {"": "-", "dashed": "--", "dotted": ":"}


def _values(values: list[float | None]) -> np.ndarray:
    return np.array([math.nan if v is None else v for v in values], dtype=float)


def _color(series: Series, fallback: int) -> str:
    return _PALETTE.get(series.color_key, f"C{fallback % 10}")


def _draw_series(ax, series: Series, k: int, categorical: bool, offset: float, labelled: bool = False) -> None:
    x, y = _values(series.x), _values(series.y)
    color = _color(series, k)
    if series.kind == "trace":
        ax.plot(x, y, lw=1.0, color=color, label=series.label)
    elif series.kind == "theory" and categorical:
        ax.hlines(y, x - 0.32, x + 0.32, colors=color, linestyles=_LINESTYLES.get(series.style, "-"), lw=1.6,
                  label=series.label)
    elif series.kind == "theory":
        ax.plot(x, y, color=color, ls=_LINESTYLES.get(series.style, "-"), lw=1.4, label=series.label)
    else:
        hollow = series.style == "hollow"
        ax.plot(x + offset, y, ls="none", marker="s" if hollow else "o", ms=5 if hollow else 4, color=color,
                markerfacecolor="none" if hollow else color, label="_nolegend_" if labelled else series.label)
        if labelled:
            for xi, yi in zip(x + offset, y):
                ax.annotate(series.label, (xi, yi), xytext=(4, 3 if k % 2 else -10), textcoords="offset points",
                            fontsize=7, color=color)  # above and below in turn: neighbours stay legible


def _offsets(panel: Panel) -> dict[int, float]:
    """x offsets that keep the simulation markers of a categorical panel side by side."""
    sims = [k for k, s in enumerate(panel.series) if s.kind == "simulation"]
    if panel.categories is None:
        return {k: 0.0 for k in sims}
    return {k: 0.18 * (i - (len(sims) - 1) / 2.0) for i, k in enumerate(sims)}


def _mark_off_scale(ax, panel: Panel, offsets: dict[int, float]) -> None:
    """Simulated points above the y range: a triangle at the top edge with the value written beside it."""
    top = panel.ylim[1]
    for k, series in enumerate(panel.series):
        if series.kind != "simulation":
            continue
        x, y = _values(series.x) + offsets[k], _values(series.y)
        for xi, yi in zip(x, y):
            if np.isfinite(yi) and yi > top:
                ax.plot([xi], [top], marker="^", color=_color(series, k), ls="none", clip_on=False)
                ax.annotate(f"{yi:.2f}", (xi, top), xytext=(3, -12 - 8 * (k % 3)), textcoords="offset points",
                            fontsize=7, color=_color(series, k))


def _draw_panel(ax, panel: Panel) -> None:
    categorical = panel.categories is not None
    offsets = _offsets(panel)
    for k, series in enumerate(panel.series):
        _draw_series(ax, series, k, categorical, offsets.get(k, 0.0), panel.label_points)
    if panel.yscale == "log":
        ax.set_yscale("log", nonpositive="mask")
    if panel.xscale == "log":
        ax.set_xscale("log", nonpositive="mask")
    for x0, x1, label in panel.shaded_x:
        ax.axvspan(x0, x1, color="0.9", label=label)
    for x, label in panel.vlines:
        ax.axvline(x, color="0.5", ls=":", lw=1.0)
        ax.annotate(label, (x, 1.0), xycoords=("data", "axes fraction"), xytext=(2, -10), textcoords="offset points",
                    fontsize=7, color="0.3", rotation=90, va="top")
    for y, label in panel.hlines:
        ax.axhline(y, color="0.4", ls="-.", lw=0.9)
        ax.annotate(label, (1.0, y), xycoords=("axes fraction", "data"), xytext=(-4, 3), textcoords="offset points",
                    fontsize=7, color="0.3", ha="right")
    if categorical:
        ax.set_xticks(range(len(panel.categories)))
        ax.set_xticklabels(panel.categories, rotation=45, ha="right", fontsize=8)
    if panel.secondary_x is not None:
        label, scale = panel.secondary_x
        top = ax.secondary_xaxis("top", functions=(lambda v, s=scale: v * s, lambda v, s=scale: v / s))
        top.set_xlabel(label, fontsize=8)
    if panel.xlim is not None:
        ax.set_xlim(*panel.xlim)
    if panel.ylim is not None:
        ax.set_ylim(*panel.ylim)
        _mark_off_scale(ax, panel, offsets)
    ax.set_title(panel.title, fontsize=10)
    ax.set_xlabel(panel.xlabel, fontsize=9)
    ax.set_ylabel(panel.ylabel, fontsize=9)
    ax.grid(True, alpha=0.3)
    if panel.legend_loc == "outside":
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), framealpha=0.85)
    else:
        ax.legend(fontsize=7, loc=panel.legend_loc, framealpha=0.85)


def render(figure: FigureData, out_dir: Path) -> Path:
    """Write ``<out_dir>/<figure.name>.png`` and return its path."""
    n = len(figure.panels)
    ncols, nrows = (n, 1) if n <= 2 else (1, n)
    fig, axes = plt.subplots(nrows, ncols, figsize=(7.2 * ncols, 4.6 * nrows), squeeze=False)
    for ax, panel in zip(axes.ravel(), figure.panels):
        _draw_panel(ax, panel)
    fig.suptitle(figure.title, fontsize=12)
    fig.tight_layout()
    path = Path(out_dir) / f"{figure.name}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def render_all(figures: list[FigureData], out_dir: Path, tick=None) -> dict[str, Path]:
    """Render every figure; ``tick(1)`` after each."""
    paths = {}
    for figure in figures:
        paths[figure.name] = render(figure, out_dir)
        if tick is not None:
            tick(1)
    return paths
