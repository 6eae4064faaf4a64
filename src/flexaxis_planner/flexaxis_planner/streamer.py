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
captures what the plan needs (cheap, between ticks), :meth:`Preemption.plan` computes
the successor and samples it (about a millisecond; pure, so another thread may run
it while ticks go on), and ``install(planned)`` at tick ``at_tick`` only swaps arrays.
``set_goal`` mid-move is exactly ``install(preemption(target, tick).plan())``.

A move from rest can be planned off the tick path the same way: ``start_request(target)``
captures the hold and the goal, :meth:`StartRequest.plan` plans and samples the law (pure),
and ``start(planned)`` begins it at whatever tick it is called (at rest the move does not
depend on its first tick). ``set_goal`` at rest is exactly ``start(start_request(target).plan())``.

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

from flexaxis_msgs_py.checks import require_choice, require_int, require_positive, require_vector
from flexaxis_planner.bases.jerk_limited import ruckig_move, ruckig_move_finishing, ruckig_stop_position
from flexaxis_planner.bases.knots import KnotProfile
from flexaxis_planner.envelope import Envelope
from flexaxis_planner.joint_tuning import ModeSpec
from flexaxis_planner.laws import LAW_NAMES, Motion, base_end_s, build_motion, mode_spec, sample_grid
from flexaxis_planner.machine import Limits

__all__ = ["SetpointStreamer", "PlanInfo", "Preemption", "PlannedPreemption", "StartRequest", "PlannedStart",
           "max_window_variation"]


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


def max_window_variation(profile: KnotProfile, width_s: float, since_s: float = -np.inf) -> float:
    """max |a(t) − a(t − τ)| over t ≥ ``since_s`` and 0 ≤ τ ≤ W for a piecewise-constant acceleration (order-2 knots).

    A window (t − W, t] holds the steps s_i..s_j exactly when s_j − s_i < W; it ends at or after
    ``since_s`` only if s_i > since_s − W.
    """
    sel = profile.orders == 2
    times, jumps = profile.times[sel], profile.coefficients[sel]
    worst = 0.0
    for i in range(times.size):
        if times[i] <= since_s - width_s:
            continue
        total = 0.0
        for j in range(i, times.size):
            if times[j] - times[i] >= width_s * (1.0 - 1e-12):
                break
            total += jumps[j]
            worst = max(worst, abs(total))
    return worst


def _splice(old: KnotProfile, t_p: float, new: KnotProfile, max_order: int = 3) -> KnotProfile:
    """old before t_p, then new(t − t_p): transition knots make every derivative ≤ max_order switch at t_p."""
    kept = old.truncated(t_p)
    knots = kept.knots()
    after = new.values_at(0.0, max_order + 1)
    before = kept.values_at(t_p, max_order + 1, left=True)
    knots += [(t_p, r, after[r] - before[r]) for r in range(max_order + 1)]
    later = new.times > 0.0
    knots += [(t_p + t, int(m), float(c)) for t, m, c in zip(new.times[later], new.orders[later],
                                                             new.coefficients[later])]
    return KnotProfile.build(old.initial, knots)


def _within_jerk(motion: Motion, limits: list[Limits], since_s: float = -np.inf) -> bool:
    """Every joint's filtered jerk from ``since_s`` on (piecewise constant: its values on the knots) within j_max."""
    assert motion.filter is not None and motion.bases is not None
    for j, (base, lim) in enumerate(zip(motion.bases, limits)):
        shaped = motion.filter_of(j).shape_knots(base)  # type: ignore[union-attr]
        if shaped is None or lim.max_jerk is None:
            return False
        times = shaped.times[shaped.times >= since_s]
        times = np.append(times, since_s) if np.isfinite(since_s) else times
        if times.size and np.max(np.abs(shaped.derivative(times, 3))) > lim.max_jerk * (1 + 1e-9):
            return False
    return True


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
    return replace(old, bases=[b.compacted(t_c) for b in old.bases])


COMPACT_HISTORY = True
"""Fold a preempted move's base history (a test compares with it off)."""


def _rounded(values: np.ndarray) -> list[float]:
    return [round(float(x), 6) for x in values]


@dataclass(frozen=True)
class Followed:
    """One joint's unfiltered move ``first`` (time 0 at the move's origin), then ``second`` from ``at_s`` on.

    The two meet at rest at ``at_s`` (``first`` has ended there, ``second`` starts at rest there).
    """

    first: Any
    second: Any
    at_s: float

    @classmethod
    def of(cls, first: Any, second: Any, at_s: float, since_s: float) -> Followed:
        """``first`` then ``second``; a ``first`` that is itself Followed and past its switch at ``since_s``
        is replaced by its second part shifted (nothing before ``since_s`` is read again), so chains stay short."""
        while isinstance(first, Followed) and first.at_s <= since_s:
            first = _Shifted(first.second, first.at_s)
        return cls(first, second, at_s)

    def derivative(self, t: np.ndarray, order: int) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        early = np.asarray(self.first.derivative(t, order), dtype=float)
        late = np.asarray(self.second.derivative(t - self.at_s, order), dtype=float)
        return np.where(t < self.at_s, early, late)

    def derivatives(self, t: np.ndarray, count: int = 4) -> np.ndarray:
        return np.stack([self.derivative(t, r) for r in range(count)])


@dataclass(frozen=True)
class _Shifted:
    """``move`` delayed by ``delay_s`` (read only from ``delay_s`` on)."""

    move: Any
    delay_s: float

    def derivative(self, t: np.ndarray, order: int) -> np.ndarray:
        return self.move.derivative(np.asarray(t, dtype=float) - self.delay_s, order)


def _coast(position: float, velocity: float, duration_s: float, then: KnotProfile) -> KnotProfile:
    """Constant velocity for ``duration_s``, then ``then`` (whose t = 0 is the end of the coast)."""
    coast = KnotProfile.build(position, [(0.0, 1, velocity)])
    return _splice(coast, duration_s, then)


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
    """What preempting the move ``old`` (origin tick ``origin``) at tick ``at_tick`` needs; :meth:`plan` is pure."""

    streamer: SetpointStreamer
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
        s, old, k_p = self.streamer, self.old, self.at_tick - self.origin
        t_p = k_p * s.dt
        old = compacted_history(old, t_p, s.dt)
        if old.smooth is not None or old.base_kind in ("jerk_limited", "optimal_jerk_limited"):
            motion, strategy = s._replan_jerk_limited(old, self.goal, t_p, self.old_samples)
        elif t_p >= old.base_duration_s:
            motion, strategy = s._after_base(old, self.goal, t_p)
        else:
            motion, strategy = s._replan_bangbang(old, self.goal, t_p)
        before = self.old_samples[k_p - 1 - self.old_first]
        last, samples = s._sample(motion, k_p)
        reason = s._outside(samples, before)
        if reason is not None and strategy != "after_end":
            motion, strategy = s._after_end(old, self.goal, t_p), "after_end"
            last, samples = s._sample(motion, k_p)
            reason = s._outside(samples, before)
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
    """What planning a move from rest needs; :meth:`plan` is pure (another thread may run it)."""

    streamer: SetpointStreamer
    serial: int
    hold: np.ndarray
    goal: np.ndarray

    def plan(self) -> PlannedStart:
        """The law from the hold to the goal, exactly as ``plan`` gives it, sampled on the tick grid."""
        s = self.streamer
        motion = build_motion(s.law, self.hold.copy(), self.goal, s._per_joint, s.modes, s.options, sample_period_s=s.dt)
        if motion.duration_s == 0.0:
            return PlannedStart(self.serial, self.hold, self.goal, motion, -1, None)
        last, samples = s._sample(motion, 0)
        reason = s._outside(samples, np.stack([self.hold, np.zeros_like(self.hold), np.zeros_like(self.hold)]))
        if reason is not None:
            raise ValueError(f"the {s.law} move to {_rounded(self.goal)} m would leave the envelope ({reason})")
        return PlannedStart(self.serial, self.hold, self.goal, motion, last, samples)


class SetpointStreamer:
    """Streams a law at servo rate; ``set_goal`` preempts mid-move without jumps (see module docs).

    ``start`` is the initial position(s) (scalar or 1-D array) or, as an int, the number of
    joints starting at 0. Outputs are always arrays of shape (J,). With an ``envelope`` (the stroke and
    the limits) every plan is checked before it is used: a move from rest that would leave it is
    refused, a preemption falls back on 'after_end' or is refused (:meth:`Preemption.plan`).
    """

    def __init__(self, law: str, start: Any, limits: Limits, mode: ModeSpec = None,
                 dt: float = 1e-3, *, envelope: Envelope | None = None, **options: Any) -> None:
        self.law = require_choice("law", law, LAW_NAMES)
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
        return self.start(StartRequest(self, self._serial, self._hold.copy(), goal).plan())

    def start_request(self, target: Any) -> StartRequest | None:
        """A move from rest to ``target`` to plan off the tick path; None while a move runs (preempt it)."""
        goal = np.array(require_vector("target", target, length=self.joints_count))
        if self._motion is not None:
            return None
        return StartRequest(self, self._serial, self._hold.copy(), goal)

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

    def _sample(self, motion: Motion, first: int) -> tuple[int, np.ndarray]:
        """(last index, samples (ticks, 3, J) from index ``first`` to the final sample at rest)."""
        t = sample_grid(motion.duration_s, self.dt)
        last = t.size - 1
        ticks = t[first:last]
        samples = np.empty((last - first + 1, 3, self.joints_count))
        if ticks.size:
            samples[:-1] = np.moveaxis(motion.derivatives(ticks, 3), 0, 1)
        samples[-1, 0] = motion.target
        samples[-1, 1:] = 0.0
        return last, samples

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
        return Preemption(self, self._serial, old, samples, self._first, self._origin, goal, at_tick)

    def _outside(self, samples: np.ndarray, before: np.ndarray) -> str | None:
        """How ``samples`` (after the setpoint ``before``) leave the envelope, or None (always None without one)."""
        return None if self.envelope is None else self.envelope.violation(samples, self.dt, before)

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
        motion = Motion(self.law, state[0].copy(), stop, move.duration_s, limits, bases=move.profiles,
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
        last, samples = self._sample(motion, 1)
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

    def _base_states(self, old: Motion, t_p: float) -> np.ndarray:
        """(J, 3) base p, v, a(t_p−)."""
        if old.smooth is not None:
            return np.array([[float(m.derivative(np.array([t_p]), r)[0]) for r in range(3)] for m in old.smooth])
        return np.array([b.values_at(t_p, 2) + [b.values_at(t_p, 3, left=True)[2]] for b in old.bases])

    def _successor(self, old: Motion, goal: np.ndarray, bases: list[KnotProfile], end_s: float,
                   base_kind: str, extra: dict[str, Any], limits: list[Limits] | None = None) -> Motion:
        """The successor of ``old`` with new ``bases`` (the longest ending at ``end_s``) through the same filters.

        With a filter per joint, T_f = max_j (end of base_j + F_j): each base was planned to end at
        T_f − F_j, so that the joints finish together.
        """
        meta = dict(old.metadata)
        meta.update(extra, base_duration_s=end_s, base=base_kind)
        if old.joint_filters is None:
            total = end_s + (old.filter.duration_s if old.filter is not None else 0.0)
        else:
            ends = [base_end_s(b) for b in bases]
            total = max([end_s + min(old.filter_durations_s())]
                        + [e + f for e, f in zip(ends, old.filter_durations_s())])
            meta["base_durations_s"] = ends
        return Motion(old.law, old.start, goal, total, limits or old.limits, filter=old.filter,
                      bases=bases, base_kind=base_kind, base_duration_s=end_s,
                      acceleration_caps=old.acceleration_caps, spacing_s=old.spacing_s, metadata=meta,
                      joint_filters=old.joint_filters, joint_spacings_s=old.joint_spacings_s)

    def _replan_base(self, old: Motion, states: np.ndarray, start: np.ndarray, goal: np.ndarray,
                     limits: list[Limits], second_order: bool) -> tuple[list[KnotProfile], float]:
        """Ruckig's bases from the (J, 3) ``states`` (positions ``start``) to ``goal``, and the longest's duration.

        One filter for all: one time-synchronised call. A filter per joint: each joint alone
        (B_j), then stretched to the minimum duration max_k (B_k + F_k) − F_j: all finish together.
        """
        if old.joint_filters is None:
            rm = ruckig_move(start, states[:, 1], states[:, 2], goal, limits, second_order=second_order)
            return rm.profiles, rm.duration_s
        filters = old.filter_durations_s()
        zeros = [0.0] * len(filters)
        alone = ruckig_move_finishing(start, goal, limits, zeros, states[:, 1], states[:, 2], second_order=second_order)
        end = max(d + f for d, f in zip(alone.durations_s, filters))
        moves = ruckig_move_finishing(start, goal, limits, [end - f for f in filters], states[:, 1], states[:, 2],
                                      second_order=second_order)
        return moves.profiles, max(moves.durations_s)

    def _replan_jerk_limited(self, old: Motion, goal: np.ndarray, t_p: float,
                             old_samples: np.ndarray) -> tuple[Motion, str]:
        states = self._base_states(old, t_p)
        if old.smooth is not None:
            # the law's own largest per-tick jerk: the replan then steps the acceleration no more than the law
            own = float(np.max(np.abs(np.diff(old_samples[:, 2, :], axis=0)))) / self.dt
            jerk = own if own > 0 else max(lim.max_acceleration for lim in old.limits) / self.dt
            limits = [Limits(lim.max_velocity, lim.max_acceleration, jerk) for lim in old.limits]
        else:
            limits = old.limits
        # clip round-off beyond the limits so that Ruckig accepts the state
        for j, lim in enumerate(limits):
            states[j, 1] = np.clip(states[j, 1], -lim.max_velocity, lim.max_velocity)
            states[j, 2] = np.clip(states[j, 2], -lim.max_acceleration, lim.max_acceleration)
        profiles, duration = self._replan_base(old, states, states[:, 0], goal, limits, second_order=False)
        if old.smooth is not None:  # unfiltered: only the new profile from t_p on matters
            bases = [KnotProfile.concatenate(p.initial, [p.delayed(t_p)]) for p in profiles]
        else:
            bases = [_splice(b, t_p, p) for b, p in zip(old.bases, profiles)]
        motion = self._successor(old, goal, bases, t_p + duration, "jerk_limited",
                                 {"replan_max_jerk": [float(lim.max_jerk) for lim in limits]}, limits)
        if old.filter is not None and "base_max_jerk" in old.metadata and not _within_jerk(motion, limits, t_p):
            # the old base's jerk was raised above j_max (the shaped fresh move peaks at j_max);
            # its copies still in the filter may add to the replan's: start the new move only
            # once the old one is at rest, which holds j_max (module docs)
            return self._after_end(old, goal, t_p), "after_end"
        return motion, "replan"

    def _after_end(self, old: Motion, goal: np.ndarray, t_p: float = 0.0) -> Motion:
        """The old move to its end (the filter emptied), then a fresh move to ``goal``.

        A law without filter whose old move or fresh move is not a knot profile (the smooth laws) is
        followed piece by piece (:class:`Followed`; only its values from ``t_p`` on are kept).
        """
        t_s = old.duration_s
        fresh = build_motion(self.law, old.target.copy(), goal, old.limits, self.modes, self.options,
                             sample_period_s=self.dt)
        if old.bases is not None and fresh.bases is not None and old.smooth is None:
            bases = [KnotProfile.concatenate(b.initial, [b, n.delayed(t_s)]) for b, n in zip(old.bases, fresh.bases)]
            return self._successor(old, goal, bases, t_s + fresh.base_duration_s, old.base_kind,
                                   {"base_max_jerk": fresh.metadata.get("base_max_jerk")})
        olds = old.smooth if old.smooth is not None else old.bases
        news = fresh.smooth if fresh.smooth is not None else fresh.bases
        moves = [Followed.of(o, n, t_s, t_p) for o, n in zip(olds, news)]  # type: ignore[arg-type]
        total = t_s + fresh.duration_s
        meta = {**old.metadata, **fresh.metadata, "base_duration_s": total}
        return Motion(old.law, old.start, goal, total, old.limits, smooth=moves, base_kind="smooth",
                      base_duration_s=total, metadata=meta)

    def _after_base(self, old: Motion, goal: np.ndarray, t_p: float) -> tuple[Motion, str]:
        """The old base has finished: append a fresh base (after the spacing window for box laws)."""
        t_s = max(t_p, old.base_duration_s + old.spacing_s) if old.spacing_s > 0 else t_p
        fresh = build_motion(self.law, old.target.copy(), goal, old.limits, self.modes, self.options,
                             sample_period_s=self.dt)
        bases = [KnotProfile.concatenate(b.initial, [b, n.delayed(t_s)]) for b, n in zip(old.bases, fresh.bases)]
        return self._successor(old, goal, bases, t_s + fresh.base_duration_s, old.base_kind,
                               {"acceleration_used": fresh.metadata.get("acceleration_used")}), "after_base"

    def _replan_bangbang(self, old: Motion, goal: np.ndarray, t_p: float) -> tuple[Motion, str]:
        states = self._base_states(old, t_p)
        caps = old.acceleration_caps
        limits = [Limits(lim.max_velocity, cap) for lim, cap in zip(old.limits, caps)]
        for j, lim in enumerate(limits):
            states[j, 1] = np.clip(states[j, 1], -lim.max_velocity, lim.max_velocity)
        profiles, duration = self._replan_base(old, states, states[:, 0], goal, limits, second_order=True)
        bases = [_splice(b, t_p, p, max_order=2) for b, p in zip(old.bases, profiles)]
        if self._acceptable(old, bases, t_p):
            return self._successor(old, goal, bases, t_p + duration, old.base_kind, {}), "replan"
        # fallback: coast, then replan (half acceleration for box laws)
        box_law = old.spacing_s > 0
        coast_s = old.spacing_s if box_law else self.dt
        scale = 0.5 if box_law else 1.0
        start = states[:, 0] + states[:, 1] * coast_s
        limits = [Limits(lim.max_velocity, cap * scale) for lim, cap in zip(old.limits, caps)]
        profiles, duration = self._replan_base(old, states, start, goal, limits, second_order=True)
        bases = [_splice(b, t_p, _coast(st[0], st[1], coast_s, p), max_order=2)
                 for b, st, p in zip(old.bases, states, profiles)]
        return self._successor(old, goal, bases, t_p + coast_s + duration, old.base_kind, {}), "coast_replan"

    def _acceptable(self, old: Motion, bases: list[KnotProfile], t_p: float) -> bool:
        for j, (base, cap) in enumerate(zip(bases, old.acceleration_caps)):
            limit = cap * (1.0 + 1e-9)
            if old.spacing_of(j) > 0:
                if max_window_variation(base, old.spacing_of(j), t_p) > limit:
                    return False
            else:
                at = (base.times == t_p) & (base.orders == 2)
                if np.any(np.abs(base.coefficients[at]) > limit):
                    return False
        return True
