"""Reading a sampled reference: plain arrays, batches, or trajectory objects.

``simulate(reference, dt)`` accepts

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

from dataclasses import dataclass
from typing import Any

import numpy as np

from flexaxis_msgs_py.checks import require_finite_array


@dataclass(frozen=True)
class ReferenceSamples:
    """Reference samples as (M, N) arrays; velocity/acceleration are None if not given."""

    position: np.ndarray
    velocity: np.ndarray | None
    acceleration: np.ndarray | None
    batched: bool  # False when the caller passed a single (1-D) reference

    def unbatch(self, values: np.ndarray) -> np.ndarray:
        """Give results the caller's shape: (N,) for a single reference, else (M, N)."""
        return values[0] if not self.batched else values


def _as_2d(name: str, values: Any) -> tuple[np.ndarray, bool]:
    array = require_finite_array(name, values, ndim=(1, 2))
    if array.ndim == 1:
        return array[None, :], False
    if array.shape[1] == 0:
        raise ValueError(f"{name} must not be empty")
    return array, True


def read_reference(reference: Any) -> ReferenceSamples:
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
        return ReferenceSamples(position, extras["velocity"], extras["acceleration"], batched)
    position, batched = _as_2d("reference", reference)
    return ReferenceSamples(position, None, None, batched)


def backward_difference(values: np.ndarray, previous: np.ndarray | float, dt: float) -> np.ndarray:
    """(v_k - v_{k-1}) / dt along the last axis, with v_{-1} = ``previous``."""
    previous = np.broadcast_to(np.asarray(previous, dtype=float), values.shape[:-1])[..., None]
    return np.diff(values, axis=-1, prepend=previous) / dt
