"""Reading a sampled reference: plain arrays, batches, or trajectory objects.

Every form is read into one ``TrajectoryBatch``: (M, N) arrays, M references of N samples
(the planner's ``Trajectory`` is one reference; ``TrajectoryBatch.stack`` pads several to
one length, each held at rest on its target). ``simulate(reference, dt)`` accepts

- a 1-D array of N position samples (one reference),
- a 2-D array (M, N): M references of N samples each (a batch),
- any object with a ``.position`` attribute (1-D or 2-D) and optionally
  ``.velocity`` and ``.acceleration`` of the same shape (the planner's
  Trajectory has these names).

When a feedforward needs a velocity or an acceleration that the reference does
not carry, it is derived from the held samples by a backward difference,
v_k = (x_k - x_{k-1}) / dt with x_{-1} the initial position, and
a_k = (v_k - v_{k-1}) / dt with v_{-1} = 0. The difference keeps sum(v) dt equal
to the distance moved, as the held staircase does.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from flexaxis_msgs_py.checks import require_finite_array

__all__ = ["TrajectoryBatch", "read_reference", "backward_difference"]


@dataclass(frozen=True)
class TrajectoryBatch:
    """M sampled references as (M, N) arrays; velocity/acceleration are None if not given.

    ``batched`` is False when the caller passed a single (1-D) reference.
    """

    position: np.ndarray
    velocity: np.ndarray | None = None
    acceleration: np.ndarray | None = None
    batched: bool = True

    @property
    def samples(self) -> int:
        """N, the samples of every reference."""
        return int(self.position.shape[1])

    def unbatch(self, values: np.ndarray) -> np.ndarray:
        """Give results the caller's shape: (N,) for a single reference, else (M, N)."""
        return values[0] if not self.batched else values

    @classmethod
    def stack(cls, trajectories: Sequence[Any], samples: int) -> "TrajectoryBatch":
        """1-D ``trajectories`` (``.position``, ``.velocity``, ``.acceleration``), each held at rest
        on its last position up to ``samples`` samples."""
        shape = (len(trajectories), samples)
        position, velocity, acceleration = np.empty(shape), np.zeros(shape), np.zeros(shape)
        for i, r in enumerate(trajectories):
            n = r.position.size
            if n > samples:
                raise ValueError(f"samples must be >= the longest reference ({n}), got {samples}")
            position[i, :n], position[i, n:] = r.position, r.position[-1]
            velocity[i, :n] = r.velocity
            acceleration[i, :n] = r.acceleration
        return cls(position, velocity, acceleration)


def _as_2d(name: str, values: Any) -> tuple[np.ndarray, bool]:
    array = require_finite_array(name, values, ndim=(1, 2))
    if array.ndim == 1:
        return array[None, :], False
    if array.shape[1] == 0:
        raise ValueError(f"{name} must not be empty")
    return array, True


def read_reference(reference: Any) -> TrajectoryBatch:
    """Validate and normalise a reference (see the module docstring for the accepted forms)."""
    if hasattr(reference, "position"):
        position, batched = _as_2d("reference.position", reference.position)
        extras = {}
        for field in ("velocity", "acceleration"):
            values = getattr(reference, field, None)
            if values is None:
                extras[field] = None
                continue
            array, _ = _as_2d(f"reference.{field}", values)
            if array.shape != position.shape:
                raise ValueError(
                    f"reference.{field} must have the shape of reference.position {position.shape}, "
                    f"got {array.shape}"
                )
            extras[field] = array
        return TrajectoryBatch(position, extras["velocity"], extras["acceleration"], batched)
    position, batched = _as_2d("reference", reference)
    return TrajectoryBatch(position, None, None, batched)


def backward_difference(values: np.ndarray, previous: np.ndarray | float, dt: float) -> np.ndarray:
    """(v_k - v_{k-1}) / dt along the last axis, with v_{-1} = ``previous``."""
    previous = np.broadcast_to(np.asarray(previous, dtype=float), values.shape[:-1])[..., None]
    return np.diff(values, axis=-1, prepend=previous) / dt
