"""Reference moves for the simulator tests and benchmark, built with plain numpy.

They are written here, independently of flexaxis_planner, so the plant tests
do not depend on the code they are used to check.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Move:
    """Sampled reference: t, position, velocity, acceleration (m, m/s, m/s^2)."""

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    final_time: float


def trapezoid(distance: float, v_max: float, a_max: float, dt: float, duration: float) -> Move:
    """Rest-to-rest bang-bang in acceleration (trapezoidal velocity), sampled at k dt."""
    t_acc = min(v_max / a_max, np.sqrt(distance / a_max))
    v_peak = a_max * t_acc
    t_coast = distance / v_peak - t_acc
    t_final = 2 * t_acc + t_coast
    t = np.arange(int(round(duration / dt))) * dt
    acc = np.where(t < t_acc, a_max, np.where(t < t_acc + t_coast, 0.0, np.where(t < t_final, -a_max, 0.0)))
    t1 = np.clip(t, 0, t_acc)
    t2 = np.clip(t - t_acc, 0, t_coast)
    t3 = np.clip(t - t_acc - t_coast, 0, t_acc)
    pos = 0.5 * a_max * t1**2 + v_peak * t2 + v_peak * t3 - 0.5 * a_max * t3**2
    vel = a_max * t1 - a_max * t3
    return Move(t, pos, vel, acc, t_final)


def min_jerk(distance: float, move_time: float, dt: float, duration: float) -> Move:
    """The minimum-jerk quintic of eq. (3), x = D (10 u^3 - 15 u^4 + 6 u^5), u = t / T_f."""
    t = np.arange(int(round(duration / dt))) * dt
    u = np.clip(t / move_time, 0, 1)
    pos = distance * (10 * u**3 - 15 * u**4 + 6 * u**5)
    vel = distance * (30 * u**2 - 60 * u**3 + 30 * u**4) / move_time
    acc = distance * (60 * u - 180 * u**2 + 120 * u**3) / move_time**2
    return Move(t, pos, vel, acc, move_time)


def box_smooth(move: Move, width: float, dt: float) -> np.ndarray:
    """Position convolved with a unit-area box of ``width`` s (a jerk-limited law when applied to a trapezoid)."""
    n = max(1, int(round(width / dt)))
    kernel = np.full(n, 1.0 / n)
    return np.convolve(move.position, kernel)[: move.position.size]


def impulse_shape(move: Move, amplitudes: list[float], delays: list[float], dt: float) -> np.ndarray:
    """Position convolved with impulses sum A_i delta(t - t_i) (delays rounded to samples)."""
    out = np.zeros_like(move.position)
    for a, d in zip(amplitudes, delays):
        k = int(round(d / dt))
        shifted = np.concatenate([np.full(k, move.position[0]), move.position[: move.position.size - k]])
        out += a * shifted
    return out
