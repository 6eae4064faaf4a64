"""Simulate references on axis models and measure each move (ARCHITECTURE.md, "Measuring residual vibration").

The residual vibration of a move is the amplitude, at the instant the fit starts (T_f
unless told otherwise), of the mode's oscillation in x_ref − x: ``metrics.fit_residual_vibration``
(least squares on a constant, the model's mode and its decaying real closed-loop poles: k_v
for eq. (1), the velocity and current loops' poles for the two-mass axis). The maximum
|x_ref − x| after T_f and the cycle time (0.2 mm band) come from ``measure.metrics.move_metrics``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from flexaxis_planner import Trajectory
from flexaxis_sim.measure.metrics import fit_residual_vibration, move_metrics
from flexaxis_sim.plant import simulate_many
from flexaxis_sim.plant.model import AxisModel
from flexaxis_sim.plant.reduced import ReducedModel
from flexaxis_sim.plant.reference import TrajectoryBatch
from flexaxis_sim.plant.two_mass import TwoMassAxis
from flexaxis_sim.study.scenario import Scenario

__all__ = ["MoveMeasure", "measure", "model_mode", "model_gains", "lag_rates", "samples_for"]


@dataclass(frozen=True)
class MoveMeasure:
    """One simulated move: residual amplitude (m) at ``fit_from_s``, max |error| after T_f (m), cycle time (s).

    ``own_end_residual_m`` is the residual fitted from the move's own T_f (``residual_m`` itself
    when the fit starts there).
    """

    residual_m: float
    max_error_after_m: float
    cycle_time_s: float
    fit_from_s: float
    duration_s: float
    own_end_residual_m: float = math.nan

    @property
    def settled(self) -> bool:
        return math.isfinite(self.cycle_time_s)


def model_mode(model: AxisModel) -> tuple[float, float]:
    """(frequency_hz, damping_ratio) of the model's mode (the two-mass axis: its closed-loop mode)."""
    if isinstance(model, ReducedModel):
        return model.frequency_hz, model.damping_ratio
    if isinstance(model, TwoMassAxis):
        return model.closed_loop_mode()
    raise ValueError(f"model must be a ReducedModel or a TwoMassAxis, got {type(model).__name__}")


def model_gains(model: AxisModel) -> tuple[float, float]:
    """(k_v, k_fv) of the model's position loop."""
    if isinstance(model, ReducedModel):
        return model.kv, model.kfv
    if isinstance(model, TwoMassAxis):
        return model.parameters.kv, model.parameters.kfv
    raise ValueError(f"model must be a ReducedModel or a TwoMassAxis, got {type(model).__name__}")


def lag_rates(model: AxisModel, dt: float) -> list[float]:
    """Decay rates (1/s) of the model's real closed-loop poles that a record sampled at dt can show."""
    poles = np.linalg.eigvals(model.continuous_model()[0])
    fastest = 0.45 * 2.0 * math.pi / dt
    real = [-p.real for p in poles if abs(p.imag) <= 1e-9 * max(abs(p), 1.0) and 0.0 < -p.real < fastest]
    return sorted(float(r) for r in real)


def samples_for(references: Sequence[Trajectory], scenario: Scenario) -> int:
    """Samples that hold the longest reference plus ``tail_s`` of rest."""
    longest = max(r.position.size for r in references)
    return longest + int(math.ceil(scenario.tail_s / scenario.dt))


def measure(models: Sequence[AxisModel], references: Sequence[Trajectory], scenario: Scenario, *,
            output: str = "motor", fit_from_s: Sequence[float | None] | None = None,
            tick: Callable[[int], None] | None = None, keep_positions: bool = False
            ) -> tuple[list[list[MoveMeasure]], np.ndarray | None]:
    """Simulate every reference on every model; measurements indexed [model][reference].

    ``fit_from_s[j]`` starts the residual fit of reference j at that instant instead of
    its own T_f (used to read an unfiltered base's oscillation at the filtered law's T_f).
    The fit uses each model's own mode and real poles (``lag_rates``). ``tick(1)`` is called after each measured move.
    Returns the measurements and, if ``keep_positions``, the positions (P, M, N).
    """
    refs = list(references)
    starts = list(fit_from_s) if fit_from_s is not None else [None] * len(refs)
    if len(starts) != len(refs):
        raise ValueError(f"fit_from_s must give one value per reference ({len(refs)}), got {len(starts)}")
    n = samples_for(refs, scenario)
    stacked = TrajectoryBatch.stack(refs, n)
    t = np.arange(n) * scenario.dt
    kept = np.empty((len(models), len(refs), n)) if keep_positions else None
    out: list[list[MoveMeasure]] = []
    for i, model in enumerate(models):
        x = simulate_many([model], stacked, scenario.dt, output=output)[0]
        if kept is not None:
            kept[i] = x
        f, z = model_mode(model)
        kv, _ = model_gains(model)
        rates = lag_rates(model, scenario.dt)
        row = []
        for j, ref in enumerate(refs):
            start = ref.duration_s if starts[j] is None else float(starts[j])
            m = move_metrics(t, stacked.position[j], x[j], ref.target, scenario.band_m, frequency_hz=f,
                             damping_ratio=z, kv=kv, t_final=start, identify=False)
            i = int(np.searchsorted(t, start, side="left"))
            fit = float(fit_residual_vibration(t[i:] - t[i], stacked.position[j, i:] - x[j, i:], f, z,
                                               rates)["residual_vibration_m"])
            own = fit
            if start != ref.duration_s:  # also from its own end (a base's residual for the standard V)
                k = int(np.searchsorted(t, ref.duration_s, side="left"))
                own = float(fit_residual_vibration(t[k:] - t[k], stacked.position[j, k:] - x[j, k:], f, z,
                                                   rates)["residual_vibration_m"])
            row.append(MoveMeasure(fit, float(m.max_error_after_m), float(m.cycle_time_s), start,
                                   ref.duration_s, own))
            if tick is not None:
                tick(1)
        out.append(row)
    return out, kept
