"""The modes of a joint: identified in the free response after each move, then combined.

Each move's free response goes to :func:`~flexaxis_sim.measure.identification.identify_modes`,
the implementation the monitor's move metrics use. Modes whose damping ratio reaches
``MAX_MODE_DAMPING`` (the monitor's limit) are the servo lag or noise, not structure. A move
where no mode is found says why: "below the noise" with the signal-to-noise ratio
(:func:`signal_to_noise`) when the response does not stand out of the noise, else the
identification's own reason.

Combining: the estimates of all moves, sorted by frequency, form one group while consecutive
frequencies are within 15 % (a mode that moves over the stroke stays one). A group in which one
move found several estimates holds as many modes: its estimates are clustered, each move's
assigned in frequency order to the nearest cluster centres (one estimate per move and cluster,
centres the medians, a few rounds), so close modes that the data separate stay apart. A cluster
found in fewer than ``min_moves`` moves beside another of its group found in enough is a mode the
data do not separate: the group becomes one mode (the most often found cluster's frequency and
damping) whose band covers every estimate of the group, marked ``unseparated`` with a note.

Each mode's frequency and damping are the medians over its moves; their uncertainty is the spread
over the moves (ddof = 1), or the one move's own sub-window spread; min and max give the spread
over the stroke, and ``positions_m`` where each estimate was taken. The uncertainty band is
[min(f_i - 2 s_i), max(f_i + 2 s_i)] over the moves (s_i: each move's own standard deviation).

A possible alias is flagged (``possible_alias``, with a note): a mode at or above half the Nyquist
frequency of a recording it was found in (fewer than four samples per period: a mode at f_s - f or
above would show there as well), or one whose estimates move with the sampling rate of the moves
(estimates at different rates spread beyond their own uncertainty, along the rate).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field, replace

import numpy as np

from flexaxis_sim.identify.moves import MoveWindow
from flexaxis_sim.measure.identification import IdentifiedMode, identify_modes
from flexaxis_sim.measure.move_tracker import MAX_MODE_DAMPING

__all__ = ["MoveModes", "JointMode", "identify_window", "combine_moves", "signal_to_noise", "BELOW_NOISE_SNR"]

_SAME_MODE = 0.15
_NEAR_NYQUIST = 0.5
"""A mode at or above this fraction of the Nyquist frequency may be an alias."""
BELOW_NOISE_SNR = 1.0
"""A free response whose signal rms is below this multiple of the noise rms is below the noise."""
_CLUSTER_ROUNDS = 4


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
    unseparated: bool = False
    """Close modes the data do not separate: this one mode's band covers them (``covers_hz``)."""
    covers_hz: tuple[float, ...] = ()
    possible_alias: bool = False
    note: str = ""


def identify_window(move: MoveModes, *, order: int, max_modes: int,
                    frequency_range_hz: tuple[float, float]) -> MoveModes:
    """Fill ``move.modes`` (or ``move.note`` with why there is none)."""
    try:
        found = identify_modes(move.t, move.signal, order=order, max_modes=max_modes,
                               frequency_range_hz=frequency_range_hz)
    except ValueError as exc:
        snr, signal_rms, noise_rms = signal_to_noise(move.signal)
        if snr < BELOW_NOISE_SNR:
            move.note = (f"below the noise: SNR {snr:.2f} (signal rms {signal_rms:.3g} over noise rms {noise_rms:.3g}, "
                         f"the noise taken white from the sample-to-sample differences); no mode can be told apart")
        else:
            move.note = f"{exc}; SNR {snr:.2f}"
        return move
    move.modes = [m for m in found if m.damping_ratio < MAX_MODE_DAMPING]
    if not move.modes:
        move.note = f"only heavily damped poles (damping ratio >= {MAX_MODE_DAMPING}) were found"
    return move


def signal_to_noise(signal: np.ndarray) -> tuple[float, float, float]:
    """(SNR, signal rms, noise rms) of a free response: the noise taken white, its rms from the first
    differences (rms(diff) / sqrt(2); a mode sampled ten times per period or more adds < 0.4 of its own rms),
    the signal's the rms about the mean in excess of it. SNR = signal rms / noise rms (inf without noise)."""
    x = np.asarray(signal, dtype=float)
    if x.size < 3:
        return math.nan, math.nan, math.nan
    noise = float(np.sqrt(np.mean(np.diff(x) ** 2) / 2.0))
    excess = max(float(np.var(x)) - noise**2, 0.0)
    signal_rms = math.sqrt(excess)
    return (signal_rms / noise if noise > 0 else math.inf), signal_rms, noise


def _std(values: list[float]) -> float:
    return float(np.std(values, ddof=1)) if len(values) >= 2 else math.nan


_Estimate = tuple[float, int, IdentifiedMode, float]  # frequency, move index, mode, position


def _groups(estimates: list[_Estimate]) -> list[list[_Estimate]]:
    """Estimates sorted by frequency, one group while consecutive ones are within 15 %."""
    groups: list[list[_Estimate]] = []
    for estimate in sorted(estimates, key=lambda e: e[0]):
        if groups and estimate[0] <= groups[-1][-1][0] * (1 + _SAME_MODE):
            groups[-1].append(estimate)
        else:
            groups.append([estimate])
    return groups


def _assign(sorted_freqs: list[float], centres: list[float]) -> tuple[int, ...]:
    """The clusters (increasing) of one move's sorted estimates, at most one each, nearest in log frequency."""
    best: tuple[float, tuple[int, ...]] | None = None
    for chosen in itertools.combinations(range(len(centres)), len(sorted_freqs)):
        cost = sum(abs(math.log(f / centres[c])) for f, c in zip(sorted_freqs, chosen))
        if best is None or cost < best[0]:
            best = (cost, chosen)
    assert best is not None
    return best[1]


def _clusters(group: list[_Estimate]) -> list[list[_Estimate]]:
    """A group split into as many clusters as the most estimates one move holds (module docstring)."""
    per_move: dict[int, list[_Estimate]] = {}
    for e in group:
        per_move.setdefault(e[1], []).append(e)
    for values in per_move.values():
        values.sort(key=lambda e: e[0])
    k = max(len(v) for v in per_move.values())
    if k == 1:
        return [group]
    full = [v for v in per_move.values() if len(v) == k]
    centres = [float(np.median([v[i][0] for v in full])) for i in range(k)]
    clusters: list[list[_Estimate]] = []
    for _ in range(_CLUSTER_ROUNDS):
        clusters = [[] for _ in range(k)]
        for values in per_move.values():
            for e, c in zip(values, _assign([e[0] for e in values], centres)):
                clusters[c].append(e)
        centres = [float(np.median([e[0] for e in c])) if c else centres[i] for i, c in enumerate(clusters)]
    return [c for c in clusters if c]


def _rate_hz(move: MoveModes) -> float:
    return 1.0 / float(np.median(np.diff(move.t))) if move.t.size >= 2 else math.nan


def _alias_note(frequencies: list[float], rates: list[float], own_std: list[float]) -> str:
    """Why a mode found at ``frequencies`` in moves sampled at ``rates`` may be an alias ("" if no reason)."""
    nyquist = 0.5 * min(rates)
    f = float(np.median(frequencies))
    if f >= _NEAR_NYQUIST * nyquist:
        return (f"possible alias: {f:.4g} Hz is at {f / nyquist:.2f} of the recording's Nyquist frequency "
                f"({nyquist:.4g} Hz); a mode at {2 * nyquist - f:.4g} Hz or above would show here as well")
    if len(set(round(r, 6) for r in rates)) >= 2 and len(frequencies) >= 2:
        slope = float(np.polyfit(rates, frequencies, 1)[0])
        sigma = float(np.nanmedian(own_std)) if np.any(np.isfinite(own_std)) else 0.0
        if (max(frequencies) - min(frequencies)) > max(4.0 * sigma, 1e-3 * f) and abs(slope) > 0.5:
            return (f"possible alias: the estimate moves with the sampling rate ({slope:+.2f} Hz per Hz over "
                    f"{min(rates):.4g}..{max(rates):.4g} Hz), as a mode above the Nyquist frequency does")
    return ""


def _joint_mode(chosen: list[tuple[IdentifiedMode, float, float]], *, all_f: list[float] | None = None,
                all_sigma: list[float] | None = None, note: str = "", covers: tuple[float, ...] = ()) -> JointMode:
    """One mode from its (mode, position, rate) per move; ``all_f``/``all_sigma`` widen the band (unseparated)."""
    f = [m.frequency_hz for m, _, _ in chosen]
    z = [m.damping_ratio for m, _, _ in chosen]
    own_f = [m.frequency_std_hz for m, _, _ in chosen]
    own_z = [m.damping_std for m, _, _ in chosen]
    f_std = _std(f) if len(f) >= 2 else own_f[0]
    z_std = _std(z) if len(z) >= 2 else own_z[0]
    sigma = [s if math.isfinite(s) else 0.0 for s in own_f]
    band_f, band_sigma = (all_f, all_sigma) if all_f is not None and all_sigma is not None else (f, sigma)
    low = min(fi - 2 * si for fi, si in zip(band_f, band_sigma))
    high = max(fi + 2 * si for fi, si in zip(band_f, band_sigma))
    median_own = float(np.nanmedian(own_f)) if np.any(np.isfinite(own_f)) else 0.0
    varies = len(f) >= 3 and (max(f) - min(f)) > max(4 * median_own, 0.005 * float(np.median(f)))
    alias = _alias_note(f, [r for _, _, r in chosen], own_f)
    return JointMode(
        frequency_hz=float(np.median(f)),
        frequency_std_hz=float(f_std),
        frequency_min_hz=float(min(band_f)),
        frequency_max_hz=float(max(band_f)),
        damping_ratio=float(np.median(z)),
        damping_std=float(z_std),
        damping_min=float(min(z)),
        damping_max=float(max(z)),
        band_hz=(float(low), float(high)),
        moves=len(chosen),
        varies_over_stroke=bool(varies and not covers and not alias),
        positions_m=tuple(float(p) for _, p, _ in chosen),
        frequencies_hz=tuple(float(x) for x in f),
        unseparated=bool(covers),
        covers_hz=covers,
        possible_alias=bool(alias),
        note="; ".join(n for n in (note, alias) if n),
    )


def combine_moves(moves: list[MoveModes], min_moves: int = 1) -> list[JointMode]:
    """One :class:`JointMode` per mode found in at least ``min_moves`` moves, the most often found first
    (module docstring: groups, clusters, unseparated modes, aliases)."""
    rates = [_rate_hz(move) for move in moves]
    estimates = [(m.frequency_hz, k, m, move.position_m) for k, move in enumerate(moves) for m in move.modes]
    out: list[tuple[int, float, JointMode]] = []

    def chosen_of(cluster: list[_Estimate]) -> list[tuple[IdentifiedMode, float, float]]:
        best: dict[int, tuple[IdentifiedMode, float]] = {}
        for _, k, mode, position in cluster:
            if k not in best or mode.amplitude > best[k][0].amplitude:
                best[k] = (mode, position)
        return [(best[k][0], best[k][1], rates[k]) for k in sorted(best)]

    def weight(chosen: list[tuple[IdentifiedMode, float, float]]) -> tuple[int, float]:
        return len(chosen), float(np.mean([m.amplitude for m, _, _ in chosen]))

    for group in _groups(estimates):
        clusters = sorted((chosen_of(c) for c in _clusters(group)), key=lambda c: float(np.median(
            [m.frequency_hz for m, _, _ in c])))
        kept = [c for c in clusters if len(c) >= min_moves]
        if len(clusters) >= 2 and kept and len(kept) < len(clusters):
            dominant = max(clusters, key=weight)
            centres = tuple(float(np.median([m.frequency_hz for m, _, _ in c])) for c in clusters)
            found_apart = max(len(c) for c in clusters if len(c) < min_moves)
            moves_with = len({k for _, k, _, _ in group})
            everything = [m for c in clusters for m, _, _ in c]
            note = (f"close modes at {' and '.join(f'{c:.4g}' for c in centres)} Hz, told apart in only "
                    f"{found_apart} of {moves_with} moves: not separated, one mode whose band covers them")
            mode = _joint_mode(dominant, all_f=[m.frequency_hz for m in everything],
                               all_sigma=[m.frequency_std_hz if math.isfinite(m.frequency_std_hz) else 0.0
                                          for m in everything], note=note, covers=centres)
            out.append((*weight(dominant), mode))
            continue
        out.extend((*weight(c), _joint_mode(c)) for c in kept)
    out.sort(key=lambda item: (-item[0], -item[1]))
    return _aliased_across_rates([mode for _, _, mode in out], [rates[k] for k in range(len(moves))], moves)


_SAME_TRUE_MODE = 0.01
"""Two modes found at different rates are one aliased mode when their mirrors f_s -+ f agree within this."""


def _aliased_across_rates(modes: list[JointMode], rates: list[float], moves: list[MoveModes]) -> list[JointMode]:
    """Flag modes found at different sampling rates whose mirrors f_s - f (or f_s + f) agree: one mode above
    the Nyquist frequency, aliased to another frequency by each rate (the estimate moves with the sampling)."""
    rates_of = []
    for mode in modes:
        found = {round(rates[k], 6) for k, move in enumerate(moves)
                 if any(m.frequency_hz in mode.frequencies_hz for m in move.modes)}
        rates_of.append(found)
    notes: dict[int, str] = {}
    for i, a in enumerate(modes):
        for j in range(i + 1, len(modes)):
            b = modes[j]
            if len(rates_of[i]) != 1 or len(rates_of[j]) != 1 or rates_of[i] == rates_of[j]:
                continue
            (ra,), (rb,) = rates_of[i], rates_of[j]
            for ma in (ra - a.frequency_hz, ra + a.frequency_hz):
                for mb in (rb - b.frequency_hz, rb + b.frequency_hz):
                    if abs(ma - mb) <= _SAME_TRUE_MODE * max(ma, mb):
                        true = 0.5 * (ma + mb)
                        text = (f"possible alias: {a.frequency_hz:.4g} Hz at a {ra:.4g} Hz rate and {b.frequency_hz:.4g} Hz "
                                f"at {rb:.4g} Hz are one mode near {true:.4g} Hz, its estimate moving with the sampling")
                        notes.setdefault(i, text)
                        notes.setdefault(j, text)
    return [replace(m, possible_alias=True, note="; ".join(n for n in (m.note, notes[k]) if n)) if k in notes else m
            for k, m in enumerate(modes)]
