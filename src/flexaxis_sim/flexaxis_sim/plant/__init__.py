"""Simulated flexible axes: the public names of the plant models.

- :class:`ReducedModel`: the paper's closed-loop model, eq. (1).
- :class:`TwoMassAxis`: motor, transmission and load inside a cascaded P/PI loop.
- :class:`StructuralMode`: a structural mode of the load beyond either model's own (``structure=`` of
  :class:`ReducedModel`, ``structural_modes`` of :class:`TwoMassParameters`).
- :class:`AxisParameters`: the nominal axis the nodes and the demo assume.
- :func:`simulate_many`: many parameter sets (a frequency sweep) in one call.

Every model has ``simulate(reference, dt)`` (batch: a 1-D reference, an (M, N)
batch, or an object with ``.position`` and optionally ``.velocity`` and
``.acceleration``) and ``stepper(dt, initial_position=...)`` (streaming: one
setpoint in, one :class:`AxisSample` out, bit-identical to the batch path).
"""

from __future__ import annotations

import importlib
from typing import Any

_HOMES = {
    "AxisModel": "model",
    "AxisResponse": "model",
    "AxisSample": "model",
    "AxisStepper": "model",
    "AxisParameters": "nominal",
    "DEFAULT_SERVO_PERIOD_S": "nominal",
    "ReducedModel": "reduced",
    "TrajectoryBatch": "reference",
    "simulate_many": "simulate",
    "StructuralMode": "structure",
    "TwoMassAxis": "two_mass",
    "TwoMassParameters": "two_mass",
    "closed_loop_mode": "two_mass",
    "tune_transmission": "two_mass",
}
__all__ = list(_HOMES)


def __getattr__(name: str) -> Any:
    """Import a public name's module on first use (PEP 562).

    ``flexaxis_sim.plant.nominal`` is what a node reads at start; the models pull in scipy,
    so they load only when asked for.
    """
    if name not in _HOMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{_HOMES[name]}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
