"""Moves found in the data itself: rest, motion, rest, and the free response after each motion.

The position is smoothed by a 10 ms moving average and differentiated; the axis moves
where that speed exceeds the larger of ``threshold`` x its peak and a noise floor (20 x
its 20th percentile, a rest level). Runs closer than ``merge_s`` are one motion (ringing
that crosses the threshold belongs to its move); a run whose displacement is below 5 %
of the largest one, or below 20 x the position's noise or quantum, is not a move. The
free response starts ``guard_fraction`` x the motion's length after the speed falls
under the threshold (the command's tail), and ends as long (at least ``merge_s``) before
the next motion crosses it (the next command's head), after ``window_s`` at most. A motion that runs to the end of the record, or leaves less than
``min_free_s`` of rest after it, is cut short: it has no free response.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["MoveWindow", "Detection", "find_moves"]


@dataclass(frozen=True)
class MoveWindow:
    """One move's times (s on the signal's time base) and where the free response is."""

    start_s: float
    end_s: float
    free_start_s: float
    free_end_s: float
    source: str  # "data" (found in the signal) or "planner" (the planner's move events)
    label: str = ""


@dataclass(frozen=True)
class Detection:
    """What :func:`find_moves` found: the usable moves and how many were cut short."""

    moves: list[MoveWindow]
    cut_short: int
    moved: bool


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) indices of each run of True."""
    edges = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    return list(zip(np.flatnonzero(edges == 1).tolist(), (np.flatnonzero(edges == -1) - 1).tolist()))


def _noise_and_quantum(x: np.ndarray) -> float:
    steps = np.abs(np.diff(x))
    nonzero = steps[steps > 0]
    quantum = float(np.min(nonzero)) if nonzero.size else 0.0
    return max(float(np.median(steps)) / 0.95, quantum)


def find_moves(t: np.ndarray, x: np.ndarray, *, threshold: float = 0.1, merge_s: float = 0.1,
               guard_fraction: float = 0.15, min_free_s: float = 0.3, window_s: float = 2.0) -> Detection:
    """The moves of an evenly sampled position ``x(t)`` (module docstring)."""
    if t.size < 8:
        return Detection([], 0, False)
    dt = float(t[1] - t[0])
    width = max(3, round(0.01 / dt))
    kernel = np.full(width, 1.0 / width)
    smooth = np.convolve(x, kernel, mode="same")
    speed = np.abs(np.gradient(smooth, dt))
    speed[: width] = speed[-width:] = 0.0  # the average's edges are not motion
    floor = 20.0 * float(np.percentile(speed, 20))
    peak = float(np.max(speed))
    level = max(threshold * peak, floor)
    if peak <= level or peak == 0.0:
        return Detection([], 0, False)
    runs = _runs(speed > level)
    merged: list[list[int]] = []
    for first, last in runs:
        if merged and t[first] - t[merged[-1][1]] < merge_s:
            merged[-1][1] = last
        else:
            merged.append([first, last])
    travel = [abs(float(smooth[min(last + width, x.size - 1)] - smooth[max(first - width, 0)])) for first, last in merged]
    least = max(0.05 * max(travel), 20.0 * _noise_and_quantum(x))
    kept = [run for run, d in zip(merged, travel) if d >= least]
    if not kept:
        return Detection([], 0, False)
    moves, cut = [], 0
    for k, (first, last) in enumerate(kept):
        start, end = float(t[first]), float(t[last])
        free_start = end + guard_fraction * max(end - start, dt)
        if k + 1 < len(kept):  # the next command starts before its speed crosses the threshold
            next_start, next_end = float(t[kept[k + 1][0]]), float(t[kept[k + 1][1]])
            limit = next_start - max(merge_s, guard_fraction * (next_end - next_start))
        else:
            limit = float(t[-1])
        free_end = min(limit, free_start + window_s)
        if free_end - free_start < min_free_s:
            if k + 1 == len(kept):
                cut += 1
            continue
        moves.append(MoveWindow(start, end, free_start, free_end, "data", f"move {k + 1}"))
    return Detection(moves, cut, True)
