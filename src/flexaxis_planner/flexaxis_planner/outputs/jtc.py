"""A move as JointTrajectory points, and joint_trajectory_controller's interpolation between them.

ros2_control's ``joint_trajectory_controller`` (JTC) samples the trajectory it was sent at its own
update rate and interpolates each segment [t_i, t_{i+1}] between two points:

- positions, velocities and accelerations given: the quintic that matches p, v and a at both ends;
- positions and velocities: the cubic Hermite segment (p and v at both ends);
- positions only: the straight line (velocity the slope, acceleration 0).

Before the first point it interpolates the same way from the state it held when the trajectory
arrived; after the last point it holds the last point. With T = t_{i+1} − t_i, τ = t − t_i and
Δ = p_1 − p_0, the quintic is p(τ) = Σ c_k τ^k with

    c_0 = p_0,  c_1 = v_0,  c_2 = a_0/2,
    c_3 = (20Δ − (8v_1 + 12v_0)T − (3a_0 − a_1)T²) / (2T³),
    c_4 = (−30Δ + (14v_1 + 16v_0)T + (3a_0 − 2a_1)T²) / (2T⁴),
    c_5 = (12Δ − 6(v_1 + v_0)T + (a_1 − a_0)T²) / (2T⁵).

Pure numpy: no rclpy, so the table of what the interpolation costs each law is computed offline.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flexaxis_msgs_py.checks import require_choice, require_positive
from flexaxis_planner.laws import Motion

__all__ = ["INTERPOLATIONS", "TrajectoryPoints", "jtc_interpolate", "segment_coefficients", "trajectory_points"]

INTERPOLATIONS = ("quintic", "cubic", "linear")


@dataclass(frozen=True)
class TrajectoryPoints:
    """Points of one JointTrajectory: ``times`` (time_from_start, s, increasing) and (P, J) arrays."""

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray

    def __post_init__(self) -> None:
        if self.times.ndim != 1 or self.times.size < 1 or np.any(np.diff(self.times) <= 0.0):
            raise ValueError("times must be a non-empty, strictly increasing vector")
        for name in ("positions", "velocities", "accelerations"):
            values = getattr(self, name)
            if values.shape[0] != self.times.size or values.ndim != 2:
                raise ValueError(f"{name} must be ({self.times.size}, joints), got {values.shape}")
            if not np.all(np.isfinite(values)):
                raise ValueError(f"{name} must be finite")


def trajectory_points(motion: Motion, rate_hz: float, from_s: float = 0.0) -> TrajectoryPoints:
    """The move from ``from_s`` on, sampled at ``rate_hz``: t_k = k/rate_hz for from_s + t_k < T_f, then T_f.

    Times are from ``from_s`` (the remainder a preempting goal sends starts at its own 0). Values are the
    law's exact p, v, a at those times, so JTC's quintic meets the law at every point.
    """
    rate = require_positive("trajectory_rate_hz", rate_hz)
    duration = motion.duration_s - from_s
    if not duration > 0.0:
        raise ValueError(f"from_s must be before T_f = {motion.duration_s:g} s, got {from_s:g}")
    count = max(1, math.ceil(duration * rate - 1e-9))
    times = np.append(np.arange(count) / rate, duration)
    p, v, a, _ = motion.at_time(times + from_s)
    shape = (times.size, -1)
    return TrajectoryPoints(times, np.reshape(p, shape), np.reshape(v, shape), np.reshape(a, shape))


def segment_coefficients(start: tuple[np.ndarray, np.ndarray, np.ndarray], end: tuple[np.ndarray, np.ndarray, np.ndarray],
                         span: np.ndarray, kind: str) -> list[np.ndarray]:
    """c_k of p(τ) = Σ c_k τ^k on JTC segments of length ``span`` (n,) from start to end (p, v, a), each (n, J):
    two for ``linear``, four for ``cubic``, six for ``quintic`` (module docstring)."""
    (p0, v0, a0), (p1, v1, a1) = start, end
    span = span[:, None]
    delta = p1 - p0
    if kind == "linear":
        return [p0, delta / span]
    if kind == "cubic":
        return [p0, v0, (3.0 * delta - (2.0 * v0 + v1) * span) / span**2, (-2.0 * delta + (v0 + v1) * span) / span**3]
    return [p0, v0, 0.5 * a0,
            (20.0 * delta - (8.0 * v1 + 12.0 * v0) * span - (3.0 * a0 - a1) * span**2) / (2.0 * span**3),
            (-30.0 * delta + (14.0 * v1 + 16.0 * v0) * span + (3.0 * a0 - 2.0 * a1) * span**2) / (2.0 * span**4),
            (12.0 * delta - 6.0 * (v1 + v0) * span + (a1 - a0) * span**2) / (2.0 * span**5)]


def _segment(start: tuple[np.ndarray, np.ndarray, np.ndarray], end: tuple[np.ndarray, np.ndarray, np.ndarray],
             span: np.ndarray, tau: np.ndarray, kind: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """p, v, a of one kind of JTC segment at local times ``tau``; start/end (p, v, a) are (n, J)."""
    c = segment_coefficients(start, end, span, kind)
    tau = tau[:, None]
    position = sum(ck * tau**k for k, ck in enumerate(c))
    velocity = sum(k * ck * tau ** (k - 1) for k, ck in enumerate(c) if k >= 1)
    acceleration = sum((k * (k - 1) * ck * tau ** (k - 2) for k, ck in enumerate(c) if k >= 2), np.zeros_like(position))
    return position, velocity, acceleration


def jtc_interpolate(points: TrajectoryPoints, t: np.ndarray, *, interpolation: str = "quintic",
                    before: tuple[float, np.ndarray, np.ndarray, np.ndarray] | None = None
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """What JTC commands at times ``t`` (s from the trajectory's start): (p, v, a), each (len(t), J).

    ``interpolation`` says which fields the points carry (quintic: p, v, a; cubic: p, v; linear: p).
    ``before`` = (time, p, v, a): the state JTC held when the trajectory arrived, used before the first
    point; without it the first point is held there.
    """
    kind = require_choice("interpolation", interpolation, INTERPOLATIONS)
    t = np.asarray(t, dtype=float).reshape(-1)
    times, pos, vel, acc = points.times, points.positions, points.velocities, points.accelerations
    if before is not None:
        start, p, v, a = before
        if not start < times[0]:
            raise ValueError(f"before's time must be earlier than the first point ({times[0]:g} s), got {start}")
        times = np.concatenate(([start], times))
        pos, vel, acc = (np.vstack((np.reshape(x, (1, -1)), y)) for x, y in ((p, pos), (v, vel), (a, acc)))
    if kind == "linear":
        vel, acc = np.zeros_like(pos), np.zeros_like(pos)
    elif kind == "cubic":
        acc = np.zeros_like(pos)
    out_p = np.repeat(pos[-1:], t.size, axis=0).astype(float)
    out_v = np.repeat(vel[-1:], t.size, axis=0).astype(float)
    out_a = np.repeat(acc[-1:], t.size, axis=0).astype(float)
    first = t < times[0]  # no state before: hold the first point
    out_p[first], out_v[first], out_a[first] = pos[0], vel[0], acc[0]
    index = np.searchsorted(times, t, side="right") - 1
    inside = (index >= 0) & (index < times.size - 1)
    if np.any(inside):
        i = index[inside]
        span = times[i + 1] - times[i]
        tau = t[inside] - times[i]
        p, v, a = _segment((pos[i], vel[i], acc[i]), (pos[i + 1], vel[i + 1], acc[i + 1]), span, tau, kind)
        out_p[inside], out_v[inside], out_a[inside] = p, v, a
    return out_p, out_v, out_a
