"""The moves the study simulates: laws planned by ``flexaxis_planner`` and their unfiltered bases.

Every vibration-cancelling law is a base convolved with a filter (ARCHITECTURE.md, "The one idea").
A ``LawSpec`` names one law tuned to one design frequency; the planner's ``Motion`` for the
scenario's move gives the sampled law, its base sampled alike (``Motion.base_motion``: the
time-optimal bang-bang for the shapers, the base with T1, T2 ≥ T_j for the jerk laws), and
the bang-bang and the filter the closed forms need. Sampled moves are the planner's
``Trajectory``, with the study's name for the move in ``metadata["label"]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from flexaxis_planner import Limits, Motion, Trajectory, build_motion, plan
from flexaxis_planner.bases import SMOOTH_LAWS, BangBang
from flexaxis_planner.filters import Filter
from flexaxis_planner.law_table import LAWS, law_row
from flexaxis_planner.laws import as_modes
from flexaxis_sim.study.scenario import Scenario

__all__ = ["LawSpec", "smooth_reference", "labelled"]


def labelled(trajectory: Trajectory, label: str) -> Trajectory:
    """``trajectory`` with ``label`` in its metadata (the study's name for the move)."""
    return replace(trajectory, metadata={**trajectory.metadata, "label": label})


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
        return law_row(self.law).family == "smooth"

    def _modes(self, scenario: Scenario):
        return scenario.design_mode(self.design_frequency_hz) if law_row(self.law).uses_mode else None

    def motion(self, scenario: Scenario) -> Motion:
        """The planner's continuous law for the scenario's move (0 to ``distance_m``, one joint)."""
        return build_motion(self.law, np.zeros(1), np.array([scenario.distance_m]), scenario.limits.per_joint(1),
                            as_modes(self._modes(scenario)), dict(self.options))

    def reference(self, scenario: Scenario) -> Trajectory:
        """The law planned for the scenario's move and sampled at its dt."""
        return labelled(self.motion(scenario).sample(scenario.dt, scalar=True), self.name)

    def filter(self, scenario: Scenario) -> Filter | None:
        """The law's filter (None for the bang-bang and the smooth laws)."""
        return self.motion(scenario).filter

    def bangbang_motion(self, scenario: Scenario) -> Motion:
        """:meth:`motion`, checked to have a bang-bang base (``bangbangs``); ValueError otherwise."""
        motion = self.motion(scenario)
        if motion.bangbangs is None:
            raise ValueError(f"law '{self.law}' has no bang-bang base (a {motion.base_kind} base)")
        return motion

    def base_profile(self, scenario: Scenario) -> BangBang:
        """The bang-bang base the filter acts on: T1, T2 ≥ T_j for the jerk laws, time-optimal otherwise."""
        return self.bangbang_motion(scenario).bangbangs[0]

    def base_reference(self, scenario: Scenario) -> Trajectory:
        """The base sampled like the law: the same move with the filter removed."""
        base = self.bangbang_motion(scenario).base_motion()
        return labelled(base.sample(scenario.dt, scalar=True), f"{self.name} base")


def smooth_reference(scenario: Scenario, law: str, duration_s: float) -> Trajectory:
    """Smooth law ``law`` lasting ``duration_s``: the acceleration limit is set so that it binds.

    The velocity limit is raised out of the way; the peak acceleration is c_a·D/T².
    """
    row = LAWS.get(law) if isinstance(law, str) else None
    if row is None or row.family != "smooth":
        raise ValueError(f"law must be one of {sorted(SMOOTH_LAWS)}, got {law!r}")
    shape = SMOOTH_LAWS[law]
    d = scenario.distance_m
    acceleration = shape.peak_acceleration * d / duration_s**2
    velocity = 2.0 * shape.peak_velocity * d / duration_s
    tr = plan(law, 0.0, d, Limits(velocity, acceleration), None, scenario.dt)
    if not math.isclose(tr.duration_s, duration_s, rel_tol=1e-9):
        raise RuntimeError(f"{law}: planned duration {tr.duration_s} s differs from the requested {duration_s} s")
    return labelled(tr, f"{law} T={duration_s:.4g}s")
