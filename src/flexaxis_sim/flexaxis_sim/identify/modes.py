"""The modes of a joint: identified in the free response after each move, then combined.

Each move's free response goes to :func:`~flexaxis_sim.measure.identification.identify_modes`,
the implementation the monitor's move metrics use. Modes whose damping ratio reaches
``MAX_MODE_DAMPING`` (the monitor's limit) are the servo lag or noise, not structure.

Combining: the estimates of all moves, sorted by frequency, form one mode while
consecutive frequencies are within 15 % (a mode that moves over the stroke stays one); each mode keeps at most one estimate per move
(its largest). The mode's frequency and damping are the medians over the moves; their
uncertainty is the spread over the moves (ddof = 1), or the one move's own sub-window
spread; min and max give the spread over the stroke, and ``positions_m`` where each
estimate was taken. The uncertainty band is [min(f_i - 2 s_i), max(f_i + 2 s_i)] over
the moves (s_i: each move's own standard deviation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from flexaxis_sim.identify.moves import MoveWindow
from flexaxis_sim.measure.identification import IdentifiedMode, identify_modes
from flexaxis_sim.measure.move_tracker import MAX_MODE_DAMPING

__all__ = ["MoveModes", "JointMode", "identify_window", "combine_moves"]

_SAME_MODE = 0.15


@dataclass
class MoveModes:
    """One move: its window, the free response identified and the modes found.

    ``t`` (s) is the signal's time, or tau = t - T_f for the monitor's windows: identified as is,
    since the rounding of a shifted time base would change the last digits.
    """

    window: MoveWindow
    t: np.ndarray
    signal: np.ndarray
    position_m: float
    modes: list[IdentifiedMode] = field(default_factory=list)
    note: str = ""


@dataclass(frozen=True)
class JointMode:
    """One mode of a joint, combined over its moves (module docstring)."""

    frequency_hz: float
    frequency_std_hz: float
    frequency_min_hz: float
    frequency_max_hz: float
    damping_ratio: float
    damping_std: float
    damping_min: float
    damping_max: float
    band_hz: tuple[float, float]
    moves: int
    varies_over_stroke: bool
    positions_m: tuple[float, ...]
    frequencies_hz: tuple[float, ...]


def identify_window(move: MoveModes, *, order: int, max_modes: int,
                    frequency_range_hz: tuple[float, float]) -> MoveModes:
    """Fill ``move.modes`` (or ``move.note`` with why there is none)."""
    try:
        found = identify_modes(move.t, move.signal, order=order, max_modes=max_modes,
                               frequency_range_hz=frequency_range_hz)
    except ValueError as exc:
        move.note = str(exc)
        return move
    move.modes = [m for m in found if m.damping_ratio < MAX_MODE_DAMPING]
    if not move.modes:
        move.note = f"only heavily damped poles (damping ratio >= {MAX_MODE_DAMPING}) were found"
    return move


def _std(values: list[float]) -> float:
    return float(np.std(values, ddof=1)) if len(values) >= 2 else math.nan


def combine_moves(moves: list[MoveModes]) -> list[JointMode]:
    """One :class:`JointMode` per mode found over the moves, the most often found first."""
    estimates = sorted(((m.frequency_hz, k, m, move.position_m) for k, move in enumerate(moves) for m in move.modes),
                       key=lambda e: e[0])
    groups: list[list[tuple[float, int, IdentifiedMode, float]]] = []
    for estimate in estimates:
        if groups and estimate[0] <= groups[-1][-1][0] * (1 + _SAME_MODE):
            groups[-1].append(estimate)
        else:
            groups.append([estimate])
    out = []
    for group in groups:
        best: dict[int, tuple[IdentifiedMode, float]] = {}
        for _, k, mode, position in group:
            if k not in best or mode.amplitude > best[k][0].amplitude:
                best[k] = (mode, position)
        chosen = [best[k] for k in sorted(best)]
        f = [m.frequency_hz for m, _ in chosen]
        z = [m.damping_ratio for m, _ in chosen]
        own_f = [m.frequency_std_hz for m, _ in chosen]
        own_z = [m.damping_std for m, _ in chosen]
        f_std = _std(f) if len(f) >= 2 else own_f[0]
        z_std = _std(z) if len(z) >= 2 else own_z[0]
        sigma = [s if math.isfinite(s) else 0.0 for s in own_f]
        low = min(fi - 2 * si for fi, si in zip(f, sigma))
        high = max(fi + 2 * si for fi, si in zip(f, sigma))
        median_own = float(np.nanmedian(own_f)) if np.any(np.isfinite(own_f)) else 0.0
        varies = len(f) >= 3 and (max(f) - min(f)) > max(4 * median_own, 0.005 * float(np.median(f)))
        out.append((len(chosen), float(np.mean([m.amplitude for m, _ in chosen])), JointMode(
            frequency_hz=float(np.median(f)),
            frequency_std_hz=float(f_std),
            frequency_min_hz=float(min(f)),
            frequency_max_hz=float(max(f)),
            damping_ratio=float(np.median(z)),
            damping_std=float(z_std),
            damping_min=float(min(z)),
            damping_max=float(max(z)),
            band_hz=(float(low), float(high)),
            moves=len(chosen),
            varies_over_stroke=bool(varies),
            positions_m=tuple(float(p) for _, p in chosen),
            frequencies_hz=tuple(float(x) for x in f),
        )))
    out.sort(key=lambda item: (-item[0], -item[1]))
    return [mode for _, _, mode in out]
