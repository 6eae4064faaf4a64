"""The recorded samples of an analysis: every stream per joint, and each move's window of them."""

from __future__ import annotations

import math
from array import array
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from flexaxis_msgs_py.moves import MoveStart

__all__ = ["MoveSamples", "SampleStream", "move_samples"]


@dataclass
class MoveSamples:
    """One joint's samples of a move, as plotted: t (s from the move's first setpoint), m, m."""

    t: np.ndarray
    reference: np.ndarray
    position: np.ndarray


class SampleStream:
    """Every sample of one stream, per joint, in arrival order (for figures and distances; the core counts its losses)."""

    def __init__(self) -> None:
        self.stamps: dict[str, array] = {}
        self.values: dict[str, array] = {}
        self._sorted: dict[str, tuple[np.ndarray, np.ndarray]] = {}

    def add(self, stamp_ns: int, names: Sequence[str], position: np.ndarray) -> None:
        for name, value in zip(names, position.tolist()):
            if name not in self.stamps:
                self.stamps[name], self.values[name] = array("q"), array("d")
            self.stamps[name].append(stamp_ns)
            self.values[name].append(value)

    def series(self, joint: str) -> tuple[np.ndarray, np.ndarray]:
        """(stamps, values) of a joint, sorted by stamp, one value per stamp (the first received)."""
        if joint not in self._sorted:
            stamps = np.frombuffer(self.stamps.get(joint, array("q")), dtype=np.int64)
            values = np.frombuffer(self.values.get(joint, array("d")), dtype=float)
            unique, first = np.unique(stamps, return_index=True)
            self._sorted[joint] = (unique, values[first])
        return self._sorted[joint]

    def first_from(self, joint: str, start_ns: int) -> float:
        """The joint's first value stamped at or after ``start_ns`` (NaN if none)."""
        stamps, values = self.series(joint)
        k = int(np.searchsorted(stamps, start_ns))
        return float(values[k]) if k < stamps.size else math.nan


def move_samples(move: MoveStart, joint: str, setpoints: SampleStream, measured: SampleStream, settle_s: float,
                 period_ns: int, next_start_ns: int | None) -> MoveSamples | None:
    """The move's window as the tracker cuts it (start to T_f + settle_s), up to the next move."""
    end_ns = move.start_ns + round((move.duration_s + settle_s) / (period_ns * 1e-9)) * period_ns
    if next_start_ns is not None:
        end_ns = min(end_ns, next_start_ns - 1)
    s_stamps, s_values = setpoints.series(joint)
    m_stamps, m_values = measured.series(joint)
    both, i, k = np.intersect1d(s_stamps, m_stamps, assume_unique=True, return_indices=True)
    keep = (both >= move.start_ns) & (both <= end_ns)
    if not np.any(keep):
        return None
    return MoveSamples(
        t=(both[keep] - move.start_ns) * 1e-9,
        reference=s_values[i[keep]],
        position=m_values[k[keep]],
    )
