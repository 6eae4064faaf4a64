"""Independent references for the planner tests: eq. (1) simulated with scipy, and a residual fit.

The simulation discretises the continuous transfer function exactly for inputs that are
linear between samples (first-order hold) and runs it as second-order sections; it
shares no code with flexaxis_planner or flexaxis_sim.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import signal


def eq1_transfer(frequency_hz: float, damping_ratio: float, kv: float | None = None,
                 kfv: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """x/x_ref of eq. (1); kv=None drops the servo factor (the bare mode)."""
    w = 2.0 * math.pi * frequency_hz
    num = np.array([2.0 * damping_ratio / w, 1.0])
    den = np.array([1.0 / w**2, 2.0 * damping_ratio / w, 1.0])
    if kv is not None:
        num = np.polymul(num, [kfv / kv, 1.0])
        den = np.polymul(den, [1.0 / kv, 1.0])
    return num, den


def simulate(num: np.ndarray, den: np.ndarray, t: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Response to u on the uniform grid t (zero initial state), exact for piecewise-linear u."""
    dt = float(t[1] - t[0])
    a, b, c, d = signal.tf2ss(np.trim_zeros(np.asarray(num, dtype=float), "f"), den)
    ad, bd, cd, dd, _ = signal.cont2discrete((a, b, c, d), dt, method="foh")
    sos = signal.zpk2sos(*signal.ss2zpk(ad, bd, cd, dd))
    return signal.sosfilt(sos, u)


def residual_amplitude(t: np.ndarray, error: np.ndarray, t_f: float, frequency_hz: float, damping_ratio: float,
                       kv: float | None = None, periods: float = 4.0, reference_time: float | None = None) -> float:
    """Amplitude of the mode's oscillation in ``error`` after t_f, by least squares on the known poles.

    Basis: e^{−στ}cos(ω_d τ), e^{−στ}sin(ω_d τ) and, with a servo loop, e^{−k_v τ}, with
    τ = t − reference_time (default t_f); the amplitude is that of the oscillation at τ = 0.
    """
    w = 2.0 * math.pi * frequency_hz
    sigma, wd = damping_ratio * w, w * math.sqrt(1.0 - damping_ratio**2)
    ref = t_f if reference_time is None else reference_time
    sel = (t >= t_f) & (t <= t_f + periods / frequency_hz)
    tau = t[sel] - ref
    cols = [np.exp(-sigma * tau) * np.cos(wd * tau), np.exp(-sigma * tau) * np.sin(wd * tau)]
    if kv is not None:
        cols.append(np.exp(-kv * (t[sel] - t_f)))
    coef, *_ = np.linalg.lstsq(np.stack(cols, axis=1), error[sel], rcond=None)
    return float(math.hypot(coef[0], coef[1]))


def law_residual(position: np.ndarray, dt: float, t_f: float, frequency_hz: float, damping_ratio: float = 0.0,
                 kv: float | None = None, kfv: float = 0.0, periods: float = 4.0,
                 reference_time: float | None = None) -> float:
    """Residual amplitude (m) left by a sampled reference on eq. (1): simulate, then fit after t_f."""
    tail = int(math.ceil((periods + 0.5) / frequency_hz / dt))
    x_ref = np.concatenate([position, np.full(tail, position[-1])])
    t = np.arange(x_ref.size) * dt
    num, den = eq1_transfer(frequency_hz, damping_ratio, kv, kfv)
    x = simulate(num, den, t, x_ref - x_ref[0]) + x_ref[0]
    return residual_amplitude(t, x_ref - x, t_f, frequency_hz, damping_ratio, kv, periods, reference_time)
