"""A planned law: ``Motion`` (continuous time, one (base, filter, spacing) entry per joint) and ``Trajectory``
(the law sampled at servo rate).

``Motion.joints[j]`` is joint j's ``JointPlan``: its base (a ``KnotProfile``, or any object with
``derivative``/``derivatives``: the smooth laws, a followed move), the filter it goes through (None
unfiltered) and its phase spacing (the jerk laws' box width). A shared tuning is J equal entries;
``synchronised`` says whether the bases were planned as one time-synchronised move (one tuning, or an
unfiltered law) or each alone and stretched so that base + filter ends together.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from flexaxis_msgs_py.checks import require_positive
from flexaxis_planner.bases.bangbang import BangBang
from flexaxis_planner.bases.knots import KnotProfile
from flexaxis_planner.filters import Evaluator, Filter
from flexaxis_planner.machine import Limits

__all__ = ["Trajectory", "JointPlan", "Motion", "sample_grid", "base_end_s", "MAX_SAMPLES"]

MAX_SAMPLES = 10_000_000


@dataclass(frozen=True)
class Trajectory:
    """A law sampled at t_k = k·dt: arrays (N+1,) for one joint, (N+1, J) for J joints.

    ``duration_s`` is T_f, the instant the reference stops (t[-1] = ⌈T_f/dt⌉·dt ≥ T_f).
    ``metadata`` holds the base duration, filter, shaper impulses, T_j, design jerk,
    ``needs_headroom`` and the limits the law ``promises`` to hold.
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    duration_s: float
    law: str
    dt: float
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def joints_count(self) -> int:
        return 1 if self.position.ndim == 1 else int(self.position.shape[1])

    @property
    def start(self) -> np.ndarray:
        return self.position[0]

    @property
    def target(self) -> np.ndarray:
        return self.position[-1]


@dataclass(frozen=True)
class JointPlan:
    """One joint's part of a law: ``base`` through ``filter`` (None: unfiltered), bang-bang phases ≥ ``spacing_s``."""

    base: Any
    filter: Filter | None = None
    spacing_s: float = 0.0


@dataclass
class Motion:
    """The continuous-time law for J joints: p_j(t) = (h_j * b_j)(t), base b_j through the filter h_j.

    ``base_kind`` names the base planner of ``flexaxis_planner.bases.plans`` that made the bases and
    replans them (``bangbang``, ``spaced_bangbang``, ``jerk_limited``, ``smooth``, ``optimal``,
    ``optimal_jerk_limited``). ``bangbangs`` holds each joint's sized bang-bang (a, T1, T2) when the
    base is one: the parameters of the closed forms (A_base(s) = Σ_k Δa_k e^{−s t_k}/s). The filtered
    bases are prepared once; ``derivatives`` evaluates them, ``sample`` samples them at servo rate.
    """

    law: str
    start: np.ndarray
    target: np.ndarray
    duration_s: float
    limits: list[Limits]
    joints: list[JointPlan]
    base_kind: str = "bangbang"
    base_duration_s: float = 0.0
    acceleration_caps: list[float] = field(default_factory=list)
    metadata: dict[str, Any] = field(default_factory=dict)
    bangbangs: list[BangBang] | None = None
    synchronised: bool = True
    _evaluators: list[Evaluator] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        self._evaluators = [j.filter.prepare(j.base) if j.filter is not None else j.base for j in self.joints]

    @property
    def filter(self) -> Filter | None:
        """The filter of every joint (synchronised), else the longest joint's."""
        if self.synchronised:
            return self.joints[0].filter
        return max((j.filter for j in self.joints), key=lambda f: f.duration_s)  # type: ignore[union-attr]

    @property
    def joint_filters(self) -> list[Filter] | None:
        """Each joint's filter when each joint was tuned alone, None when they share one."""
        return None if self.synchronised else [j.filter for j in self.joints]  # type: ignore[misc]

    @property
    def bases(self) -> list[KnotProfile] | None:
        """Each joint's knot-profile base (None for a smooth base)."""
        return None if self.base_kind == "smooth" else [j.base for j in self.joints]

    @property
    def smooth(self) -> list[Any] | None:
        """Each joint's smooth move (None unless the base is smooth)."""
        return [j.base for j in self.joints] if self.base_kind == "smooth" else None

    @property
    def spacing_s(self) -> float:
        """The largest phase spacing of the bases (the jerk laws: the box width)."""
        return max(j.spacing_s for j in self.joints)

    def filter_of(self, joint: int) -> Filter | None:
        """The filter of joint ``joint``."""
        return self.joints[joint].filter

    def filter_durations_s(self) -> list[float]:
        """Each joint's filter duration F_j."""
        return [j.filter.duration_s if j.filter is not None else 0.0 for j in self.joints]

    def spacing_of(self, joint: int) -> float:
        """The base's phase spacing of joint ``joint`` (the jerk laws: its box width)."""
        return self.joints[joint].spacing_s

    def with_bases(self, bases: list[Any]) -> "Motion":
        """The same motion with new bases, each through its joint's filter and spacing."""
        return replace(self, joints=[replace(j, base=b) for j, b in zip(self.joints, bases)])

    @property
    def joints_count(self) -> int:
        return int(self.start.size)

    def derivative(self, t: np.ndarray, order: int) -> np.ndarray:
        """``order``-th derivative of every joint at times ``t``: shape (len(t), J)."""
        t = np.asarray(t, dtype=float)
        if self.joints_count == 1:
            return np.asarray(self._evaluators[0].derivative(t, order))[:, None]
        return np.stack([e.derivative(t, order) for e in self._evaluators], axis=-1)

    def derivatives(self, t: np.ndarray, count: int = 4) -> np.ndarray:
        """Derivatives 0..count−1 of every joint at times ``t``: shape (count, len(t), J)."""
        return np.stack([e.derivatives(t, count) for e in self._evaluators], axis=-1)

    def at_time(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(p, v, a, jerk) of every joint: each (J,) for a scalar ``t``, (len(t), J) for 1-D ``t``.

        From T_f on the law is the target at rest, as the last sample of ``sample``.
        """
        times = np.atleast_1d(np.asarray(t, dtype=float))
        values = self.derivatives(times, 4)
        done = times >= self.duration_s
        values[0, done] = self.target
        values[1:, done] = 0.0
        if np.ndim(t) == 0:
            values = values[:, 0]
        return values[0], values[1], values[2], values[3]

    def sample(self, dt: float, scalar: bool = False) -> Trajectory:
        """The law on t_k = k·dt, k = 0..⌈T_f/dt⌉; the last sample is the target at rest exactly.

        ``scalar`` gives (N+1,) arrays for a one-joint move, else (N+1, J).
        """
        step = require_positive("dt", dt)
        if scalar and self.joints_count != 1:
            raise ValueError(f"scalar sampling needs a one-joint move, got {self.joints_count} joints")
        t = sample_grid(self.duration_s, step)
        n = t.size - 1
        values = list(np.empty((4, t.size, self.joints_count)))
        if n > 0:
            evaluated = self.derivatives(t[:n], 4)
            for order in range(4):
                values[order][:n] = evaluated[order]
        for order in range(4):
            values[order][n] = self.target if order == 0 else 0.0
        if scalar:
            values = [v[:, 0] for v in values]
        for v in values:
            v.setflags(write=False)
        t.setflags(write=False)
        return Trajectory(t, values[0], values[1], values[2], values[3], self.duration_s, self.law, step,
                          dict(self.metadata))

    def base_motion(self) -> "Motion":
        """The same move with the filter removed: the bases alone, T_f = the base duration.

        An unfiltered law (bang-bang, smooth) is its own base.
        """
        if self.filter is None:
            return self
        meta = {"base": self.base_kind, "base_duration_s": self.base_duration_s, "filter": "none",
                "filter_duration_s": 0.0, "needs_headroom": False}
        return replace(self, duration_s=self.base_duration_s, joints=[replace(j, filter=None) for j in self.joints],
                       synchronised=True, metadata=meta)


def sample_grid(duration_s: float, dt: float) -> np.ndarray:
    """t_k = k·dt for k = 0..⌈T_f/dt⌉ (a tick within 1e-9·dt of T_f counts as T_f)."""
    n = max(0, int(math.ceil(duration_s / dt - 1e-9)))
    if n + 1 > MAX_SAMPLES:
        raise ValueError(f"dt={dt} gives {n + 1} samples for a {duration_s:g} s move; at most {MAX_SAMPLES} allowed")
    return np.arange(n + 1) * dt


def base_end_s(base: KnotProfile) -> float:
    """The instant a base comes to rest (its last knot; 0 for a base at rest)."""
    return float(base.times[-1]) if base.times.size else 0.0
