"""PNG figures of ``flexaxis identify``: one per joint, and one per recommendation.

Drawn with matplotlib's object API on the Agg canvas (no pyplot, no global state).

- ``identify_<joint>.png``: top, the free response after each move (up to four, in
  time since the free response starts, offset for legibility) with the fitted sum of
  damped exponentials over it; bottom, the amplitude spectrum of each free response
  (Hann window) with the identified modes marked and their uncertainty band shaded.
- ``residual_<joint>.png``: the filter ratio V(f) of the recommended law, the next
  fastest that meet the tolerance and the best that fails, the band shaded, the
  tolerance dashed.
- ``sweep_<joint>.png`` (``--sweep``): the measured |H1| with the coherence, and the relative
  response with each scored law's residual curve, the modes marked.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from flexaxis_sim.identify.recommend import Recommendation
from flexaxis_sim.identify.run import JointResult
from flexaxis_sim.identify.sweep import JointSweep
from flexaxis_sim.measure.identification import fitted_response

__all__ = ["file_label", "joint_figure", "residual_figure", "sweep_figure"]

DPI = 100
_MAX_MOVES = 4
_MAX_LAWS = 5


def file_label(name: str) -> str:
    """A joint name made safe for a file name."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_") or "joint"


def joint_figure(result: JointResult, unit: str, path: Path) -> Path:
    """The free responses with their fits, and their spectra with the modes (module docstring)."""
    fig = Figure(figsize=(10.5, 7), dpi=DPI)
    FigureCanvasAgg(fig)
    top, bottom = fig.add_axes((0.08, 0.59, 0.58, 0.35)), fig.add_axes((0.08, 0.08, 0.58, 0.36))
    shown = [m for m in result.moves if m.modes][:_MAX_MOVES] or result.moves[:_MAX_MOVES]
    spans = [float(np.ptp(m.signal)) for m in shown] or [1.0]
    offset = 1.2 * max(spans)
    top_f = peak = 0.0
    for k, move in enumerate(shown):
        tau = move.t - move.t[0]
        centre = float(np.mean(move.signal))
        top.plot(tau, move.signal - centre - k * offset, color="0.75", lw=3.0, label="data" if k == 0 else None)
        if move.modes:
            fit = fitted_response(move.t, move.signal, move.modes[0].poles)
            top.plot(tau, fit - centre - k * offset, color=f"C{k}", lw=1.0,
                     label=f"{move.window.label}: {move.modes[0].frequency_hz:.3f} Hz, zeta {move.modes[0].damping_ratio:.4f}")
        window = np.hanning(move.signal.size)
        n = 1 << int(np.ceil(np.log2(8 * move.signal.size)))
        spectrum = np.abs(np.fft.rfft((move.signal - centre) * window, n)) * 2 / np.sum(window)
        freqs = np.fft.rfftfreq(n, float(move.t[1] - move.t[0]))
        bottom.semilogy(freqs[1:], np.maximum(spectrum[1:], 1e-300), color=f"C{k}", lw=0.9, label=move.window.label)
        top_f = max(top_f, freqs[-1])
        peak = max(peak, float(np.max(spectrum[1:])))
    top.set_xlabel("time since the free response starts [s]")
    top.set_ylabel(f"{unit} (offset per move)")
    top.set_title(f"{result.name}: free response after each move and the fitted modes")
    top.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    top.grid(alpha=0.3)
    high = max([3.0 * m.frequency_max_hz for m in result.modes] + [1.0])
    for i, mode in enumerate(result.modes):
        bottom.axvspan(mode.band_hz[0], mode.band_hz[1], color="C3", alpha=0.15)
        bottom.axvline(mode.frequency_hz, color="C3", ls="--", lw=1.0)
        bottom.text(mode.frequency_hz, 0.98, f" {mode.frequency_hz:.3f} Hz", color="C3", va="top",
                    ha="left", fontsize=8, transform=bottom.get_xaxis_transform())
    bottom.set_xlim(0.0, min(high, top_f) if top_f else high)
    if peak > 0:
        bottom.set_ylim(peak * 1e-5, peak * 3.0)
    bottom.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    bottom.set_xlabel("frequency [Hz]")
    bottom.set_ylabel(f"amplitude [{unit}]")
    bottom.set_title("spectrum of each free response (Hann); modes dashed, their band shaded", fontsize=10)
    bottom.grid(alpha=0.3, which="both")
    fig.savefig(path)
    return path


def residual_figure(rec: Recommendation, path: Path) -> Path:
    """V(f) of the recommended law and a few others, band shaded (module docstring)."""
    fig = Figure(figsize=(9, 5), dpi=DPI)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.09, 0.11, 0.62, 0.8))
    f = rec.frequency_hz
    grid = np.linspace(0.4 * f, 1.6 * f, 1201)
    rows = sorted((r for r in rec.rows if r.law != "bangbang"), key=lambda r: r.duration_s)
    shown = [r for r in rows if r.verdict == "recommended"]
    shown += [r for r in rows if r.meets_tolerance and r not in shown][:_MAX_LAWS - 1]
    shown += sorted((r for r in rows if not r.meets_tolerance), key=lambda r: r.worst_residual)[:1]
    shown = [r for r in shown if rec.filter_of(r) is not None]  # an unfiltered law (optimal_robust) has no V(f)
    for k, row in enumerate(shown):
        filt = rec.filter_of(row)
        v = filt.standard_residual(grid, rec.damping_ratio)  # V, as the recommendation judges it
        label = f"{row.law}{'' if 'jerk_multiple' not in row.options else ' k=' + str(row.options['jerk_multiple'])}" \
                f" (+{row.cost_s * 1e3:.0f} ms, {row.verdict})"
        ax.plot(grid, v, lw=2.4 if row.verdict == "recommended" else 1.0, color=f"C{k % 10}", label=label,
                ls="-" if row.meets_tolerance else ":")
    ax.axvspan(rec.band_hz[0], rec.band_hz[1], color="0.5", alpha=0.3,
               label=f"band {rec.band_hz[0]:.3f}..{rec.band_hz[1]:.3f} Hz")
    for edge in rec.band_hz:
        ax.axvline(edge, color="0.4", lw=0.6)
    ax.axhline(rec.tolerance, color="k", ls="--", lw=1.0, label=f"tolerance {rec.tolerance:g}")
    ax.set_ylim(0.0, 1.05)
    ax.set_xlabel("true mode frequency [Hz]")
    ax.set_ylabel("standard residual V = e^(−ζω·T_F)·|F(p)|/F(0)")
    ax.set_title(f"{rec.joint}: residual over frequency, tuned to {f:.3f} Hz")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.savefig(path)
    return path


def sweep_figure(result: JointSweep, path: Path) -> Path:
    """``sweep_<joint>.png``: top, the measured |H1| and the relative response |G| normalised, with the coherence;
    bottom, |G| and each scored law's residual curve V(f)|G(f)|; the modes dashed with their band shaded."""
    response = result.response
    assert response is not None
    fig = Figure(figsize=(10.5, 7.5), dpi=DPI)
    FigureCanvasAgg(fig)
    top, bottom = fig.add_axes((0.08, 0.57, 0.6, 0.36)), fig.add_axes((0.08, 0.08, 0.6, 0.38))
    f = response.frequency_hz
    show = (f >= response.band_hz[0]) & (f <= response.band_hz[1])
    top.semilogy(f[show], np.abs(response.h[show]), color="C0", lw=1.2, label="|H1| = |measured / setpoint|")
    coherence = top.twinx()
    coherence.plot(f[show], response.coherence[show], color="0.55", lw=0.8, label="coherence")
    coherence.set_ylim(0.0, 1.05)
    coherence.set_ylabel("coherence")
    top.set_ylabel("|H1|")
    top.set_title(f"{result.name}: measured response to the sweep ({response.segments} Welch segments, "
                  f"{response.resolution_hz:.3g} Hz bins)")
    magnitude = np.abs(response.relative)
    bottom.semilogy(f[show], magnitude[show], color="k", lw=2.0, label="unshaped |G| (the reference, 100 %)")
    rows = [r for r in result.scores if r.law != "bangbang" and math.isfinite(r.remaining)]
    shown = ([result.best] if result.best is not None else []) + \
        [r for r in rows if r is not result.best][:_MAX_LAWS - 1]
    floor = np.nanmax(magnitude[show]) * 1e-4 if np.any(show) else 1e-12
    for k, row in enumerate(shown):
        curve = np.maximum(row.residual_curve[show], floor)
        label = f"{row.law}: {100 * row.remaining:.2f} %, +{1e3 * row.added_time_s:.0f} ms" + \
            (" (recommended)" if row is result.best else "")
        bottom.semilogy(f[show], curve, color=f"C{k + 1}", lw=2.0 if row is result.best else 0.9, label=label)
    for axis in (top, bottom):
        for mode in result.modes:
            axis.axvspan(mode.band_hz[0], mode.band_hz[1], color="C3", alpha=0.12)
            axis.axvline(mode.frequency_hz, color="C3", ls="--", lw=0.9)
        axis.grid(alpha=0.3, which="both")
        axis.set_xlim(response.band_hz)
    for mode in result.modes:
        top.text(mode.frequency_hz, 0.98, f" {mode.frequency_hz:.3f} Hz, ζ {mode.damping_ratio:.4f}", color="C3",
                 va="top", ha="left", fontsize=8, transform=top.get_xaxis_transform())
    lines = top.get_legend_handles_labels()
    extra = coherence.get_legend_handles_labels()
    top.legend(lines[0] + extra[0], lines[1] + extra[1], loc="upper left", bbox_to_anchor=(1.13, 1.0), fontsize=8)
    bottom.set_ylim(bottom=floor)
    bottom.set_xlabel("frequency [Hz]")
    bottom.set_ylabel("|G| = |H1 − 1| / ω²  [s²]")
    bottom.set_title("relative response and what each law's filter leaves of it (remaining vibration vs unshaped)",
                     fontsize=10)
    bottom.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.savefig(path)
    return path
