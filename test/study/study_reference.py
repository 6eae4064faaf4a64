"""Independent references for the study tests: eq. (1) simulated with scipy, a residual fit, a cycle time.

Nothing here imports flexaxis_sim: the discretisation (zero-order hold, as a drive holds each
setpoint for one servo period), the least-squares fit and the settling rule are written anew.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import signal

TAIL_S = 6.0


def eq1_response(reference: np.ndarray, dt: float, frequency_hz: float, damping_ratio: float, kv: float,
                 kfv: float) -> np.ndarray:
    """x at t_k = k·dt (before setpoint k acts) for the held reference, from rest at reference[0]."""
    w = 2.0 * math.pi * frequency_hz
    num = np.polymul([kfv / kv, 1.0], [2.0 * damping_ratio / w, 1.0])
    den = np.polymul([1.0 / kv, 1.0], [1.0 / w**2, 2.0 * damping_ratio / w, 1.0])
    a, b, c, d = signal.tf2ss(num, den)
    ad, bd, cd, dd, _ = signal.cont2discrete((a, b, c, d), dt, method="zoh")
    _, y, _ = signal.dlsim((ad, bd, cd, dd, dt), reference - reference[0])
    return y[:, 0] + reference[0]


def held(position: np.ndarray, dt: float, tail_s: float = TAIL_S) -> np.ndarray:
    """The reference followed by ``tail_s`` at rest on its last value."""
    return np.concatenate([position, np.full(int(math.ceil(tail_s / dt)), position[-1])])


def residual_amplitude(t: np.ndarray, error: np.ndarray, t_final: float, frequency_hz: float, damping_ratio: float,
                       kv: float | None) -> float:
    """Amplitude at t_final of the damped oscillation in ``error`` (least squares: constant, lag, mode)."""
    w = 2.0 * math.pi * frequency_hz
    sigma, wd = damping_ratio * w, w * math.sqrt(1.0 - damping_ratio**2)
    sel = t >= t_final - 1e-12
    tau = t[sel] - t[sel][0]
    cols = [np.ones_like(tau), np.exp(-sigma * tau) * np.cos(wd * tau), np.exp(-sigma * tau) * np.sin(wd * tau)]
    if kv is not None:
        cols.append(np.exp(-kv * tau))
    coef, *_ = np.linalg.lstsq(np.stack(cols, axis=1), error[sel], rcond=None)
    return float(math.hypot(coef[1], coef[2]))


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
    """(residual amplitude at T_f in m, cycle time in s) of a planned reference on eq. (1)."""
    x_ref = held(position, dt)
    t = np.arange(x_ref.size) * dt
    x = eq1_response(x_ref, dt, frequency_hz, damping_ratio, kv, kfv)
    lag = None if kfv == 1.0 else kv
    return (residual_amplitude(t, x_ref - x, duration_s, frequency_hz, damping_ratio, lag),
            cycle_time(t, x, float(position[-1]), band))
