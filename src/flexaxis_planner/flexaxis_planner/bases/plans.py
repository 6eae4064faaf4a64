"""The base planners: each base kind plans a law's bases from rest (``plan``) and replans them mid-move
(``replan``), so that neither the laws nor the streamer switch on the kind.

Kinds (``BASE_KINDS``, by the name a ``Motion`` carries in ``base_kind``):

- ``bangbang``: the time-optimal bang-bang in acceleration; with a jerk limit on every joint, Ruckig's
  jerk-limited base instead (planned so that the *filtered* jerk peaks at j_max). Replanned second order
  (acceleration free, v_max and a_max kept) with Ruckig from the base's state at t_p, with one tick of
  coasting when that would step the acceleration by more than a; a base already finished gets a fresh
  base appended ('after_base');
- ``spaced_bangbang``: the jerk laws' bang-bang with T1, T2 ≥ T_j (the box width) and a ≤ j_max/h(0); its
  replan keeps the acceleration from changing by more than a over any window of T_j (else it coasts for
  T_j and replans with half the acceleration, which provably holds it);
- ``jerk_limited``: Ruckig's profile, replanned third order from (p, v, a); a base planned above j_max (so
  that the shaped jerk peaks at j_max) is replanned only when the shaped result holds j_max, else the old
  move runs to its end and the new one follows ('after_end');
- ``smooth``: the sine, square-sine and minimum-jerk laws, replanned like ``jerk_limited`` with the law's
  own largest per-tick jerk as the limit;
- ``optimal`` / ``optimal_jerk_limited``: the LP's zero-vibration bases (``bases.optimal``), replanned as
  the bang-bang (second order) or the jerk-limited base (third order).

The streamer's module docs give the guarantees across a preemption.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from flexaxis_msgs_py.checks import require_int, require_positive, require_tolerance
from flexaxis_planner.bases.bangbang import BangBang, size_bangbang, stretch_bangbang
from flexaxis_planner.bases.jerk_limited import ruckig_move, ruckig_move_finishing
from flexaxis_planner.bases.knots import KnotProfile
from flexaxis_planner.bases.optimal import BandLimit, plan_zero_vibration
from flexaxis_planner.bases.smooth import SmoothLaw, SmoothMove
from flexaxis_planner.filters import Cascade, Filter, ImpulseShaper
from flexaxis_planner.filters.shapers import DEFAULT_TOLERANCE, si_band
from flexaxis_planner.machine import Limits
from flexaxis_planner.motion import JointPlan, Motion, base_end_s

__all__ = ["PlanJob", "ReplanJob", "BaseKind", "BangBangBase", "SpacedBangBangBase", "JerkLimitedBase",
           "SmoothBase", "OptimalBase", "TimedPathBase", "BASE_KINDS", "TIMED_PATH", "BANG_BANG", "SPACED_BANG_BANG", "OPTIMAL", "OPTIMAL_BAND",
           "band_limits", "base_states",
           "Followed", "max_window_variation", "OPTIMAL_INTERVALS"]

OPTIMAL_INTERVALS = 60


@dataclass(frozen=True)
class PlanJob:
    """What planning a law's bases from rest needs (``laws.build_motion`` fills it in).

    ``filters``: each joint's filter (None unfiltered); ``shared``: one tuning for every joint (the bases
    are one time-synchronised move); ``modes``: the optimal laws' modes, shared or one list per joint;
    ``fallback(limits, reason)``: the fallback law's motion when a base cannot be planned.
    """

    law: str
    start: np.ndarray
    target: np.ndarray
    distances: np.ndarray
    limits: list[Limits]
    filters: list[Filter | None]
    shared: bool
    meta: dict[str, Any]
    options: dict[str, Any]
    modes: list[Any]
    sample_period_s: float | None
    fallback: Callable[[list[Limits], str], Motion] | None = None
    mode_options: list[list[dict[str, Any]]] | None = None
    """Each joint's options per mode (``JointTuning.mode_options``: the SI band of a mode table included)."""

    @property
    def jerk_limited(self) -> bool:
        return all(lim.max_jerk is not None for lim in self.limits)


@dataclass(frozen=True)
class ReplanJob:
    """What replanning a move needs: the goal, the preemption instant t_p from the move's origin, the
    samples of the old move (its own largest jerk per tick), the tick period and ``fresh(start, goal)``,
    the law planned from rest."""

    goal: np.ndarray
    t_p: float
    old_samples: np.ndarray
    dt: float
    fresh: Callable[[np.ndarray, np.ndarray], Motion]


class BaseKind:
    """A base planner: ``plan`` from rest, ``replan`` mid-move; ``after_end``, the fallback every kind shares."""

    kind = ""

    def plan(self, job: PlanJob) -> Motion:
        raise NotImplementedError

    def replan(self, old: Motion, job: ReplanJob) -> tuple[Motion, str]:
        raise NotImplementedError

    def after_end(self, old: Motion, job: ReplanJob) -> Motion:
        """The old move to its end (the filter emptied), then a fresh move to the goal.

        A law without filter whose old move or fresh move is not a knot profile (the smooth laws) is
        followed piece by piece (:class:`Followed`; only its values from t_p on are kept).
        """
        t_s = old.duration_s
        fresh = job.fresh(old.target.copy(), job.goal)
        if old.bases is not None and fresh.bases is not None:
            bases = [KnotProfile.concatenate(b.initial, [b, n.delayed(t_s)]) for b, n in zip(old.bases, fresh.bases)]
            return successor(old, job.goal, bases, t_s + fresh.base_duration_s, old.base_kind,
                             {"base_max_jerk": fresh.metadata.get("base_max_jerk")})
        olds = old.smooth if old.smooth is not None else old.bases
        news = fresh.smooth if fresh.smooth is not None else fresh.bases
        moves = [Followed.of(o, n, t_s, job.t_p) for o, n in zip(olds, news)]  # type: ignore[arg-type]
        total = t_s + fresh.duration_s
        meta = {**old.metadata, **fresh.metadata, "base_duration_s": total}
        return Motion(old.law, old.start, job.goal, total, old.limits, [JointPlan(m) for m in moves],
                      base_kind="smooth", base_duration_s=total, metadata=meta)


# -- planning from rest ------------------------------------------------------------------------------


def _filtered_motion(job: PlanJob, kind: str, bases: list[KnotProfile], base_duration: float, caps: list[float],
                     used: list[float], spacings: list[float], bangbangs: list[BangBang] | None,
                     promises_jerk: bool, extra: dict[str, Any]) -> Motion:
    """The motion of bases through the job's filters: T_f, the promises and the filter's metadata."""
    filters, meta = job.filters, job.meta
    meta.update(extra)
    filt = filters[0] if job.shared else max(filters, key=lambda f: f.duration_s)  # type: ignore[union-attr]
    durations = [f.duration_s if f is not None else 0.0 for f in filters]
    needs_headroom = bool(any(f is not None and f.needs_headroom for f in filters))
    promises: tuple[str, ...] = ("velocity", "acceleration")
    if needs_headroom:
        promises = ()
    elif promises_jerk:
        promises += ("jerk",)
    meta.update(base=kind, base_duration_s=base_duration,
                filter_duration_s=filt.duration_s if filt is not None else 0.0,
                needs_headroom=needs_headroom, promises=promises, acceleration_used=used,
                filter=filt.name if filt is not None else "none")
    if filt is not None:
        _filter_metadata(meta, kind == SPACED_BANG_BANG.kind, filters if not job.shared else [filt], used)
    joints = [JointPlan(b, f, s) for b, f, s in zip(bases, filters, spacings)]
    if job.shared:
        total = base_duration + (filt.duration_s if filt is not None else 0.0) if base_duration > 0 else 0.0
        return Motion(job.law, job.start, job.target, total, job.limits, joints, base_kind=kind,
                      base_duration_s=base_duration, acceleration_caps=caps, metadata=meta, bangbangs=bangbangs)
    ends = [base_end_s(b) for b in bases]
    total = max(e + d for e, d in zip(ends, durations)) if base_duration > 0 else 0.0
    meta.update(filter_durations_s=durations, base_durations_s=ends, filters=[f.name for f in filters])  # type: ignore[union-attr]
    return Motion(job.law, job.start, job.target, total, job.limits, joints, base_kind=kind,
                  base_duration_s=base_duration, acceleration_caps=caps, metadata=meta, bangbangs=bangbangs,
                  synchronised=False)


def _filter_metadata(meta: dict[str, Any], boxes: bool, filters: list[Filter], used: list[float]) -> None:
    """Shaper impulses, box widths and design jerk: one joint's values, or lists per joint."""
    per_joint = len(filters) > 1
    shapers = [f if isinstance(f, ImpulseShaper) else (
        f.shaper if isinstance(f, Cascade) and not f.boxes and f.damped is None else None) for f in filters]
    if all(s is not None for s in shapers):
        amplitudes = [s.amplitudes.tolist() for s in shapers]  # type: ignore[union-attr]
        times = [s.times.tolist() for s in shapers]  # type: ignore[union-attr]
        meta["shaper_amplitudes"] = amplitudes if per_joint else amplitudes[0]
        meta["shaper_times"] = times if per_joint else times[0]
    if boxes:
        widths = [[p.duration_s for p in (f.parts if isinstance(f, Cascade) else [f])] for f in filters]
        shown = [w[0] if len(w) == 1 else w for w in widths]
        meta["jerk_time_s"] = shown if per_joint else shown[0]
        if per_joint:
            meta["design_jerk"] = [a * f.kernel_peak for a, f in zip(used, filters)]
        else:
            meta["design_jerk"] = [a * filters[0].kernel_peak for a in used]


def _extra_filter_time(job: PlanJob) -> list[float]:
    """Each joint's filter beyond the shortest: the bases are sized so that base + filter ends together."""
    durations = [f.duration_s if f is not None else 0.0 for f in job.filters]
    shortest = min(durations)
    return [0.0] * len(durations) if job.shared else [d - shortest for d in durations]


def _bangbang_bases(distances: np.ndarray, limits: list[Limits], caps: list[float], spacings: list[float],
                    filter_durations: list[float]) -> tuple[list[BangBang], float]:
    """Each joint's bang-bang with T1, T2 ≥ its spacing, stretched so that base + filter ends at T_f.

    ``filter_durations``: each joint's F_j beyond the shortest filter. Returns the bases and
    max_j (minimum base_j + F_j), the longest base's duration.
    """
    minimal = [size_bangbang(d, lim.max_velocity, a, w) for d, lim, a, w in zip(distances, limits, caps, spacings)]
    end = max(b.duration_s + f for b, f in zip(minimal, filter_durations))
    sized = [b if b.duration_s + f == end else stretch_bangbang(d, lim.max_velocity, a, end - f, w)
             for d, lim, a, w, b, f in zip(distances, limits, caps, spacings, minimal, filter_durations)]
    return sized, end


def _shaped_peak_jerk(bases: list[KnotProfile], filt: Filter | None) -> np.ndarray:
    """max |jerk| of each joint's base through ``filt`` (piecewise constant: its values on the knots)."""
    shaped = [filt.shape_knots(b) if filt is not None else b for b in bases]
    return np.array([float(np.max(np.abs(p.derivative(p.times, 3)))) if p is not None and p.times.size else 0.0
                     for p in shaped])


def _raised_jerk_bases(start: np.ndarray, target: np.ndarray, limits: list[Limits], filt: Filter | None
                       ) -> tuple[list[KnotProfile], float, list[float]]:
    """Ruckig's time-optimal jerk-limited bases (one synchronised call), planned so that the *filtered*
    jerk peaks at j_max.

    A positive shaper averages the base's jerk pulses (Σ A_i = 1), so the shaped peak is
    below the base's; the base's jerk limit is raised by j_max/peak (a few fixed-point
    steps, keeping the largest that leaves the shaped peak ≤ j_max). Unfiltered or
    negative filters keep the base at j_max.
    """
    j_max = np.array([float(lim.max_jerk) for lim in limits])
    zeros = np.zeros_like(start)

    def bases_at(jerks: np.ndarray):
        lims = [Limits(lim.max_velocity, lim.max_acceleration, float(j)) for lim, j in zip(limits, jerks)]
        return ruckig_move(start, zeros, zeros, target, lims, second_order=False)

    best_jerk = j_max
    best = bases_at(j_max)
    if filt is None or not isinstance(filt, ImpulseShaper) or not filt.is_positive:
        return best.profiles, best.duration_s, best_jerk.tolist()
    jerk = j_max
    for _ in range(6):
        peak = _shaped_peak_jerk(bases_at(jerk).profiles if jerk is not best_jerk else best.profiles, filt)
        moving = peak > 0
        if not np.any(moving):
            break
        jerk = np.where(moving, jerk * j_max / np.where(moving, peak, 1.0), jerk)
        candidate = bases_at(jerk)
        if np.all(_shaped_peak_jerk(candidate.profiles, filt) <= j_max * (1 + 1e-9)):
            if candidate.duration_s <= best.duration_s:
                best, best_jerk = candidate, jerk
        else:
            jerk = np.sqrt(jerk * best_jerk)  # overshot: step back halfway (geometric)
    return best.profiles, best.duration_s, best_jerk.tolist()


def _jerk_limited_bases(job: PlanJob, extra: list[float]) -> tuple[list[KnotProfile], float, list[float]]:
    """The jerk-limited bases: one synchronised move (shared tuning), or each joint through its own filter.

    Per joint: each joint alone as one synchronised move (its base jerk raised while the shaped jerk holds
    j_max): B_j; T = max_j (B_j + extra_j); a joint ending earlier is replanned by Ruckig with the minimum
    duration T − extra_j at its raised jerk, or at j_max itself when the raised one breaks the shaped
    j_max. Returns the bases, the longest base duration and the base jerk limits.
    """
    start, target, limits, filters = job.start, job.target, job.limits, job.filters
    if job.shared:
        return _raised_jerk_bases(start, target, limits, filters[0])
    alone = [_raised_jerk_bases(start[j:j + 1], target[j:j + 1], [limits[j]], filters[j]) for j in range(start.size)]
    end = max(a[1] + e for a, e in zip(alone, extra))
    bases, jerks = [], []
    for j, ((profiles, duration, jerk), e) in enumerate(zip(alone, extra)):
        if duration + e >= end:
            bases.append(profiles[0])
            jerks.append(jerk[0])
            continue
        for candidate in (jerk[0], float(limits[j].max_jerk)):  # type: ignore[arg-type]
            lim = Limits(limits[j].max_velocity, limits[j].max_acceleration, candidate)
            move = ruckig_move_finishing(start[j:j + 1], target[j:j + 1], [lim], [end - e])
            peak = _shaped_peak_jerk(move.profiles, filters[j])[0]
            if peak <= float(limits[j].max_jerk) * (1 + 1e-9):  # type: ignore[arg-type]
                break
        bases.append(move.profiles[0])
        jerks.append(candidate)
    return bases, max(base_end_s(b) for b in bases), jerks


# -- replanning mid-move -----------------------------------------------------------------------------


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
    """old before t_p, then new(t − t_p): transition knots make every derivative switch at t_p (up to
    ``max_order``, or the highest order either profile has: a timed path's quintic segments)."""
    kept = old.truncated(t_p)
    knots = kept.knots()
    top = max(max_order, int(kept.orders.max(initial=0)), int(new.orders.max(initial=0)))
    after = new.values_at(0.0, top + 1)
    before = kept.values_at(t_p, top + 1, left=True)
    knots += [(t_p, r, after[r] - before[r]) for r in range(top + 1)]
    later = new.times > 0.0
    knots += [(t_p + t, int(m), float(c)) for t, m, c in zip(new.times[later], new.orders[later],
                                                             new.coefficients[later])]
    return KnotProfile.build(old.initial, knots)


def _coast(position: float, velocity: float, duration_s: float, then: KnotProfile) -> KnotProfile:
    """Constant velocity for ``duration_s``, then ``then`` (whose t = 0 is the end of the coast)."""
    coast = KnotProfile.build(position, [(0.0, 1, velocity)])
    return _splice(coast, duration_s, then)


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


def successor(old: Motion, goal: np.ndarray, bases: list[Any], end_s: float, base_kind: str,
              extra: dict[str, Any], limits: list[Limits] | None = None) -> Motion:
    """The successor of ``old`` with new ``bases`` (the longest ending at ``end_s``) through the same filters.

    With a filter per joint, T_f = max_j (end of base_j + F_j): each base was planned to end at
    T_f − F_j, so that the joints finish together.
    """
    meta = dict(old.metadata)
    meta.update(extra, base_duration_s=end_s, base=base_kind)
    if old.synchronised:
        total = end_s + (old.filter.duration_s if old.filter is not None else 0.0)
    else:
        ends = [base_end_s(b) for b in bases]
        total = max([end_s + min(old.filter_durations_s())]
                    + [e + f for e, f in zip(ends, old.filter_durations_s())])
        meta["base_durations_s"] = ends
    moved = old.with_bases(bases)
    return Motion(old.law, old.start, goal, total, limits or old.limits, moved.joints, base_kind=base_kind,
                  base_duration_s=end_s, acceleration_caps=old.acceleration_caps, metadata=meta,
                  synchronised=old.synchronised)


def base_states(old: Motion, t_p: float) -> np.ndarray:
    """(J, 3) base p, v, a(t_p−)."""
    if old.smooth is not None:
        return np.array([[float(m.derivative(np.array([t_p]), r)[0]) for r in range(3)] for m in old.smooth])
    return np.array([b.values_at(t_p, 2) + [b.values_at(t_p, 3, left=True)[2]] for b in old.bases])  # type: ignore[union-attr]


def _replan_bases(old: Motion, states: np.ndarray, start: np.ndarray, goal: np.ndarray,
                  limits: list[Limits], second_order: bool) -> tuple[list[KnotProfile], float]:
    """Ruckig's bases from the (J, 3) ``states`` (positions ``start``) to ``goal``, and the longest's duration.

    Synchronised: one time-synchronised call. A filter per joint: each joint alone (B_j), then
    stretched to the minimum duration max_k (B_k + F_k) − F_j: all finish together.
    """
    if old.synchronised:
        rm = ruckig_move(start, states[:, 1], states[:, 2], goal, limits, second_order=second_order)
        return rm.profiles, rm.duration_s
    filters = old.filter_durations_s()
    zeros = [0.0] * len(filters)
    alone = ruckig_move_finishing(start, goal, limits, zeros, states[:, 1], states[:, 2], second_order=second_order)
    end = max(d + f for d, f in zip(alone.durations_s, filters))
    moves = ruckig_move_finishing(start, goal, limits, [end - f for f in filters], states[:, 1], states[:, 2],
                                  second_order=second_order)
    return moves.profiles, max(moves.durations_s)


# -- the kinds ---------------------------------------------------------------------------------------


class BangBangBase(BaseKind):
    """The bang-bang in acceleration (Ruckig's jerk-limited base with a jerk limit on every joint)."""

    kind = "bangbang"

    def plan(self, job: PlanJob) -> Motion:
        if job.jerk_limited:
            return JERK_LIMITED.plan(job)
        return self._plan_bangbang(job, [float(lim.max_acceleration) for lim in job.limits], [0.0] * len(job.filters))

    def _plan_bangbang(self, job: PlanJob, caps: list[float], spacings: list[float]) -> Motion:
        bangbangs, base_duration = _bangbang_bases(job.distances, job.limits, caps, spacings, _extra_filter_time(job))
        bases = [bb.profile(float(s)) for bb, s in zip(bangbangs, job.start)]
        return _filtered_motion(job, self.kind, bases, base_duration, caps, [bb.acceleration for bb in bangbangs],
                                spacings, bangbangs, self.kind == SPACED_BANG_BANG.kind, {})

    def replan(self, old: Motion, job: ReplanJob) -> tuple[Motion, str]:
        if job.t_p >= old.base_duration_s:
            return self._after_base(old, job), "after_base"
        return self._replan_bangbang(old, job)

    def _after_base(self, old: Motion, job: ReplanJob) -> Motion:
        """The old base has finished: append a fresh base (after the spacing window for box laws)."""
        t_s = max(job.t_p, old.base_duration_s + old.spacing_s) if old.spacing_s > 0 else job.t_p
        fresh = job.fresh(old.target.copy(), job.goal)
        bases = [KnotProfile.concatenate(b.initial, [b, n.delayed(t_s)]) for b, n in zip(old.bases, fresh.bases)]  # type: ignore[union-attr, arg-type]
        return successor(old, job.goal, bases, t_s + fresh.base_duration_s, old.base_kind,
                         {"acceleration_used": fresh.metadata.get("acceleration_used")})

    def _replan_bangbang(self, old: Motion, job: ReplanJob) -> tuple[Motion, str]:
        t_p, goal = job.t_p, job.goal
        states = base_states(old, t_p)
        caps = old.acceleration_caps
        limits = [Limits(lim.max_velocity, cap) for lim, cap in zip(old.limits, caps)]
        for j, lim in enumerate(limits):
            states[j, 1] = np.clip(states[j, 1], -lim.max_velocity, lim.max_velocity)
        profiles, duration = _replan_bases(old, states, states[:, 0], goal, limits, second_order=True)
        bases = [_splice(b, t_p, p, max_order=2) for b, p in zip(old.bases, profiles)]  # type: ignore[arg-type]
        if _acceptable(old, bases, t_p):
            return successor(old, goal, bases, t_p + duration, old.base_kind, {}), "replan"
        # fallback: coast, then replan (half acceleration for box laws)
        box_law = old.spacing_s > 0
        coast_s = old.spacing_s if box_law else job.dt
        scale = 0.5 if box_law else 1.0
        start = states[:, 0] + states[:, 1] * coast_s
        limits = [Limits(lim.max_velocity, cap * scale) for lim, cap in zip(old.limits, caps)]
        profiles, duration = _replan_bases(old, states, start, goal, limits, second_order=True)
        bases = [_splice(b, t_p, _coast(st[0], st[1], coast_s, p), max_order=2)
                 for b, st, p in zip(old.bases, states, profiles)]  # type: ignore[arg-type]
        return successor(old, goal, bases, t_p + coast_s + duration, old.base_kind, {}), "coast_replan"


def _acceptable(old: Motion, bases: list[KnotProfile], t_p: float) -> bool:
    """No acceleration step at t_p above the cap (spaced bases: no change above it over a window of the spacing)."""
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


class SpacedBangBangBase(BangBangBase):
    """The jerk laws' bang-bang: T1, T2 ≥ T_j (the box width) and a ≤ j_max/h(0), so the box keeps j_max."""

    kind = "spaced_bangbang"

    def plan(self, job: PlanJob) -> Motion:
        spacings = [f.duration_s if f is not None else 0.0 for f in job.filters]
        caps = [min(float(lim.max_acceleration), float(lim.max_jerk) / f.kernel_peak)  # type: ignore[union-attr]
                if lim.max_jerk is not None else float(lim.max_acceleration) for lim, f in zip(job.limits, job.filters)]
        return self._plan_bangbang(job, caps, spacings)


class JerkLimitedBase(BaseKind):
    """Ruckig's time-optimal jerk-limited base, replanned third order from (p, v, a)."""

    kind = "jerk_limited"

    def plan(self, job: PlanJob) -> Motion:
        n = len(job.filters)
        extra: dict[str, Any] = {}
        if np.all(job.distances == 0):
            bases = [KnotProfile.build(float(s), []) for s in job.start]
            base_duration = 0.0
        else:
            bases, base_duration, base_jerk = _jerk_limited_bases(job, _extra_filter_time(job))
            extra["base_max_jerk"] = base_jerk
        caps = [float(lim.max_acceleration) for lim in job.limits]
        return _filtered_motion(job, self.kind, bases, base_duration, caps, caps, [0.0] * n, None, True, extra)

    def replan_limits(self, old: Motion, job: ReplanJob) -> list[Limits]:
        """The limits of the replan: the move's own."""
        return old.limits

    def spliced(self, old: Motion, profiles: list[KnotProfile], t_p: float) -> list[Any]:
        """The old bases before t_p, then the replanned profiles."""
        return [_splice(b, t_p, p) for b, p in zip(old.bases, profiles)]  # type: ignore[arg-type]

    def replan(self, old: Motion, job: ReplanJob) -> tuple[Motion, str]:
        t_p = job.t_p
        states = base_states(old, t_p)
        limits = self.replan_limits(old, job)
        # clip round-off beyond the limits so that Ruckig accepts the state
        for j, lim in enumerate(limits):
            states[j, 1] = np.clip(states[j, 1], -lim.max_velocity, lim.max_velocity)
            states[j, 2] = np.clip(states[j, 2], -lim.max_acceleration, lim.max_acceleration)
        profiles, duration = _replan_bases(old, states, states[:, 0], job.goal, limits, second_order=False)
        bases = self.spliced(old, profiles, t_p)
        motion = successor(old, job.goal, bases, t_p + duration, JERK_LIMITED.kind,
                           {"replan_max_jerk": [float(lim.max_jerk) for lim in limits]}, limits)  # type: ignore[arg-type]
        if old.filter is not None and "base_max_jerk" in old.metadata and not _within_jerk(motion, limits, t_p):
            # the old base's jerk was raised above j_max (the shaped fresh move peaks at j_max);
            # its copies still in the filter may add to the replan's: start the new move only
            # once the old one is at rest, which holds j_max (module docs)
            return self.after_end(old, job), "after_end"
        return motion, "replan"


class SmoothBase(JerkLimitedBase):
    """A smooth law (``shape``: sine, square-sine, minimum-jerk) of the shortest duration within the limits;
    replanned as the jerk-limited base with the law's own largest per-tick jerk as the limit."""

    kind = "smooth"

    def __init__(self, shape: SmoothLaw | None = None) -> None:
        self.shape = shape

    def plan(self, job: PlanJob) -> Motion:
        shape = self.shape
        assert shape is not None
        duration = max(shape.shortest_duration(d, lim.max_velocity, lim.max_acceleration, lim.max_jerk)
                       for d, lim in zip(job.distances, job.limits))
        moves = [SmoothMove(shape, float(s), float(d), duration) for s, d in zip(job.start, job.distances)]
        promises = ("velocity", "acceleration") + (("jerk",) if job.jerk_limited else ())
        job.meta.update(base=self.kind, base_duration_s=duration, filter_duration_s=0.0, needs_headroom=False,
                        promises=promises)
        return Motion(job.law, job.start, job.target, duration, job.limits, [JointPlan(m) for m in moves],
                      base_kind=self.kind, base_duration_s=duration, metadata=job.meta)

    def replan_limits(self, old: Motion, job: ReplanJob) -> list[Limits]:
        # the law's own largest per-tick jerk: the replan then steps the acceleration no more than the law
        own = float(np.max(np.abs(np.diff(job.old_samples[:, 2, :], axis=0)))) / job.dt
        jerk = own if own > 0 else max(lim.max_acceleration for lim in old.limits) / job.dt
        return [Limits(lim.max_velocity, lim.max_acceleration, jerk) for lim in old.limits]

    def spliced(self, old: Motion, profiles: list[KnotProfile], t_p: float) -> list[Any]:
        # unfiltered: only the new profile from t_p on matters
        return [KnotProfile.concatenate(p.initial, [p.delayed(t_p)]) for p in profiles]


def band_limits(job: PlanJob) -> list[BandLimit]:
    """Each joint's ``BandLimit``: ``tolerance`` and the band (``band_hz`` or ± ``band_fraction``, as for SI)
    around each of its modes, from its options per mode; each error names the option and its range."""
    joints = [list(job.modes)] * len(job.distances) if job.shared else job.modes
    out = []
    for j, modes in enumerate(joints):
        opts = job.mode_options[j] if job.mode_options is not None else [job.options] * len(modes)
        tolerances = {require_tolerance("tolerance", o.get("tolerance", DEFAULT_TOLERANCE)) for o in opts}
        bands = tuple((*si_band(m.frequency_hz, o.get("band_hz"), o.get("band_fraction")), float(m.damping_ratio))
                      for m, o in zip(modes, opts))
        out.append(BandLimit(bands, min(tolerances)))
    return out


class OptimalBase(BaseKind):
    """The minimum-duration bases of the LP (``bases.optimal``), unfiltered: zero residual at every mode (the
    held samples at the servo period corrected to zero residual too), or with ``band`` the residual
    (``band_residual``) within the tolerance over a band around every mode, checked on the held samples.
    No profile found (or planned over ``time_budget_s``): the law's fallback, with the reason in
    ``metadata["fallback"]``. Replanned as the bang-bang (second order) or, jerk-limited, as Ruckig's base
    (third order)."""

    kind = "optimal"

    def __init__(self, robust: bool = False, band: bool = False) -> None:
        self.robust = robust
        self.band = band

    def plan(self, job: PlanJob) -> Motion:
        modes, options, meta, law = job.modes, job.options, job.meta, job.law
        if not modes or any(isinstance(m, list) and not m for m in modes):
            raise ValueError(f"mode is required for law '{law}' (a Mode(frequency_hz, damping_ratio))")
        intervals = require_int("intervals", options.get("intervals", OPTIMAL_INTERVALS), minimum=8, maximum=2000)
        budget = options.get("time_budget_s")
        budget = None if budget is None else require_positive("time_budget_s", budget)
        jerk_limited = job.jerk_limited
        limits = job.limits
        if not jerk_limited:  # a jerk limit on some joints only is ignored, as by every other law
            limits = [Limits(lim.max_velocity, lim.max_acceleration) for lim in limits]
        pairs: list[Any] = [[(m.frequency_hz, m.damping_ratio) for m in jm] if isinstance(jm, list)
                            else (jm.frequency_hz, jm.damping_ratio) for jm in modes]
        bands = band_limits(job) if self.band else None
        move = plan_zero_vibration([float(d) for d in job.distances], limits, pairs, robust=self.robust,
                                   intervals=intervals, sample_period_s=job.sample_period_s, bands=bands)
        failure = move.failure
        if failure is None and budget is not None and move.planning_time_s > budget:
            failure = f"planning took {move.planning_time_s:.3g} s, over time_budget_s = {budget:g} s"
        if failure is not None:
            assert job.fallback is not None
            return job.fallback(limits, failure)
        bases = [p.profile(float(s)) if p is not None else KnotProfile.build(float(s), [])
                 for p, s in zip(move.profiles, job.start)]
        kind = OPTIMAL_JERK_LIMITED.kind if jerk_limited else self.kind
        promises = ("velocity", "acceleration") + (("jerk",) if jerk_limited else ())
        meta.update(base=kind, base_duration_s=move.duration_s, filter_duration_s=0.0, needs_headroom=False,
                    promises=promises, filter="none", lower_bound_s=move.lower_bound_s, intervals=intervals,
                    planning_time_s=move.planning_time_s, held_period_s=job.sample_period_s)
        if bands is not None:
            meta["bands"] = [{"bands_hz": [[lo, hi] for lo, hi, _ in b.bands], "tolerance": b.tolerance}
                             for b in bands]
        # a replan mid-move (second order, streamer) keeps to the acceleration this move uses
        used = [float(np.max(np.abs(b.derivatives(np.asarray(b.times), 3)[2]))) if b.times.size else 0.0
                for b in bases]
        caps = [u if u > 0 else float(lim.max_acceleration) for u, lim in zip(used, limits)]
        meta["acceleration_used"] = used
        return Motion(law, job.start, job.target, move.duration_s, limits, [JointPlan(b) for b in bases],
                      base_kind=kind, base_duration_s=move.duration_s, acceleration_caps=caps, metadata=meta)

    def replan(self, old: Motion, job: ReplanJob) -> tuple[Motion, str]:
        return BANG_BANG.replan(old, job)


class _OptimalJerkLimited(OptimalBase):
    """The optimal bases planned under a jerk limit: replanned as Ruckig's jerk-limited base."""

    kind = "optimal_jerk_limited"

    def replan(self, old: Motion, job: ReplanJob) -> tuple[Motion, str]:
        return JERK_LIMITED.replan(old, job)


class TimedPathBase(BaseKind):
    """A timed path's base (``bases.timed_path``: planned from its points, not from a goal). A point goal
    mid-path replans it as the law's point moves are (``metadata["point_base"]``: the bang-bang, the spaced
    bang-bang or the jerk-limited base, from the path base's state), and the successor is that kind's."""

    kind = "timed_path"

    def plan(self, job: PlanJob) -> Motion:
        raise ValueError("a timed path is planned from its points (bases.timed_path), not from a goal")

    def replan(self, old: Motion, job: ReplanJob) -> tuple[Motion, str]:
        return self._as_point_move(*BASE_KINDS[old.metadata["point_base"]].replan(old, job), old)

    def after_end(self, old: Motion, job: ReplanJob) -> Motion:
        return self._as_point_move(super().after_end(old, job), "after_end", old)[0]

    @staticmethod
    def _as_point_move(motion: Motion, strategy: str, old: Motion) -> tuple[Motion, str]:
        motion.base_kind = old.metadata["point_base"]
        motion.metadata = {k: v for k, v in motion.metadata.items() if k not in ("timed_path", "point_base")}
        motion.metadata["base"] = motion.base_kind
        return motion, strategy


BANG_BANG = BangBangBase()
SPACED_BANG_BANG = SpacedBangBangBase()
JERK_LIMITED = JerkLimitedBase()
SMOOTH = SmoothBase()
OPTIMAL = OptimalBase()
OPTIMAL_JERK_LIMITED = _OptimalJerkLimited()
OPTIMAL_BAND = OptimalBase(band=True)
TIMED_PATH = TimedPathBase()
BASE_KINDS: dict[str, BaseKind] = {k.kind: k for k in (BANG_BANG, SPACED_BANG_BANG, JERK_LIMITED, SMOOTH, OPTIMAL,
                                                       OPTIMAL_JERK_LIMITED, TIMED_PATH)}
"""Every base kind by the name a ``Motion`` carries: what replans it."""
