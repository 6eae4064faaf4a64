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

from flexaxis_sim.plant.model import AxisModel, AxisResponse, AxisSample, AxisStepper
from flexaxis_sim.plant.nominal import DEFAULT_SERVO_PERIOD_S, AxisParameters
from flexaxis_sim.plant.reduced import ReducedModel
from flexaxis_sim.plant.reference import TrajectoryBatch
from flexaxis_sim.plant.simulate import simulate_many
from flexaxis_sim.plant.two_mass import TwoMassAxis, TwoMassParameters, closed_loop_mode, tune_transmission

__all__ = [
    "AxisModel",
    "AxisParameters",
    "AxisResponse",
    "AxisSample",
    "AxisStepper",
    "DEFAULT_SERVO_PERIOD_S",
    "ReducedModel",
    "TrajectoryBatch",
    "TwoMassAxis",
    "TwoMassParameters",
    "closed_loop_mode",
    "tune_transmission",
    "simulate_many",
]
