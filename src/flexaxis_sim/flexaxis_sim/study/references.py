"""The moves the study simulates: laws planned by ``flexaxis_planner`` and their unfiltered bases.

Every vibration-cancelling law is a bang-bang base convolved with a filter (ARCHITECTURE.md, "The one idea").
A ``LawSpec`` names one law tuned to one design frequency; it gives the sampled law, the
sampled base the law filters (the time-optimal bang-bang for the shapers, the base with
T1, T2 ≥ T_j for the jerk laws), and the continuous base and filter the closed forms need.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexaxis_planner.filters import Filter
from flexaxis_planner.laws import JERK_LAWS, SMOOTH_LAW_NAMES, law_filter, plan, sample_grid
from flexaxis_planner.machine import Limits
from flexaxis_planner.bases.bangbang import BangBang, size_bangbang
from flexaxis_planner.bases.smooth import SMOOTH_LAWS

from flexaxis_sim.study.scenario import Scenario

__all__ = ["Reference", "LawSpec", "smooth_reference", "ReferenceBatch", "batch"]


@dataclass(frozen=True)
class Reference:
    """A sampled rest-to-rest reference (m, m/s, m/s² at t_k = k·dt) that stops at ``duration_s`` (T_f)."""

    label: str
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    duration_s: float
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def target(self) -> float:
        return float(self.position[-1])


@dataclass(frozen=True)
class LawSpec:
    """Law ``law`` designed for ``design_frequency_hz`` (None: the scenario's mode) with ``plan`` options."""

    law: str
    design_frequency_hz: float | None = None
    options: dict[str, Any] = field(default_factory=dict)
    label: str | None = None

    @property
    def name(self) -> str:
        return self.label or self.law

    @property
    def is_smooth(self) -> bool:
        return self.law in SMOOTH_LAW_NAMES

    def _modes(self, scenario: Scenario):
        return None if self.law == "bangbang" or self.is_smooth else scenario.design_mode(self.design_frequency_hz)

    def reference(self, scenario: Scenario) -> Reference:
        """The law planned for the scenario's move and sampled at its dt."""
        tr = plan(self.law, 0.0, scenario.distance_m, scenario.limits, self._modes(scenario), scenario.dt,
                  **self.options)
        return Reference(self.name, np.asarray(tr.position), np.asarray(tr.velocity), np.asarray(tr.acceleration),
                         float(tr.duration_s), dict(tr.metadata))

    def filter(self, scenario: Scenario) -> Filter | None:
        """The law's filter (None for the bang-bang and the smooth laws)."""
        if self.law == "bangbang" or self.is_smooth:
            return None
        return law_filter(self.law, [self._modes(scenario)], dict(self.options))

    def base_profile(self, scenario: Scenario) -> BangBang:
        """The bang-bang base the filter acts on: T1, T2 ≥ T_j for the jerk laws, time-optimal otherwise."""
        if self.is_smooth:
            raise ValueError(f"law '{self.law}' has no bang-bang base (a smooth law)")
        filt = self.filter(scenario)
        spacing = filt.duration_s if (filt is not None and self.law in JERK_LAWS) else 0.0
        return size_bangbang(scenario.distance_m, scenario.max_velocity, scenario.max_acceleration, spacing)

    def base_reference(self, scenario: Scenario) -> Reference:
        """The base sampled like the law: the same move with the filter removed."""
        base = self.base_profile(scenario)
        t = sample_grid(base.duration_s, scenario.dt)
        p, v, a = base.profile(0.0).derivatives(t, 3)
        p[-1], v[-1], a[-1] = scenario.distance_m, 0.0, 0.0
        return Reference(f"{self.name} base", p, v, a, base.duration_s, {"base": "bangbang"})


def smooth_reference(scenario: Scenario, law: str, duration_s: float) -> Reference:
    """Smooth law ``law`` lasting ``duration_s``: the acceleration limit is set so that it binds.

    The velocity limit is raised out of the way; the peak acceleration is c_a·D/T².
    """
    if law not in SMOOTH_LAWS:
        raise ValueError(f"law must be one of {sorted(SMOOTH_LAWS)}, got {law!r}")
    shape = SMOOTH_LAWS[law]
    d = scenario.distance_m
    acceleration = shape.peak_acceleration * d / duration_s**2
    velocity = 2.0 * shape.peak_velocity * d / duration_s
    tr = plan(law, 0.0, d, Limits(velocity, acceleration), None, scenario.dt)
    if not math.isclose(tr.duration_s, duration_s, rel_tol=1e-9):
        raise RuntimeError(f"{law}: planned duration {tr.duration_s} s differs from the requested {duration_s} s")
    return Reference(f"{law} T={duration_s:.4g}s", np.asarray(tr.position), np.asarray(tr.velocity),
                     np.asarray(tr.acceleration), float(tr.duration_s), dict(tr.metadata))


@dataclass(frozen=True)
class ReferenceBatch:
    """References padded to one length N (held at the target): what ``simulate`` accepts as (M, N)."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray

    @property
    def samples(self) -> int:
        return int(self.position.shape[1])


def batch(references: list[Reference], samples: int) -> ReferenceBatch:
    """Stack ``references``, each held at rest at its target up to ``samples`` samples."""
    shape = (len(references), samples)
    position, velocity, acceleration = np.empty(shape), np.zeros(shape), np.zeros(shape)
    for i, r in enumerate(references):
        n = r.position.size
        if n > samples:
            raise ValueError(f"samples must be >= the longest reference ({n}), got {samples}")
        position[i, :n], position[i, n:] = r.position, r.position[-1]
        velocity[i, :n] = r.velocity
        acceleration[i, :n] = r.acceleration
    return ReferenceBatch(position, velocity, acceleration)
