"""Simulated flexible axes: the public names of the plant models.

- :class:`ReducedModel`: the paper's closed-loop model, eq. (1).
- :class:`TwoMassAxis`: motor, transmission and load inside a cascaded P/PI loop.
- :class:`AxisParameters`: the nominal axis the nodes and the demo assume.
- :func:`simulate_many`: many parameter sets (a frequency sweep) in one call.

Every model has ``simulate(reference, dt)`` (batch: a 1-D reference, an (M, N)
batch, or an object with ``.position`` and optionally ``.velocity`` and
``.acceleration``) and ``stepper(dt, initial_position=...)`` (streaming: one
setpoint in, one :class:`AxisSample` out, bit-identical to the batch path).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from ._axis_base import AxisModel, AxisResponse, AxisSample, AxisStepper
from .axis_parameters import DEFAULT_SERVO_PERIOD_S, AxisParameters
from .reduced_model import ReducedModel
from .two_mass import TwoMassAxis, TwoMassParameters, closed_loop_mode, tune_transmission

__all__ = [
    "AxisModel",
    "AxisParameters",
    "AxisResponse",
    "AxisSample",
    "AxisStepper",
    "DEFAULT_SERVO_PERIOD_S",
    "ReducedModel",
    "TwoMassAxis",
    "TwoMassParameters",
    "closed_loop_mode",
    "tune_transmission",
    "simulate_many",
]


def simulate_many(models: Iterable[AxisModel], reference: Any, dt: float, *, output: str = "motor") -> np.ndarray:
    """Positions for every model on the same reference(s): shape (P, N) or (P, M, N).

    Each model runs its batch path once over all M references (one C loop per
    state block); the loop here is over parameter sets, never over samples.
    """
    return np.stack([model.simulate(reference, dt, output=output) for model in models])
