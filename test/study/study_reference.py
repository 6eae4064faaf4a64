"""Independent references for the study tests: eq. (1) simulated exactly, the residual as a projection, a cycle time.

Nothing here imports flexaxis_sim: eq. (1) and its exact zero-order hold (a drive holds each
setpoint for one servo period) come from ``eq1_reference`` (test/), the residual is the
projection of the exact discrete state onto the mode once the reference stops (round-off about
1e-13 of the move; the former tf2ss → cont2discrete → dlsim and fit left 1e-8), and the
settling rule is written anew.
"""

from __future__ import annotations

import math

import numpy as np
from eq1_reference import eq1_state_space, mode_residual
from scipy import signal

TAIL_S = 6.0


def eq1_response(reference: np.ndarray, dt: float, frequency_hz: float, damping_ratio: float, kv: float,
                 kfv: float) -> np.ndarray:
    """x at t_k = k·dt (before setpoint k acts) for the held reference, from rest at reference[0]."""
    a, b, c = eq1_state_space(frequency_hz, damping_ratio, kv, kfv)
    ad, bd, cd, dd, _ = signal.cont2discrete((a, b, c, np.zeros((1, 1))), dt, method="zoh")
    _, y, _ = signal.dlsim((ad, bd, cd, dd, dt), reference - reference[0])
    return y[:, 0] + reference[0]


def held(position: np.ndarray, dt: float, tail_s: float = TAIL_S) -> np.ndarray:
    """The reference followed by ``tail_s`` at rest on its last value."""
    return np.concatenate([position, np.full(int(math.ceil(tail_s / dt)), position[-1])])


def cycle_time(t: np.ndarray, position: np.ndarray, target: float, band: float) -> float:
    """First instant after which |position − target| stays within ``band`` (inf if it never does)."""
    outside = np.flatnonzero(np.abs(position - target) > band)
    if outside.size == 0:
        return float(t[0])
    if outside[-1] == t.size - 1:
        return math.inf
    return float(t[outside[-1] + 1])


def simulate_move(position: np.ndarray, duration_s: float, dt: float, frequency_hz: float, damping_ratio: float,
                  kv: float, kfv: float, band: float = 2e-4) -> tuple[float, float]:
    """(residual amplitude at T_f in m, cycle time in s) of a planned reference on eq. (1), each setpoint held."""
    x_ref = held(position, dt)
    t = np.arange(x_ref.size) * dt
    x = eq1_response(x_ref, dt, frequency_hz, damping_ratio, kv, kfv)
    residual = mode_residual(np.asarray(position), dt, duration_s, frequency_hz, damping_ratio, kv, kfv, hold="zoh")
    return residual, cycle_time(t, x, float(position[-1]), band)
