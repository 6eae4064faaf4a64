"""Feedback from any JointState stream, made comparable with the setpoints (pure, no ROS).

A real robot's ``/joint_states`` (joint_state_broadcaster) names its joints in its own order and is
stamped on its own clock, not with the setpoint it answers. :class:`FeedbackResampler` picks the
setpoint joints out by name and interpolates the measured positions linearly onto the setpoint grid
t_k = phase + k·period (the phase taken from the setpoint stamps), so the move tracker can match
samples by stamp. Grid times in a gap wider than ``max_gap_periods`` are not invented: they stay
missing and are counted as lost.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from flexaxis_msgs_py.convert import EncoderSample

MAX_GAP_PERIODS = 20
"""Two measurements further apart than this many servo periods are not interpolated between."""


class FeedbackResampler:
    """Measured samples with any stamps and joint order in, samples on the setpoint grid out."""

    def __init__(self, period_ns: int, max_gap_periods: int = MAX_GAP_PERIODS) -> None:
        if period_ns <= 0:
            raise ValueError(f"period_ns must be > 0, got {period_ns}")
        self.period_ns = int(period_ns)
        self.max_gap_ns = int(max_gap_periods) * self.period_ns
        self.joints: tuple[str, ...] | None = None
        self.phase_ns: int | None = None
        self._last: tuple[int, np.ndarray] | None = None

    def set_grid(self, setpoint_stamp_ns: int, joints: Sequence[str]) -> None:
        """The grid and joint order of the setpoint stream (from any of its samples)."""
        self.phase_ns = int(setpoint_stamp_ns) % self.period_ns
        self.joints = tuple(joints)

    def add(self, sample: EncoderSample) -> list[EncoderSample]:
        """The grid samples that ``sample`` completes (in stamp order); [] until the grid is known.

        ValueError when the sample lacks a setpoint joint.
        """
        if self.joints is None or self.phase_ns is None:
            return []
        names = list(sample.joint_names)
        missing = [j for j in self.joints if j not in names]
        if missing:
            raise ValueError(f"JointState lacks joint(s) {missing}; it names {names}")
        position = np.asarray(sample.position, dtype=float)[[names.index(j) for j in self.joints]]
        stamp = int(sample.stamp_ns)
        previous, self._last = self._last, (stamp, position)
        if previous is None or stamp <= previous[0]:
            return [EncoderSample(stamp, self.joints, position)] if self._on_grid(stamp) else []
        t0, p0 = previous
        if stamp - t0 > self.max_gap_ns:
            return [EncoderSample(stamp, self.joints, position)] if self._on_grid(stamp) else []
        first = t0 + 1 + (self.phase_ns - (t0 + 1)) % self.period_ns  # first grid time after t0
        out = []
        for grid in range(first, stamp + 1, self.period_ns):
            weight = (grid - t0) / (stamp - t0)
            out.append(EncoderSample(grid, self.joints, p0 + weight * (position - p0)))
        return out

    def _on_grid(self, stamp: int) -> bool:
        return (stamp - self.phase_ns) % self.period_ns == 0
