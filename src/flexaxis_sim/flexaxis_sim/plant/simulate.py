"""Many parameter sets on the same reference(s) in one call (a frequency sweep)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from flexaxis_sim.plant.model import AxisModel


def simulate_many(models: Iterable[AxisModel], reference: Any, dt: float, *, output: str = "motor") -> np.ndarray:
    """Positions for every model on the same reference(s): shape (P, N) or (P, M, N).

    Each model runs its batch path once over all M references (one C loop per
    state block); the loop here is over parameter sets, never over samples.
    """
    return np.stack([model.simulate(reference, dt, output=output) for model in models])
