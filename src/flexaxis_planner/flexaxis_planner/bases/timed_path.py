"""A path someone else timed, as a base (DESIGN.md, "Timed paths and command streams"). Pure numpy.

A timed ``JointTrajectory`` (two or more points, ``time_from_start`` strictly increasing) is interpolated
the way joint_trajectory_controller does (:func:`~flexaxis_planner.outputs.jtc.segment_coefficients`:
quintic when the points carry p, v and a, cubic with p and v, linear with p alone) from the state held
when it arrived (time 0, at rest); after its last point it holds it. That interpolation is a piecewise
polynomial, so each joint's base is a :class:`~flexaxis_planner.bases.knots.KnotProfile` (at every point
the jumps of its derivatives 0…5) and its law's filter shapes it exactly, as every other base
(``Filter.prepare``): p_j(t) = (h_j * b_j)(t).

- :func:`timed_path` checks the points (one reason, naming the field or point) and :func:`path_refusal`
  the sampled interpolation against the stroke and the limits (naming the first point at fault);
- :func:`path_bases` gives the bases, :func:`shape_path` samples the shaped path (p, v, a) at the servo
  period until every filter has ended;
- :func:`path_deviation` is what shaping costs: with t_c the filter's mean delay (∫τ h(τ)dτ = T − H₂(T)),
  the largest |y_j(t) − x_j(t − t_c,j)| per joint, and in joint space the largest ‖y(t) − x(t − c)‖ for one
  delay c shared by every joint (the smallest over the joints' t_c: joints shaped to different modes are
  delayed differently, which bends the path in space; Klipper's "smoothing" compares the same two: the shaped
  toolpath and the given one, the shaper centred), the distance by which each
  point is passed (joint space, to the polyline of the shaped samples while the filter sweeps over it:
  from one filter length before the point's time to two after) and the time the filter adds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from flexaxis_msgs_py.path_bounds import MAX_PATH_DURATION_S, MAX_PATH_POINTS
from flexaxis_planner.bases.knots import KnotProfile
from flexaxis_planner.bases.plans import _splice
from flexaxis_planner.envelope import Envelope
from flexaxis_planner.filters.filter import Filter
from flexaxis_planner.machine import Limits
from flexaxis_planner.motion import JointPlan, Motion
from flexaxis_planner.outputs.jtc import TrajectoryPoints, segment_coefficients

__all__ = ["PathDeviation", "PathPoints", "TimedPath", "alignment_delays", "mean_delay_s", "path_bases", "path_deviation",
           "path_motion", "shifted",
           "path_refusal", "sample_path", "shape_path", "timed_path", "MAX_POINTS", "MAX_DURATION_S"]

MAX_POINTS = MAX_PATH_POINTS
"""Points a timed path may carry (the contract's bound): more is refused before any work."""
MAX_DURATION_S = MAX_PATH_DURATION_S
"""The longest timed path, s (its samples are held in memory at the servo rate)."""
START_TOLERANCE_M = 1e-9
"""A first point at time 0 must be where the axis is to within this, m (else JTC would jump)."""
_PASS_CHUNK = 128
"""Points per chunk of the passing distances."""


@dataclass(frozen=True)
class TimedPath:
    """The given points, the interpolation their fields ask for, and the state (p, v, a) held at time 0."""

    points: TrajectoryPoints
    interpolation: str
    start: np.ndarray  # (3, J)

    @property
    def duration_s(self) -> float:
        return float(self.points.times[-1])

    @property
    def joints_count(self) -> int:
        return int(self.points.positions.shape[1])

    def at(self, t: np.ndarray) -> np.ndarray:
        """(len(t), 3, J): p, v, a at times ``t`` (s from the path's start); before time 0, the start state."""
        return _states(self.bases, np.asarray(t, dtype=float).reshape(-1))

    @cached_property
    def bases(self) -> list[KnotProfile]:
        return path_bases(self)


def _states(profiles: Sequence[object], t: np.ndarray) -> np.ndarray:
    """(len(t), 3, J): p, v, a of each joint's profile (a base, or a base through its filter) at ``t``."""
    return np.stack([np.stack([b.derivative(t, r) for b in profiles], axis=1) for r in range(3)], axis=1)


def _matrix(field: str, values: object, rows: int, joints: int) -> np.ndarray:
    array = np.asarray(values, dtype=float)
    if array.shape != (rows, joints):
        raise ValueError(f"{field} must have {rows} point(s) of {joints} joint(s), got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        bad = int(np.argwhere(~np.isfinite(array))[0][0])
        raise ValueError(f"{field} of point {bad} must be finite")
    return array


def timed_path(times_s: Sequence[float], positions: object, velocities: object | None = None,
               accelerations: object | None = None, *, start: object, at_rest: bool = True) -> TimedPath:
    """The checked path: ValueError naming the rule broken (times, the fields' shapes, finite values, the start).

    ``start``: (3, J) p, v, a held when the path arrived (at rest unless ``at_rest`` is False: a path that
    replaces a move mid-way starts from the base's state, as JTC starts from the state it commands).
    Accelerations without velocities are refused (JTC would ignore them)."""
    times = np.asarray(times_s, dtype=float).reshape(-1)
    if times.size < 2 or times.size > MAX_POINTS:
        raise ValueError(f"a timed path has 2 to {MAX_POINTS} points, got {times.size}")
    if not np.all(np.isfinite(times)) or times[0] < 0.0:
        raise ValueError("time_from_start must be finite and >= 0 s at every point")
    step = np.diff(times)
    if np.any(step <= 0.0):
        bad = int(np.argmax(step <= 0.0)) + 1
        raise ValueError(f"time_from_start must increase strictly: point {bad} at {times[bad]:g} s "
                         f"follows {times[bad - 1]:g} s")
    if times[-1] > MAX_DURATION_S:
        raise ValueError(f"time_from_start of the last point must be at most {MAX_DURATION_S:g} s, got {times[-1]:g} s")
    state = np.asarray(start, dtype=float)
    joints = state.shape[-1] if state.ndim == 2 else 0
    if state.shape != (3, joints) or joints < 1 or not np.all(np.isfinite(state)):
        raise ValueError(f"start must be a finite (3, joints) state, got shape {state.shape}")
    p = _matrix("positions", positions, times.size, joints)
    if accelerations is not None and velocities is None:
        raise ValueError("accelerations without velocities: give both, or velocities alone, or positions alone")
    v = np.zeros_like(p) if velocities is None else _matrix("velocities", velocities, times.size, joints)
    a = np.zeros_like(p) if accelerations is None else _matrix("accelerations", accelerations, times.size, joints)
    kind = "linear" if velocities is None else "cubic" if accelerations is None else "quintic"
    if times[0] == 0.0 and np.max(np.abs(p[0] - state[0])) > START_TOLERANCE_M:
        raise ValueError(f"the first point is at 0 s but {np.max(np.abs(p[0] - state[0])):.3g} m from where the axis "
                         "is: give it a time_from_start > 0 s")
    if np.any(v[-1] != 0.0) or np.any(a[-1] != 0.0):
        raise ValueError("the last point must be at rest (velocities and accelerations 0): JTC holds it")
    if at_rest and np.any(state[1:] != 0.0):
        raise ValueError("a timed path starts from rest (the state held has v = a = 0)")
    return TimedPath(TrajectoryPoints(times, p, v, a), kind, state.copy())


@dataclass(frozen=True)
class PathPoints:
    """A timed path's points in the streamer's joint order: ``times_s`` (n,), ``positions`` (n, J), and
    ``velocities`` / ``accelerations`` (n, J) or None; checked by :meth:`path` from a start state."""

    times_s: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray | None = None
    accelerations: np.ndarray | None = None

    @property
    def end(self) -> np.ndarray:
        """The last point, where the path comes to rest."""
        return np.asarray(self.positions[-1], dtype=float).copy()

    def path(self, start: np.ndarray, *, at_rest: bool = True) -> TimedPath:
        return timed_path(self.times_s, self.positions, self.velocities, self.accelerations, start=start,
                          at_rest=at_rest)


def path_bases(path: TimedPath) -> list[KnotProfile]:
    """Each joint's interpolation as knots: at t = 0 and at every point, the jumps of derivatives 0…5 from
    the polynomial on its left (the start state, then each segment) to the one on its right (each segment,
    then the held last point)."""
    points = path.points
    times = np.concatenate(([0.0], points.times)) if points.times[0] > 0.0 else points.times
    rows = [np.concatenate(([path.start[k]], getattr(points, name)))[-times.size:]
            for k, name in enumerate(("positions", "velocities", "accelerations"))]
    if path.interpolation != "quintic":
        rows[2] = np.zeros_like(rows[2])
    if path.interpolation == "linear":
        rows[1] = np.zeros_like(rows[1])
    span = np.diff(times)
    c = segment_coefficients(tuple(r[:-1] for r in rows), tuple(r[1:] for r in rows), span, path.interpolation)
    degree = len(c) - 1
    # right derivatives d^r = r!·c_r at each segment's start, left ones from the segment's end τ = span
    right = np.stack([math.factorial(r) * c[r] for r in range(degree + 1)])  # (r, segments, J)
    left = np.stack([sum(math.factorial(k) / math.factorial(k - r) * c[k] * span[:, None] ** (k - r)
                         for k in range(r, degree + 1)) for r in range(degree + 1)])
    # the jumps at every time: at times[0] the first segment's right derivatives from the start state, at each
    # later time from the segment on its left (or the start's) to the one on its right (or the last point held)
    held = np.zeros((degree + 1, 1, path.joints_count))
    held[0, 0] = rows[0][-1]
    first = right[:, :1].copy()
    first[0, 0] -= path.start[0]
    jumps = np.concatenate([first, np.concatenate([right[:, 1:], held], axis=1) - left], axis=1)  # (r, times, J)
    knot_times = np.repeat(times, degree + 1)
    knot_orders = np.tile(np.arange(degree + 1), times.size)
    bases = []
    for j in range(path.joints_count):
        c_j = jumps[:, :, j].T.reshape(-1)  # time-major, orders ascending: the order ``build`` sorts them in
        keep = c_j != 0.0
        bases.append(KnotProfile(float(path.start[0, j]), knot_times[keep], knot_orders[keep], c_j[keep]))
    return bases


def sample_path(path: TimedPath, dt: float) -> np.ndarray:
    """(n, 3, J): the interpolated path at t_k = k·dt, k = 0 … ⌈T/dt⌉ (the last sample holds the last point)."""
    count = int(math.ceil(path.duration_s / dt - 1e-9)) + 1
    return path.at(np.arange(count) * dt)


def _point_of(path: TimedPath, t: float) -> int:
    """The point that ends the segment holding time ``t`` (a segment [t_i, t_i+1), as JTC samples it)."""
    return int(min(np.searchsorted(path.points.times, t, side="right"), path.points.times.size - 1))


def path_refusal(path: TimedPath, samples: np.ndarray, envelope: Envelope, dt: float) -> str | None:
    """Why the interpolated path leaves the stroke or the limits (the first point at fault), or None.

    The samples' fields are checked, and their continuity (|Δp| ≤ v_max·dt, |Δv| ≤ a_max·dt): a linear path's
    corners jump in velocity, from the start state too)."""
    if envelope.violation(samples, dt, before=path.start) is None:
        return None
    low, high = 0, samples.shape[0] - 1
    while low < high:  # the shortest prefix samples[:k + 1] that leaves the envelope
        mid = (low + high) // 2
        if envelope.violation(samples[:mid + 1], dt, before=path.start) is None:
            low = mid + 1
        else:
            high = mid
    text = envelope.violation(samples[:low + 1], dt, before=path.start)
    point = _point_of(path, low * dt)
    hint = " (positions alone: JTC's linear interpolation jumps in velocity at every point)" \
        if path.interpolation == "linear" and "velocity" in str(text) else ""
    return f"point {point} at {path.points.times[point]:g} s: {text}{hint}"


def shape_path(path: TimedPath, filters: Sequence[Filter | None], dt: float,
               shifts: Sequence[float] | None = None) -> np.ndarray:
    """(n, 3, J): p, v, a of each joint's base (``shifts[j]`` later: :func:`alignment_delays`) through its filter
    (None: unshaped), at t_k = k·dt until the path's end plus the longest shift and filter."""
    if len(filters) != path.joints_count:
        raise ValueError(f"filters must give one filter per joint ({path.joints_count}), got {len(filters)}")
    taus = list(shifts or [0.0] * len(filters))
    end = path.duration_s + max(tau + (0.0 if f is None else f.duration_s) for f, tau in zip(filters, taus))
    t = np.arange(int(math.ceil(end / dt - 1e-9)) + 1) * dt
    bases = [shifted(b, tau) for b, tau in zip(path.bases, taus)]
    return _states([b if f is None else f.prepare(b) for b, f in zip(bases, filters)], t)


def mean_delay_s(filt: Filter | None) -> float:
    """t_c = ∫ τ h(τ) dτ: after the filter's end its ramp response is H₂(t) = t − t_c."""
    if filt is None:
        return 0.0
    end = filt.duration_s
    return float(end - filt.ramp_response(2, np.array([end]))[0])


def alignment_delays(filters: Sequence[Filter | None]) -> list[float]:
    """τ_j = max_k t_c,k − t_c,j: how much later joint j's base runs so that every joint lags the path by the same
    mean delay (joints shaped to different modes would otherwise be delayed differently, bending the path in
    space by about the difference times the velocity). 0 for the joint(s) of the longest delay, and for all
    when every joint has the same filter."""
    delays = [mean_delay_s(f) for f in filters]
    longest = max(delays)
    return [longest - d for d in delays]


def shifted(base: KnotProfile, delay: float) -> KnotProfile:
    """b(t − delay), holding b(0) before (the base itself when ``delay`` is 0)."""
    return base if delay == 0.0 else KnotProfile(base.initial, base.times + delay, base.orders, base.coefficients)


@dataclass(frozen=True)
class PathDeviation:
    """What shaping costs a path (module docstring): metres and seconds."""

    per_joint_m: np.ndarray
    joint_space_m: float
    points_passed_m: np.ndarray
    added_s: float


def path_deviation(path: TimedPath, shaped: np.ndarray, filters: Sequence[Filter | None], dt: float,
                   shifts: Sequence[float] | None = None) -> PathDeviation:
    """Deviation of the shaped samples ``shaped`` (from :func:`shape_path`) from ``path`` (module docstring).

    Per joint, against the path delayed by that joint's own mean delay. In joint space, against the whole path
    delayed by one delay (the geometry of the path: joints with different filters are delayed differently, and
    the shaped path then leaves the given one by about the difference times the velocity, across the path); the
    smallest over the joints' mean delays. Any common delay bounds how closely a point is passed: the shaped
    path at t_i + c is within that deviation of point i. ``shifts``: each joint's base delay
    (:func:`alignment_delays`), added to its filter's."""
    t = np.arange(shaped.shape[0]) * dt
    taus = list(shifts or [0.0] * len(filters))
    delays = [mean_delay_s(f) + tau for f, tau in zip(filters, taus)]

    def error(delay: Sequence[float]) -> np.ndarray:
        return shaped[:, 0, :] - np.stack([b.derivative(t - d, 0) for b, d in zip(path.bases, delay)], axis=1)

    per_joint = np.max(np.abs(error(delays)), axis=0)
    joint_space = min(float(np.max(np.linalg.norm(error([c] * len(delays)), axis=1))) for c in sorted(set(delays)))
    added = max((f.duration_s + tau for f, tau in zip(filters, taus) if f is not None), default=0.0)
    # each point is passed while the filter sweeps over it: the samples from one filter length before its time
    # to two after (the shaped path passes it about the mean delay later), not the whole path (n points x N samples)
    reach = int(math.ceil(added / dt)) + 1
    marks = np.rint(path.points.times / dt).astype(int)
    passed = _passing_distances(path.points.positions, shaped[:, 0, :], marks, reach)
    return PathDeviation(per_joint, joint_space, passed, added)


def _passing_distances(points: np.ndarray, line: np.ndarray, marks: np.ndarray, reach: int) -> np.ndarray:
    """Joint-space distance from each of ``points`` (n, J) to the polyline through the rows of ``line`` (N, J),
    over its segments from ``reach`` before the point's sample index ``marks[i]`` to ``2·reach`` after; the
    points in chunks of ``_PASS_CHUNK`` (their (chunk, window) arrays stay in cache), each joint's arrays apart."""
    if len(line) < 2:
        return np.linalg.norm(points - line[0], axis=1)
    window = np.arange(-reach, 2 * reach + 1)
    steps = np.diff(line, axis=0)  # (N − 1, J): each segment once, gathered per window
    length2 = np.einsum("sj,sj->s", steps, steps)
    length2 = np.where(length2 > 0.0, length2, 1.0)
    heads, joints = line[:-1], range(line.shape[1])
    nearest = np.empty(len(points))
    for c in range(0, len(points), _PASS_CHUNK):
        starts = np.clip(marks[c:c + _PASS_CHUNK, None] + window[None, :], 0, len(line) - 2)  # (chunk, W)
        rel = [points[c:c + _PASS_CHUNK, j, None] - heads[:, j].take(starts) for j in joints]
        step = [steps[:, j].take(starts) for j in joints]
        s = sum(r * d for r, d in zip(rel, step)) / length2.take(starts)
        np.clip(s, 0.0, 1.0, out=s)
        nearest[c:c + _PASS_CHUNK] = np.min(sum((r - s * d) ** 2 for r, d in zip(rel, step)), axis=1)
    return np.sqrt(nearest)


def path_motion(law: str, path: TimedPath, filters: Sequence[Filter], limits: list[Limits], meta: dict[str, object],
                point_base: str, spacings: Sequence[float], *, old: Motion | None = None, t_p: float = 0.0,
                shifts: Sequence[float] | None = None) -> Motion:
    """The path as a move of the streamer: each joint's base through its filter, T_f = t_p + max_j (T + τ_j + F_j).

    From rest (``old`` None) the bases are the path's, joint j's ``shifts[j]`` = τ_j later
    (:func:`alignment_delays`); replacing ``old`` at ``t_p`` (s from its origin, on the tick grid), each is the
    old base before t_p + τ_j and the path (its time 0 there, from the old base's state there: the path's start
    state of that joint) after, every derivative switched there (``_splice``), so the shaped output carries on
    from the old move's without a jump. ``point_base`` is the base kind a point goal mid-path replans it as."""
    taus = list(shifts or [0.0] * len(filters))
    if old is None:
        bases, start = [shifted(b, tau) for b, tau in zip(path.bases, taus)], path.start[0].copy()
    else:
        assert old.bases is not None
        bases = [_splice(b, t_p + tau, n, max_order=5) for b, n, tau in zip(old.bases, path.bases, taus)]
        start = old.start
    end = t_p + path.duration_s + max(taus)
    total = max(t_p + path.duration_s + tau + f.duration_s for f, tau in zip(filters, taus))
    synchronised = all(f is filters[0] for f in filters)
    longest = max(filters, key=lambda f: f.duration_s)
    metadata = {**meta, "base": "timed_path", "point_base": point_base, "base_duration_s": end,
                "filter": longest.name, "filter_duration_s": longest.duration_s,
                "promises": ("velocity", "acceleration")}
    return Motion(law, np.asarray(start, dtype=float), path.points.positions[-1].copy(), total, limits,
                  [JointPlan(b, f, s) for b, f, s in zip(bases, filters, spacings)], base_kind="timed_path",
                  base_duration_s=end, acceleration_caps=[float(lim.max_acceleration) for lim in limits],
                  metadata=metadata, synchronised=synchronised)
