"""Identify a lightly damped mode from a recorded response (a step, a move, a free decay).

Method: ESPRIT (shift invariance of the signal subspace, Roy & Kailath), on
the error after the move or any free response.

1. The signal is block-averaged down to at most ``max_samples`` samples. A box
   average is an FIR filter: it changes the amplitudes of a sum of damped
   exponentials but not their poles, and it lowers the noise.
2. The Hankel matrix H (L x (N - L + 1), L = min(N / 3, 64)) gives the signal
   subspace: its first ``order`` left singular vectors U (eigenvectors of the
   L x L Gram matrix H H^T); the
   discrete poles are the eigenvalues of Phi = U_1^+ U_2 (U without its last /
   first row). Continuous poles are s = ln(z) / dt.
3. All poles' complex amplitudes are fitted by linear least squares to the
   full-rate signal; the modes are the oscillatory pole pairs (inside
   ``frequency_range_hz``) whose amplitude exceeds the rms of the fit residual
   (and the rounding level), largest first: :func:`identify_modes` gives up to
   ``max_modes`` of them, :func:`identify_mode` the first. A natural frequency is
   |s| / 2 pi and a damping ratio -Re(s) / |s|.
4. Uncertainty: the same estimate on ``windows`` overlapping sub-windows (each
   three quarters of the record); each mode's standard deviations are the
   spread (ddof = 1) of the sub-window poles nearest to it.

The monitor's move metrics (:mod:`.metrics`, through the move tracker) and ``flexaxis
identify`` both call this module: one implementation, the same numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexaxis_msgs_py.checks import require_finite_array

_MIN_SAMPLES = 24
_MAX_HANKEL_ROWS = 64


@dataclass(frozen=True)
class IdentifiedMode:
    """A mode found in a signal; amplitude and phase are those of the damped sinusoid at t[0].

    The fitted mode is amplitude * exp(-decay_rate (t - t0)) * cos(2 pi damped_frequency_hz (t - t0) + phase_rad).
    """

    frequency_hz: float
    damping_ratio: float
    frequency_std_hz: float
    damping_std: float
    amplitude: float
    phase_rad: float
    damped_frequency_hz: float
    decay_rate: float
    residual_rms: float
    order: int
    windows_used: int
    poles: np.ndarray = field(repr=False)  # every continuous pole found, rad/s


def uniform_sample_period(name: str, t: np.ndarray) -> float:
    """The sample period of strictly increasing, evenly spaced times ``t`` (1e-6 relative jitter allowed)."""
    steps = np.diff(t)
    if steps.size == 0 or np.any(steps <= 0):
        raise ValueError(f"{name} must be strictly increasing with at least two samples")
    dt = float(np.mean(steps))
    if np.max(np.abs(steps - dt)) > 1e-6 * dt + 1e-12:
        raise ValueError(f"{name} must be evenly spaced (relative jitter <= 1e-6)")
    return dt


def esprit_poles(signal: np.ndarray, dt: float, order: int) -> np.ndarray:
    """Continuous poles (rad/s) of a sum of ``order`` damped exponentials fitted to ``signal``."""
    n = signal.size
    rows = min(max(order + 2, n // 3), _MAX_HANKEL_ROWS)
    hankel = np.lib.stride_tricks.sliding_window_view(signal, n - rows + 1)[:rows]
    # Left singular vectors of H = eigenvectors of the small Gram matrix H H^T.
    # einsum without BLAS: multi-threaded BLAS on small matrices is slow on a busy machine.
    gram = np.einsum("ik,jk->ij", hankel, hankel)
    values, vectors = np.linalg.eigh(gram)
    u = vectors[:, np.argsort(values)[::-1][:order]]
    phi = np.linalg.lstsq(u[:-1], u[1:], rcond=None)[0]
    z = np.linalg.eigvals(phi).astype(complex)
    z[z == 0] = 1e-300
    return np.log(z) / dt


def _scaled_fit(t: np.ndarray, signal: np.ndarray, poles: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The basis of the poles' exponentials, each column referred to the end of the record where its pole grows
    (e^{s(t − t_ref)}, t_ref = t[−1] for Re s > 0, else t[0]: no column exceeds 1), its least-squares
    amplitudes, and each column's e^{−s·t_ref} (at most 1). Without the scaling a growing pole ESPRIT fits to
    noise on a long record overflows e^{s t} and hands LAPACK infinities; a column scaling leaves the fit as is."""
    span = t - t[0]
    ref = np.where(poles.real > 0.0, float(span[-1]), 0.0)
    basis = np.exp((span[:, None] - ref[None, :]) * poles[None, :])
    scaled = np.linalg.lstsq(basis, signal.astype(complex), rcond=None)[0]
    return basis, scaled, np.exp(-poles * ref)


def _fit_amplitudes(t: np.ndarray, signal: np.ndarray, poles: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares complex amplitudes at t[0] of the poles' exponentials (a pole growing past the floats'
    range over the record gets 0: no mode), and the fit residual's rms."""
    basis, scaled, back = _scaled_fit(t, signal, poles)
    residual = signal - (basis @ scaled).real
    return scaled * back, float(np.sqrt(np.mean(residual**2)))


def _block_average(signal: np.ndarray, t: np.ndarray, max_samples: int) -> tuple[np.ndarray, float]:
    dt = t[1] - t[0]
    q = max(1, math.ceil(signal.size / max_samples))
    n = (signal.size // q) * q
    return signal[:n].reshape(-1, q).mean(axis=1), dt * q


def _candidates(poles: np.ndarray, amplitudes: np.ndarray, low: float, high: float) -> np.ndarray:
    """Indices of the oscillatory poles in the range, largest amplitude first."""
    natural = np.abs(poles) / (2 * math.pi)
    zeta = -poles.real / np.maximum(np.abs(poles), 1e-300)
    ok = (poles.imag > 0) & (natural >= low) & (natural <= high) & (zeta > -0.05) & (zeta < 1.0)
    candidates = np.flatnonzero(ok)
    return candidates[np.argsort(-np.abs(amplitudes[candidates]), kind="stable")]


def _estimate(t: np.ndarray, signal: np.ndarray, order: int, max_samples: int, low: float,
              high: float) -> tuple[list[tuple[complex, complex]], np.ndarray, float] | None:
    """([(pole, amplitude)] of the modes that stand out, largest first; every pole; fit rms)."""
    reduced, dt_reduced = _block_average(signal, t, max_samples)
    if reduced.size < max(_MIN_SAMPLES, 3 * order):
        return None
    poles = esprit_poles(reduced, dt_reduced, order)
    amplitudes, rms = _fit_amplitudes(t, signal, poles)
    # A mode must stand out of the fit residual and of the rounding level of the signal.
    floor = max(rms, 1e-9 * float(np.max(np.abs(signal - np.mean(signal)))))
    modes = [(poles[i], amplitudes[i]) for i in _candidates(poles, amplitudes, low, min(high, 0.45 / dt_reduced))
             if 2 * abs(amplitudes[i]) > floor]
    if not modes:
        return None
    return modes, poles, rms


def _check_inputs(t: Any, signal: Any, order: int, frequency_range_hz: tuple[float, float], max_samples: int,
                  windows: int) -> tuple[np.ndarray, np.ndarray, float, float]:
    t = require_finite_array("t", t)
    signal = require_finite_array("signal", signal)
    if t.shape != signal.shape:
        raise ValueError(f"signal must have the shape of t {t.shape}, got {signal.shape}")
    uniform_sample_period("t", t)
    if not isinstance(order, (int, np.integer)) or not 2 <= order <= 40:
        raise ValueError(f"order must be an integer in [2, 40], got {order!r}")
    if not isinstance(windows, (int, np.integer)) or windows < 0:
        raise ValueError(f"windows must be an integer >= 0, got {windows!r}")
    if not isinstance(max_samples, (int, np.integer)) or max_samples < 3 * order:
        raise ValueError(f"max_samples must be an integer >= 3 * order ({3 * order}), got {max_samples!r}")
    low, high = frequency_range_hz
    low = float(low)
    high = float(high)
    if not (math.isfinite(low) and low >= 0.0 and high > low):
        raise ValueError(f"frequency_range_hz must be (low, high) with 0 <= low < high, got {frequency_range_hz!r}")
    if signal.size < _MIN_SAMPLES:
        raise ValueError(f"signal must have at least {_MIN_SAMPLES} samples, got {signal.size}")
    return t, signal, low, high


def _natural(pole: complex) -> tuple[float, float]:
    return abs(pole) / (2 * math.pi), -pole.real / abs(pole)


def identify_modes(
    t: Any,
    signal: Any,
    *,
    order: int = 8,
    frequency_range_hz: tuple[float, float] = (0.1, math.inf),
    max_samples: int = 600,
    windows: int = 5,
    max_modes: int = 1,
) -> list[IdentifiedMode]:
    """Up to ``max_modes`` modes that stand out of the fit residual, largest amplitude first.

    ``t`` must be evenly spaced. Pass the part of the response where the mode
    rings freely (e.g. the error after the reference has stopped); a constant
    and decaying exponentials (servo lag) may be present and are modelled.
    Each mode's uncertainty is the spread over the sub-windows of the pole
    nearest to it (within 10 % in frequency). Raises ValueError when no
    oscillatory pole is found in the range.
    """
    t, signal, low, high = _check_inputs(t, signal, order, frequency_range_hz, max_samples, windows)
    if not isinstance(max_modes, (int, np.integer)) or max_modes < 1:
        raise ValueError(f"max_modes must be an integer >= 1, got {max_modes!r}")
    result = _estimate(t, signal, order, max_samples, low, high)
    if result is None:
        raise ValueError(
            f"no oscillatory mode between {low:g} and {high:g} Hz was found in the signal "
            "(is it long enough to hold a few periods?)"
        )
    modes, poles, rms = result
    modes = modes[:max_modes]

    sub_modes: list[list[tuple[float, float]]] = []
    length = (3 * signal.size) // 4
    if windows >= 2 and length >= _MIN_SAMPLES:
        for start in np.linspace(0, signal.size - length, windows).astype(int):
            sub = _estimate(t[start:start + length], signal[start:start + length], order, max_samples, low, high)
            if sub is not None:
                sub_modes.append([_natural(pole) for pole, _ in sub[0]])

    out = []
    for pole, amplitude in modes:
        f, zeta = _natural(pole)
        estimates = []
        for found in sub_modes:
            nearest = min(found, key=lambda m: abs(m[0] - f))
            if abs(nearest[0] - f) <= 0.1 * f:
                estimates.append(nearest)
        if len(estimates) >= 2:
            spread = np.std(np.array(estimates), axis=0, ddof=1)
            frequency_std, damping_std = float(spread[0]), float(spread[1])
        else:
            frequency_std = damping_std = math.nan
        out.append(IdentifiedMode(
            frequency_hz=float(f),
            damping_ratio=float(zeta),
            frequency_std_hz=frequency_std,
            damping_std=damping_std,
            amplitude=float(2 * abs(amplitude)),
            phase_rad=float(np.angle(amplitude)),
            damped_frequency_hz=float(pole.imag / (2 * math.pi)),
            decay_rate=float(-pole.real),
            residual_rms=rms,
            order=int(order),
            windows_used=len(estimates),
            poles=poles,
        ))
    return out


def identify_mode(
    t: Any,
    signal: Any,
    *,
    order: int = 8,
    frequency_range_hz: tuple[float, float] = (0.1, math.inf),
    max_samples: int = 600,
    windows: int = 5,
) -> IdentifiedMode:
    """Frequency, damping, amplitude and their uncertainty of the dominant mode in ``signal``.

    The first of :func:`identify_modes` (the monitor's move metrics and ``flexaxis
    identify`` use this one implementation). Raises ValueError when no oscillatory
    pole is found in the range.
    """
    return identify_modes(t, signal, order=order, frequency_range_hz=frequency_range_hz,
                          max_samples=max_samples, windows=windows, max_modes=1)[0]


def uniform_samples(t: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The samples themselves when evenly spaced, else linearly resampled at the median period."""
    try:
        uniform_sample_period("t", t)
        return t, values
    except ValueError:
        dt = float(np.median(np.diff(t)))
        grid = t[0] + dt * np.arange(int((t[-1] - t[0]) / dt) + 1)
        return grid, np.interp(grid, t, values)


def fitted_response(t: np.ndarray, signal: np.ndarray, poles: np.ndarray) -> np.ndarray:
    """The least-squares sum of damped exponentials with ``poles`` (rad/s) fitted to ``signal``: what was identified."""
    basis, scaled, _ = _scaled_fit(t, signal, poles)
    return (basis @ scaled).real
