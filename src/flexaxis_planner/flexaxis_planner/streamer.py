"""Online setpoint streamer for the planner node: one tick per servo period, goals preempt.

``SetpointStreamer(law, start, limits, mode, dt, **options)``

- ``set_goal(target) -> PlanInfo`` may be called between any two ticks. At rest it plans
  the law exactly as ``plan`` does, so the ``step()`` outputs equal ``plan(...)`` sample
  for sample. Mid-move it PREEMPTS: the BASE profile is replanned with Ruckig from the
  base's own state at the next tick t_p (any start state), and the old base before t_p is
  kept, so the filter's memory carries the output across t_p with no jump in position,
  velocity or acceleration. The filter's zeros do not depend on the base, so the new
  move still cancels the mode.
- ``step() -> (position, velocity, acceleration)``, arrays of shape (J,), for the next tick;
  idle, it holds the last position at rest.

Set_goal precomputes the whole remaining move on the tick grid; ``step`` only indexes.

A preemption can also be planned off the tick path: ``preemption(target, at_tick)``
captures what the plan needs (cheap, between ticks: a frozen snapshot of the old move, its
samples, the law, modes, options, limits, tick period and envelope, no reference to the
streamer), :meth:`Preemption.plan` computes the successor and samples it (about a
millisecond; pure, so any thread may run it while ticks go on), and ``install(planned)``
at tick ``at_tick`` only swaps arrays. The replan itself is the old base's own
(``bases.plans``: each base kind replans itself).
``set_goal`` mid-move is exactly ``install(preemption(target, tick).plan())``.

A move from rest can be planned off the tick path the same way: ``start_request(target)``
captures the hold and the goal, :meth:`StartRequest.plan` plans and samples the law (pure),
and ``start(planned)`` begins it at whatever tick it is called (at rest the move does not
depend on its first tick). ``set_goal`` at rest is exactly ``start(start_request(target).plan())``.

A timed path (``bases.timed_path``: points someone else timed, interpolated as joint_trajectory_controller
does) is a move too: ``path_start(points)`` from rest, ``path_preemption(points, at_tick)`` mid-move, and
``set_path`` inline, each planned by a pure request (:class:`PathStart`, :class:`PathPreemption`) whose
result ``start``/``install`` take like any other. Its base is the path, from the state held (from rest) or
from the old base's state at the preemption tick (the old base kept before it, as JTC replaces a trajectory
from the state it commands), through each joint's law filter (``laws.path_filters``: a positive filter
alone). Refused (ValueError, one line): a law that cannot shape paths, a point at fault (``path_refusal``:
the interpolation leaves the stroke or the limits), shaping that deviates from the path by more than
``max_path_deviation_m``, and, as every plan, shaped samples that would leave the envelope. A point goal
mid-path replans the path's base as the law's point moves are (``bases.plans.TimedPathBase``).

Guarantees across a preemption (checked exactly on the knots, with a fallback):

- bang-bang bases are replanned second order (acceleration free, v_max and a_max kept);
  a positive filter keeps the output within v_max and a_max;
- box laws (jerk, damped_jerk) keep their design jerk J = a·h(0): the output jerk is
  ∫ h(τ) da_b(t − τ), bounded by h(0)·max|a_b(t) − a_b(t − τ)| over τ ≤ T_j (second mean
  value theorem, h positive and non-increasing), so the base acceleration must not change
  by more than a over any window of T_j. When Ruckig's replan breaks that, the base
  coasts for T_j and then replans with half the acceleration, which provably holds it;
- impulse-shaper laws on a bang-bang base keep their acceleration steps no larger than
  a (a larger step at t_p is split by one tick of coasting);
- jerk-limited bases (shaper laws with ``max_jerk``, and the smooth laws) are replanned
  third order with Ruckig from (p, v, a); for the smooth laws the replan's jerk limit is
  the law's own largest per-tick jerk (never above ``max_jerk``), so the acceleration
  steps no more per tick than the law did. A shaped base planned above j_max (so that
  the shaped jerk peaks at j_max) is replanned only when the shaped result holds j_max
  (checked on the knots); otherwise the old move runs to its end and the new one follows
  ('after_end'): Σ A_i = 1 with A_i ≥ 0 keeps each shaped move within j_max.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from flexaxis_msgs_py.checks import require_int, require_positive, require_vector
from flexaxis_planner.bases.jerk_limited import ruckig_move, ruckig_stop_position
from flexaxis_planner.bases.plans import BASE_KINDS, SPACED_BANG_BANG, Followed, ReplanJob, base_states, max_window_variation
from flexaxis_planner.bases.timed_path import (PathPoints, TimedPath, alignment_delays, mean_delay_s, path_deviation,
                                               path_motion, path_refusal, sample_path)
from flexaxis_planner.envelope import Envelope
from flexaxis_planner.filters import Filter
from flexaxis_planner.joint_tuning import ModeSpec
from flexaxis_planner.law_table import law_row
from flexaxis_planner.laws import JointPlan, Motion, build_motion, mode_spec, path_filters, path_law_refusal, sample_grid
from flexaxis_planner.machine import Limits

__all__ = ["SetpointStreamer", "PlanInfo", "Preemption", "PlannedPreemption", "StartRequest", "PlannedStart",
           "PlanContext", "PathStart", "PathPreemption", "max_window_variation", "Followed"]


@dataclass(frozen=True)
class PlanInfo:
    """What ``set_goal`` planned.

    ``start_tick``: tick whose output is the move's t = 0 sample; ``end_tick``: tick that
    outputs the final (target, at rest) sample; ``duration_s``: T_f from the move origin;
    ``strategy``: 'fresh', 'replan', 'coast_replan', 'after_base' (old base finished, new
    base appended), 'after_end' (new move after the old one's end) or 'unchanged'.
    """

    law: str
    goal: np.ndarray
    start_tick: int
    end_tick: int
    duration_s: float
    preempted: bool
    strategy: str
    metadata: dict[str, Any] = field(default_factory=dict)


def compacted_history(old: Motion, t_p: float, dt: float) -> Motion:
    """``old`` with each base's knots before t_p − T_F − spacing − 2·dt folded (KnotProfile.compacted).

    From t_p on, the output reads the base back over the filter's length T_F at most and the
    checks read windows of the spacing at most: both see the same profile, so the successor
    is the same, while the knot count stays bounded whatever the preemption history.
    """
    if old.bases is None:
        return old
    filter_s = max(old.filter_durations_s())
    t_c = t_p - filter_s - old.spacing_s - 2.0 * dt
    if not COMPACT_HISTORY or t_c <= 0.0:
        return old
    return old.with_bases([b.compacted(t_c) for b in old.bases])


COMPACT_HISTORY = True
"""Fold a preempted move's base history (a test compares with it off)."""



def _rounded(values: np.ndarray) -> list[float]:
    return [round(float(x), 6) for x in values]


@dataclass(frozen=True)
class PlanContext:
    """What every plan of a streamer needs and that never changes after it is made: the law, its limits per
    joint, modes and options, the tick period and the envelope (None: unchecked). Pure: any thread may use it."""

    law: str
    limits: list[Limits]
    modes: ModeSpec
    options: dict[str, Any]
    dt: float
    envelope: Envelope | None

    def fresh(self, start: np.ndarray, goal: np.ndarray) -> Motion:
        """The law from rest at ``start`` to ``goal``, exactly as ``plan`` gives it."""
        return build_motion(self.law, start, goal, self.limits, self.modes, self.options, sample_period_s=self.dt)

    def sample(self, motion: Motion, first: int) -> tuple[int, np.ndarray]:
        """(last index, samples (ticks, 3, J) from index ``first`` to the final sample at rest)."""
        t = sample_grid(motion.duration_s, self.dt)
        last = t.size - 1
        ticks = t[first:last]
        samples = np.empty((last - first + 1, 3, motion.joints_count))
        if ticks.size:
            samples[:-1] = np.moveaxis(motion.derivatives(ticks, 3), 0, 1)
        samples[-1, 0] = motion.target
        samples[-1, 1:] = 0.0
        return last, samples

    def outside(self, samples: np.ndarray, before: np.ndarray) -> str | None:
        """How ``samples`` (after the setpoint ``before``) leave the envelope, or None (always None without one)."""
        return None if self.envelope is None else self.envelope.violation(samples, self.dt, before)


@dataclass(frozen=True)
class PlannedPreemption:
    """A successor motion sampled from tick ``at_tick`` on, ready for :meth:`SetpointStreamer.install`.

    ``serial`` names the streamer's move it preempts (plans may travel to another process and back).
    """

    serial: int
    goal: np.ndarray
    at_tick: int
    motion: Motion
    strategy: str
    first: int
    last_index: int
    samples: np.ndarray


@dataclass(frozen=True)
class Preemption:
    """Preempting the move ``old`` (origin tick ``origin``, samples ``old_samples`` from index ``old_first``) at
    tick ``at_tick``: a frozen snapshot, no reference to the streamer; :meth:`plan` is pure (any thread)."""

    context: PlanContext
    serial: int
    old: Motion
    old_samples: np.ndarray
    old_first: int
    origin: int
    goal: np.ndarray
    at_tick: int

    def plan(self) -> PlannedPreemption:
        """Replan the base from its state at the preemption tick and sample the successor (see module docs).

        The successor must keep every setpoint inside the envelope (the stroke and the limits); one that
        would leave it is replaced by the old move to its end, then a fresh move ('after_end': the old
        move stops inside, then the new one goes). When that leaves it too, ValueError: the goal is
        refused and the old move runs on.
        """
        c, k_p = self.context, self.at_tick - self.origin
        t_p = k_p * c.dt
        old = compacted_history(self.old, t_p, c.dt)
        job = ReplanJob(self.goal, t_p, self.old_samples, c.dt, c.fresh)
        base = BASE_KINDS[old.base_kind]
        motion, strategy = base.replan(old, job)
        before = self.old_samples[k_p - 1 - self.old_first]
        last, samples = c.sample(motion, k_p)
        reason = c.outside(samples, before)
        if reason is not None and strategy != "after_end":
            motion, strategy = base.after_end(old, job), "after_end"
            last, samples = c.sample(motion, k_p)
            reason = c.outside(samples, before)
        if reason is not None:
            raise ValueError(f"preempting the move to {_rounded(self.goal)} m would leave the envelope ({reason}); "
                             "the move in progress runs on")
        return PlannedPreemption(self.serial, self.goal, self.at_tick, motion, strategy, k_p, last, samples)


@dataclass(frozen=True)
class PlannedStart:
    """A move from rest at ``hold``, sampled from its first tick, ready for :meth:`SetpointStreamer.start`
    (``samples`` None for a null move: the goal is the hold, or within the negligible distance of it)."""

    serial: int
    hold: np.ndarray
    goal: np.ndarray
    motion: Motion
    last_index: int
    samples: np.ndarray | None


@dataclass(frozen=True)
class StartRequest:
    """Planning a move from rest at ``hold`` to ``goal``: a frozen snapshot; :meth:`plan` is pure (any thread)."""

    context: PlanContext
    serial: int
    hold: np.ndarray
    goal: np.ndarray

    def plan(self) -> PlannedStart:
        """The law from the hold to the goal, exactly as ``plan`` gives it, sampled on the tick grid."""
        c = self.context
        motion = c.fresh(self.hold.copy(), self.goal)
        if motion.duration_s == 0.0:
            return PlannedStart(self.serial, self.hold, self.goal, motion, -1, None)
        last, samples = c.sample(motion, 0)
        reason = c.outside(samples, np.stack([self.hold, np.zeros_like(self.hold), np.zeros_like(self.hold)]))
        if reason is not None:
            raise ValueError(f"the {c.law} move to {_rounded(self.goal)} m would leave the envelope ({reason})")
        return PlannedStart(self.serial, self.hold, self.goal, motion, last, samples)


def point_base_kind(law: str, limits: list[Limits]) -> str:
    """The base kind a point move of ``law`` has (what replans a timed path's base for a point goal)."""
    kind = law_row(law).base.kind
    if kind == "bangbang" and all(lim.max_jerk is not None for lim in limits):
        return "jerk_limited"
    return kind


def _path_values(path: TimedPath, filters: list[Filter], samples: np.ndarray, dt: float,
                 max_deviation_m: float, shifts: list[float]) -> dict[str, Any]:
    """The path's deviation (``path_deviation``, from the path's time 0 on), refused beyond ``max_deviation_m``."""
    deviation = path_deviation(path, samples, filters, dt, shifts)
    if max_deviation_m > 0.0 and deviation.joint_space_m > max_deviation_m:
        raise ValueError(f"the timed path's shaping deviates from it by {deviation.joint_space_m:.6g} m, beyond "
                         f"max_path_deviation {max_deviation_m:g} m (0 = no limit)")
    return {"points": int(path.points.times.size), "interpolation": path.interpolation,
            "deviation_m": [float(x) for x in deviation.per_joint_m],
            "deviation_joint_space_m": deviation.joint_space_m,
            "points_passed_m": [float(x) for x in deviation.points_passed_m],
            "added_s": deviation.added_s,
            "mean_delay_s": [mean_delay_s(f) + tau for f, tau in zip(filters, shifts)]}


def _plan_path(c: PlanContext, path: TimedPath, filters: list[Filter], meta: dict[str, Any], first: int,
               before: np.ndarray, max_deviation_m: float, old: Motion | None = None) -> tuple[Motion, int, np.ndarray]:
    """The path's motion sampled from tick index ``first`` (its time 0), every check of the module docs made;
    each joint's base delayed to the longest mean delay of the filters (``alignment_delays``)."""
    shifts = alignment_delays(filters)
    if c.envelope is not None:
        reason = path_refusal(path, sample_path(path, c.dt), c.envelope, c.dt)
        if reason is not None:
            raise ValueError(f"timed path refused: {reason}")
    point_base = point_base_kind(c.law, c.limits)
    spacings = [f.duration_s if point_base == SPACED_BANG_BANG.kind else 0.0 for f in filters]
    motion = path_motion(c.law, path, filters, c.limits, meta, point_base, spacings, old=old, t_p=first * c.dt,
                         shifts=shifts)
    last, samples = c.sample(motion, first)
    motion.metadata["timed_path"] = _path_values(path, filters, samples, c.dt, max_deviation_m, shifts)
    reason = c.outside(samples, before)
    if reason is not None:
        raise ValueError(f"the shaped timed path would leave the envelope ({reason})")
    return motion, last, samples


@dataclass(frozen=True)
class PathStart:
    """A timed path from rest at ``hold``: a frozen snapshot; :meth:`plan` is pure (any thread)."""

    context: PlanContext
    serial: int
    hold: np.ndarray
    points: PathPoints
    max_deviation_m: float = 0.0

    def plan(self) -> PlannedStart:
        """The path from the hold through each joint's filter, sampled on the tick grid (module docs)."""
        c, zeros = self.context, np.zeros_like(self.hold)
        start = np.stack([self.hold, zeros, zeros])
        path = self.points.path(start)
        filters, meta = path_filters(c.law, self.hold, path.points.positions[-1], c.modes, c.options)
        motion, last, samples = _plan_path(c, path, filters, meta, 0, start, self.max_deviation_m)
        return PlannedStart(self.serial, self.hold, motion.target.copy(), motion, last, samples)


@dataclass(frozen=True)
class PathPreemption:
    """A timed path replacing the move ``old`` at tick ``at_tick`` (fields as :class:`Preemption`'s); its base
    starts from the old base's state there and each joint keeps the old move's filter. :meth:`plan` is pure."""

    context: PlanContext
    serial: int
    old: Motion
    old_samples: np.ndarray
    old_first: int
    origin: int
    points: PathPoints
    at_tick: int
    max_deviation_m: float = 0.0

    @property
    def goal(self) -> np.ndarray:
        return self.points.end

    def plan(self) -> PlannedPreemption:
        """The old base to the preemption tick, then the path from its state there (module docs); ValueError
        refuses it and the move in progress runs on."""
        c, k_p = self.context, self.at_tick - self.origin
        t_p = k_p * c.dt
        old = compacted_history(self.old, t_p, c.dt)
        filters = [old.filter_of(j) for j in range(old.joints_count)]
        if old.bases is None or any(f is None for f in filters):
            raise ValueError("a timed path replaces only a shaped move of knots (shaper, jerk or damped_jerk law)")
        law_refusal = path_law_refusal(c.law)
        if law_refusal is not None:
            raise ValueError(law_refusal)
        shifts = alignment_delays(filters)  # type: ignore[arg-type]
        # each joint from its base's p, v, a where its path begins (t_p, later by its alignment delay)
        states = np.array([base_states(old, t_p + tau)[j] for j, tau in enumerate(shifts)])
        path = self.points.path(states.T, at_rest=False)
        before = self.old_samples[k_p - 1 - self.old_first]
        meta = {k: old.metadata[k] for k in ("modes", "joint_modes", "options") if k in old.metadata}
        motion, last, samples = _plan_path(c, path, filters, meta, k_p, before, self.max_deviation_m,  # type: ignore[arg-type]
                                           old=old)
        return PlannedPreemption(self.serial, motion.target.copy(), self.at_tick, motion, "path", k_p, last, samples)


class SetpointStreamer:
    """Streams a law at servo rate; ``set_goal`` preempts mid-move without jumps (see module docs).

    ``start`` is the initial position(s) (scalar or 1-D array) or, as an int, the number of
    joints starting at 0. Outputs are always arrays of shape (J,). With an ``envelope`` (the stroke and
    the limits) every plan is checked before it is used: a move from rest that would leave it is
    refused, a preemption falls back on 'after_end' or is refused (:meth:`Preemption.plan`).
    """

    def __init__(self, law: str, start: Any, limits: Limits, mode: ModeSpec = None,
                 dt: float = 1e-3, *, envelope: Envelope | None = None, **options: Any) -> None:
        self.law = law_row(law).name
        self.dt = require_positive("dt", dt)
        if isinstance(start, (int, np.integer)) and not isinstance(start, bool):
            count = require_int("joints_count", start, minimum=1)
            position = np.zeros(count)
        else:
            position = np.array(require_vector("start", start))
        if not isinstance(limits, Limits):
            raise ValueError(f"limits must be a Limits, got {type(limits).__name__}")
        self.limits = limits
        self._per_joint = limits.per_joint(position.size)
        self.modes = mode_spec(mode)
        self.options = dict(options)
        if envelope is not None and len(envelope.joints) != position.size:
            raise ValueError(f"envelope describes {len(envelope.joints)} joints, the streamer {position.size}")
        self.envelope = envelope
        self._context = PlanContext(self.law, self._per_joint, self.modes, dict(self.options), self.dt, envelope)
        # validate the law/mode/options once, with a zero-length move
        build_motion(self.law, position, position, self._per_joint, self.modes, self.options)
        self._hold = position.copy()
        self._goal = position.copy()
        self._tick = 0
        self._motion: Motion | None = None
        self._origin = 0
        self._first = 0
        self._samples: np.ndarray | None = None  # (ticks, 3, J): p, v, a
        self._last_index = -1
        self._serial = 0  # counts installed motions: a planned preemption names the one it replaces
        self._zeros = np.zeros(position.size)

    # -- public state ---------------------------------------------------------------------
    @property
    def joints_count(self) -> int:
        return int(self._hold.size)

    @property
    def tick(self) -> int:
        """Number of ``step`` calls so far (the index of the next tick)."""
        return self._tick

    @property
    def is_moving(self) -> bool:
        return self._motion is not None

    @property
    def motion(self) -> Motion | None:
        """The move being streamed (its time 0 is the move's origin tick), None when idle."""
        return self._motion

    @property
    def goal(self) -> np.ndarray:
        return self._goal.copy()

    @property
    def duration_s(self) -> float:
        """T_f of the current move from its origin (0 when idle)."""
        return self._motion.duration_s if self._motion is not None else 0.0

    @property
    def end_tick(self) -> int:
        """Tick that outputs the final sample of the current move (the last tick when idle)."""
        return self._origin + self._last_index if self._motion is not None else self._tick - 1

    # -- ticking --------------------------------------------------------------------------
    def step(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(position, velocity, acceleration) for the next tick."""
        if self._motion is None or self._samples is None:
            self._tick += 1
            return self._hold.copy(), self._zeros.copy(), self._zeros.copy()
        k = self._tick - self._origin
        p, v, a = self._samples[k - self._first].copy()
        self._tick += 1
        if k >= self._last_index:
            self._hold = p.copy()
            self._motion = None
            self._samples = None
        return p, v, a

    # -- goals ----------------------------------------------------------------------------
    def set_goal(self, target: Any) -> PlanInfo:
        """Plan to ``target`` from the current state; mid-move this preempts."""
        goal = np.array(require_vector("target", target, length=self.joints_count))
        if self._motion is None:
            return self._fresh(goal)
        if np.array_equal(goal, self._goal):
            return self._info(False, "unchanged")
        return self._preempt(goal)

    def _fresh(self, goal: np.ndarray) -> PlanInfo:
        return self.start(StartRequest(self._context, self._serial, self._hold.copy(), goal).plan())

    def start_request(self, target: Any) -> StartRequest | None:
        """A move from rest to ``target`` to plan off the tick path; None while a move runs (preempt it)."""
        goal = np.array(require_vector("target", target, length=self.joints_count))
        if self._motion is not None:
            return None
        return StartRequest(self._context, self._serial, self._hold.copy(), goal)

    def start(self, planned: PlannedStart) -> PlanInfo:
        """Begin a planned move from rest at the next tick; only while still at rest where it was planned."""
        if planned.serial != self._serial or self._motion is not None or not np.array_equal(planned.hold, self._hold):
            raise ValueError("the move was planned from another state of the streamer (moving, or holding elsewhere)")
        self._goal = planned.goal.copy()
        if planned.samples is None:
            self._hold = planned.goal.copy()
            return PlanInfo(self.law, planned.goal.copy(), self._tick, self._tick - 1, 0.0, False, "fresh",
                            dict(planned.motion.metadata))
        self._origin = self._tick
        self._set_motion(planned.motion, 0, planned.last_index, planned.samples)
        return self._info(False, "fresh")

    def _set_motion(self, motion: Motion, first: int, last: int, samples: np.ndarray) -> None:
        self._serial += 1
        self._motion = motion
        self._first = first
        self._last_index = last
        self._samples = samples

    def _info(self, preempted: bool, strategy: str) -> PlanInfo:
        assert self._motion is not None
        return PlanInfo(self.law, self._goal.copy(), self._origin, self._origin + self._last_index,
                        self._motion.duration_s, preempted, strategy, dict(self._motion.metadata))

    # -- preemption -----------------------------------------------------------------------
    def _preempt(self, goal: np.ndarray) -> PlanInfo:
        if self._tick == self._origin:  # nothing of the old move was output yet: plan afresh
            self._motion = None
            return self._fresh(goal)
        request = self.preemption(goal, self._tick)
        assert request is not None
        return self.install(request.plan())

    def preemption(self, target: Any, at_tick: int) -> Preemption | None:
        """A preemption of the current move at tick ``at_tick`` (≥ the next tick) to plan off the tick path.

        None when there is nothing to preempt there: idle, the goal unchanged, nothing of the
        move output by then, or the move over before ``at_tick`` (plan it with ``set_goal``).
        """
        goal = np.array(require_vector("target", target, length=self.joints_count))
        if at_tick < self._tick:
            raise ValueError(f"at_tick must be >= the next tick {self._tick}, got {at_tick}")
        old, samples = self._motion, self._samples
        if old is None or samples is None or np.array_equal(goal, self._goal):
            return None
        if not self._origin < at_tick <= self._origin + self._last_index:
            return None
        return Preemption(self._context, self._serial, old, samples, self._first, self._origin, goal, at_tick)

    # -- timed paths --------------------------------------------------------------------------
    def path_start(self, points: PathPoints, max_deviation_m: float = 0.0) -> PathStart | None:
        """A timed path from rest to plan off the tick path; None while a move runs (``path_preemption``)."""
        if self._motion is not None:
            return None
        return PathStart(self._context, self._serial, self._hold.copy(), points, max_deviation_m)

    def path_preemption(self, points: PathPoints, at_tick: int, max_deviation_m: float = 0.0) -> PathPreemption | None:
        """A timed path replacing the current move at tick ``at_tick``; None when idle, nothing of the move is
        output by then, or the move is over before ``at_tick`` (use ``set_path``)."""
        if at_tick < self._tick:
            raise ValueError(f"at_tick must be >= the next tick {self._tick}, got {at_tick}")
        old, samples = self._motion, self._samples
        if old is None or samples is None or not self._origin < at_tick <= self._origin + self._last_index:
            return None
        return PathPreemption(self._context, self._serial, old, samples, self._first, self._origin, points, at_tick,
                              max_deviation_m)

    def set_path(self, points: PathPoints, max_deviation_m: float = 0.0) -> PlanInfo:
        """Plan and begin a timed path now: from rest, or replacing the move in progress at the next tick."""
        if self._motion is not None and self._tick == self._origin:  # nothing of the old move was output yet:
            planned = PathStart(self._context, self._serial, self._hold.copy(), points, max_deviation_m).plan()
            self._motion = None  # dropped only once the path is planned (a refused one leaves it running)
            return self.start(planned)
        request = self.path_start(points, max_deviation_m)
        if request is not None:
            return self.start(request.plan())
        preemption = self.path_preemption(points, self._tick, max_deviation_m)
        assert preemption is not None
        return self.install(preemption.plan())

    # -- halting --------------------------------------------------------------------------
    def halt(self, state: np.ndarray) -> None:
        """Withdraw the setpoint just stepped and stop from ``state`` (3, J), the setpoint sent before it.

        The stop is Ruckig's time-optimal braking to rest within v_max, a_max (and j_max where set),
        from the tick of ``state``; the goal becomes where it comes to rest. Used by the last check
        before a setpoint is sent (:class:`~flexaxis_planner.safe_stream.SafeStream`), never by a plan.
        """
        state = np.asarray(state, dtype=float)
        limits = self._per_joint
        second = any(lim.max_jerk is None for lim in limits)
        velocity = state[1].copy()
        acceleration = np.zeros_like(velocity) if second else state[2].copy()
        for j, lim in enumerate(limits):
            acceleration[j] = np.clip(acceleration[j], -lim.max_acceleration, lim.max_acceleration)
        stop = ruckig_stop_position(state[0], velocity, acceleration, limits, second_order=second)
        move = ruckig_move(state[0], velocity, acceleration, stop, limits, second_order=second)
        motion = Motion(self.law, state[0].copy(), stop, move.duration_s, limits, [JointPlan(p) for p in move.profiles],
                        base_kind="jerk_limited", base_duration_s=move.duration_s,
                        acceleration_caps=[lim.max_acceleration for lim in limits], metadata={"halt": True})
        self._tick -= 1
        if sample_grid(move.duration_s, self.dt).size <= 1:  # at rest already (within a tick): hold there
            self._serial += 1
            self._motion, self._samples = None, None
            self._hold = state[0].copy() if self.envelope is None else self.envelope.clipped(state[0])
            self._goal = self._hold.copy()
            return
        self._origin = self._tick - 1
        self._goal = stop.copy()
        last, samples = self._context.sample(motion, 1)
        if self.envelope is not None:  # a stop that would overrun an end of the stroke ends there
            samples[:, 0] = self.envelope.clipped(samples[:, 0])
            motion = replace(motion, target=samples[-1, 0].copy())
            self._goal = samples[-1, 0].copy()
        self._set_motion(motion, 1, last, samples)

    def install(self, planned: PlannedPreemption) -> PlanInfo:
        """Switch to a planned preemption; only at its tick and while its move still runs."""
        if planned.serial != self._serial or self._motion is None or planned.at_tick != self._tick:
            raise ValueError(f"the preemption was planned for tick {planned.at_tick} of another move state; "
                             f"the streamer is at tick {self._tick}")
        self._goal = planned.goal
        self._set_motion(planned.motion, planned.first, planned.last_index, planned.samples)
        return self._info(True, planned.strategy)
