"""A swept excitation through the project's plant: the setpoints of step 1's sweep and the tool's measured position.

The plant is eq. (1)'s axis (``ReducedModel``, full velocity feedforward) with structural modes
(``flexaxis_sim.plant.structure``); the measurement is the load (tool) position with Gaussian noise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexaxis_planner.bases.sweep import plan_sweep
from flexaxis_sim.plant.reduced import ReducedModel

DT = 1e-3
CENTRE_M = 0.2


@dataclass
class SweepRecord:
    t: np.ndarray
    setpoint: np.ndarray
    measured: np.ndarray
    amplitude_m: float


def sweep_record(first: tuple[float, float], structure: tuple[tuple[float, float, float], ...], *,
                 duration_s: float = 60.0, start_hz: float = 3.0, end_hz: float = 40.0, noise_m: float = 5e-6,
                 rest_s: float = 5.0, seed: int = 1) -> SweepRecord:
    """The sweep (a 10 m/s², 1 m/s joint standing at 0.2 m of [0, 0.5] m) and the plant's noisy tool position."""
    sweep = plan_sweep(CENTRE_M, 0.0, 0.5, 1.0, 10.0, DT, start_hz, end_hz, duration_s)
    sampled = sweep.sample(DT)
    setpoint = np.concatenate([sampled.p, np.full(int(round(rest_s / DT)), CENTRE_M)])
    plant = ReducedModel(first[0], first[1], structure=structure)
    measured = plant.simulate(setpoint, DT, output="load")
    measured = measured + noise_m * np.random.default_rng(seed).standard_normal(measured.size)
    return SweepRecord(np.arange(setpoint.size) * DT, setpoint, measured, sweep.amplitude_m)
