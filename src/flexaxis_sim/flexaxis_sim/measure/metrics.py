"""Move metrics from recorded signals (ARCHITECTURE.md, "Measuring residual vibration").

T_f is the instant the reference reaches its final value and stays there. After
T_f the error e = x_ref - x holds a constant (static error), the servo-lag
transient and the oscillation of the mode:

    e(tau) = c0 + sum_r b_r exp(-lambda_r tau) + exp(-sigma tau) (a cos(w_d tau) + b sin(w_d tau)),
    tau = t - T_f, sigma = zeta w, w_d = w sqrt(1 - zeta^2).

The lag rates lambda_r are k_v (when given: eq. (1)'s lag pole, fitted whatever the
velocity feedforward, see :func:`_lag_rates`) plus, when the mode is identified, the
decaying real poles that ESPRIT finds. The mode (w, zeta) is the given one, or the one identified
on the error after T_f. The coefficients come from linear least squares and
the **residual vibration** is sqrt(a^2 + b^2), the amplitude of the oscillatory
part at T_f. The maximum |e| after T_f is reported beside it, never in its place.

**Cycle time** is the first instant after which |x - target| stays within
``band`` (0.2 mm), measured from the start of the move (the last sample before
the reference leaves its initial value). "Stays" must be seen: the move is
``settled`` only if the record holds the band for ``hold_s`` after that instant
(at least one mode period and not less than ``MIN_HOLD_S``). Otherwise
``settled`` is False and ``cycle_time_s`` is NaN (null in JSON);
``settle_window_needed_s`` says how long after T_f the record must last at least
(the last exit from the band plus the hold time).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from flexaxis_msgs_py.checks import (
    require_damping,
    require_finite,
    require_finite_array,
    require_nonnegative,
    require_positive,
)
from flexaxis_sim.measure.identification import IdentifiedMode, identify_mode, uniform_samples

_MIN_FIT_SAMPLES = 8
MIN_HOLD_S = 0.2


__all__ = ["final_time_index", "move_start_index", "settling", "hold_time_s", "fit_residual_vibration", "free_error",
           "move_metrics", "MoveMetrics", "MIN_HOLD_S"]


def final_time_index(reference: np.ndarray, tolerance: float | None = None) -> int:
    """Index of the first sample from which the reference stays at its final value."""
    if tolerance is None:
        tolerance = 1e-12 * max(1.0, float(np.max(np.abs(reference))))
    moving = np.flatnonzero(np.abs(reference - reference[-1]) > tolerance)
    return 0 if moving.size == 0 else int(moving[-1]) + 1


def move_start_index(reference: np.ndarray, tolerance: float | None = None) -> int:
    """Index of the last sample before the reference leaves its initial value."""
    if tolerance is None:
        tolerance = 1e-12 * max(1.0, float(np.max(np.abs(reference))))
    moving = np.flatnonzero(np.abs(reference - reference[0]) > tolerance)
    return 0 if moving.size == 0 else max(int(moving[0]) - 1, 0)


def hold_time_s(frequency_hz: float | None) -> float:
    """How long the band must hold to count as settled: one mode period, at least ``MIN_HOLD_S``."""
    if frequency_hz is None or not math.isfinite(frequency_hz) or frequency_hz <= 0:
        return MIN_HOLD_S
    return max(MIN_HOLD_S, 1.0 / frequency_hz)


def settling(t: np.ndarray, position: np.ndarray, target: float, band: float,
             hold_s: float = 0.0) -> tuple[float, bool]:
    """(first instant after which |position - target| <= band, whether the record holds it for ``hold_s``).

    The instant is returned even when the hold is not seen (inf when the record ends outside the band).
    """
    outside = np.flatnonzero(np.abs(position - target) > band)
    if outside.size == 0:
        entered = float(t[0])
    elif outside[-1] == t.size - 1:
        return math.inf, False
    else:
        entered = float(t[outside[-1] + 1])
    step = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    return entered, bool(float(t[-1]) - entered >= hold_s - 0.5 * step)


def fit_residual_vibration(
    tau: np.ndarray, error: np.ndarray, frequency_hz: float, damping_ratio: float, lag_rates: list[float]
) -> dict[str, float]:
    """Least-squares fit of constant + lag exponentials + damped sinusoid (module docstring) to ``error``."""
    w = 2 * math.pi * frequency_hz
    sigma, wd = damping_ratio * w, w * math.sqrt(1 - damping_ratio**2)
    envelope = np.exp(-sigma * tau)
    columns = [np.ones_like(tau)] + [np.exp(-rate * tau) for rate in lag_rates]
    columns += [envelope * np.cos(wd * tau), envelope * np.sin(wd * tau)]
    basis = np.column_stack(columns)
    coefficients = np.linalg.lstsq(basis, error, rcond=None)[0]
    a, b = coefficients[-2:]
    residual = error - basis @ coefficients
    return {
        "residual_vibration_m": float(math.hypot(a, b)),
        "static_error_m": float(coefficients[0]),
        "lag_amplitude_m": float(np.sum(coefficients[1:-2])),
        "fit_rms_m": float(np.sqrt(np.mean(residual**2))),
    }


def _lag_rates(kv: float | None, identified: IdentifiedMode | None, span: float, max_rate: float) -> list[float]:
    # The lag pole at k_v is fitted whatever the velocity feedforward k_fv, even k_fv = 1
    # where eq. (1) cancels it: a cascaded loop such as the two-mass axis keeps a real pole
    # near k_v, and a term that is absent only costs one fitted coefficient near zero. So the
    # measurement needs k_v only; k_fv is the plant's.
    rates = [kv] if kv is not None else []
    if identified is not None:
        for pole in identified.poles:
            rate = -pole.real
            real = abs(pole.imag) <= 1e-6 * max(abs(pole), 1.0)
            if real and 3.0 / span < rate < max_rate and all(abs(rate - r) > 0.05 * r for r in rates):
                rates.append(float(rate))
    return rates


def free_error(t: np.ndarray, reference: np.ndarray, position: np.ndarray, t_final: float | None = None,
               settle_s: float | None = None) -> tuple[np.ndarray, np.ndarray, int, float]:
    """(tau = t - T_f, error x_ref - x after T_f up to ``settle_s``, index of T_f, T_f): the free response.

    T_f is ``t_final`` (the first sample at or after it), else detected from the reference.
    """
    if t_final is None:
        i_final = final_time_index(reference)
    else:
        t_final = require_finite("t_final", t_final)
        i_final = int(np.searchsorted(t, t_final, side="left"))
    t_final_s = float(t[i_final]) if i_final < t.size else float(t_final)
    tau = t[i_final:] - t_final_s
    error = reference[i_final:] - position[i_final:]
    if settle_s is not None:
        keep = tau <= settle_s
        tau, error = tau[keep], error[keep]
    return tau, error, i_final, t_final_s


@dataclass(frozen=True)
class MoveMetrics:
    """The metrics of one move (:func:`move_metrics`): SI units, times from the record's first sample.

    NaN where a value cannot be had (no mode, too few samples after T_f, identification not run or
    nothing found); ``mode_source`` says where the fitted mode came from: 'given', 'identified' or 'none'.
    """

    t_final_s: float
    move_start_s: float
    max_error_after_m: float
    peak_following_error_m: float
    overshoot_m: float
    settle_time_s: float
    settled: bool
    cycle_time_s: float
    settle_window_needed_s: float
    """How long after T_f the record must last at least: the last exit from the band plus the hold."""
    hold_s: float
    identified_frequency_hz: float
    identified_damping_ratio: float
    identified_frequency_std_hz: float
    identified_damping_std: float
    mode_frequency_hz: float
    mode_damping_ratio: float
    mode_source: str
    residual_vibration_m: float
    static_error_m: float
    lag_amplitude_m: float
    fit_rms_m: float

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def move_metrics(
    t: Any,
    reference: Any,
    position: Any,
    target: float,
    band: float = 2e-4,
    *,
    frequency_hz: float | None = None,
    damping_ratio: float | None = None,
    kv: float | None = None,
    settle_s: float | None = None,
    t_final: float | None = None,
    identify: bool | None = None,
    hold_s: float | None = None,
) -> MoveMetrics:
    """Metrics of one move: residual vibration, error after T_f, cycle time, overshoot, following error.

    t, reference, position: 1-D arrays of the same length (s, m, m); target in m.
    frequency_hz/damping_ratio: the known mode (damping 0 if only the frequency
    is given); otherwise the mode is identified after T_f. kv: the position-loop
    gain, the servo-lag pole fitted. settle_s: length of the window after T_f used
    for the fit (default: the whole rest of the record). t_final: T_f, detected
    from the reference when not given. identify: run identification even when
    the mode is given (default: only when it is not). hold_s: how long the band
    must hold to count as settled (default ``hold_time_s(frequency_hz)``).

    Returns a :class:`MoveMetrics`.
    """
    t = require_finite_array("t", t)
    reference = require_finite_array("reference", reference)
    position = require_finite_array("position", position)
    if not (reference.shape == position.shape == t.shape):
        raise ValueError(f"t, reference and position must have one shape, got {t.shape}, {reference.shape}, {position.shape}")
    if t.size < 2 or np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing with at least two samples")
    target = require_finite("target", target)
    band = require_positive("band", band)
    if frequency_hz is not None:
        frequency_hz = require_positive("frequency_hz", frequency_hz)
    if damping_ratio is not None:
        damping_ratio = require_damping("damping_ratio", damping_ratio)
    if kv is not None:
        kv = require_positive("kv", kv)
    if settle_s is not None:
        settle_s = require_positive("settle_s", settle_s)

    tau, e_after, i_final, t_final_s = free_error(t, reference, position, t_final, settle_s)
    i_start = move_start_index(reference)
    error = reference - position

    after = slice(i_final, None)
    during = slice(i_start, i_final)
    hold = hold_time_s(frequency_hz) if hold_s is None else require_nonnegative("hold_s", hold_s)
    settle_time, settled = settling(t, position, target, band, hold)
    direction = np.sign(reference[-1] - reference[0]) or np.sign(target - position[0]) or 1.0
    result: dict[str, Any] = {
        "t_final_s": t_final_s,
        "move_start_s": float(t[i_start]),
        "max_error_after_m": float(np.max(np.abs(error[after]))) if i_final < t.size else math.nan,
        "peak_following_error_m": float(np.max(np.abs(error[during]))) if i_final > i_start else 0.0,
        "overshoot_m": float(max(0.0, np.max((position - target) * direction))),
        "settle_time_s": settle_time,
        "settled": settled,
        "cycle_time_s": settle_time - float(t[i_start]) if settled else math.nan,
        # entering the band (or, still outside, the record's end) plus the hold, after T_f
        "settle_window_needed_s": (settle_time if math.isfinite(settle_time) else float(t[-1])) + hold - t_final_s,
        "hold_s": hold,
    }

    identified: IdentifiedMode | None = None
    run_identification = identify if identify is not None else frequency_hz is None
    if run_identification and tau.size >= 24:
        uniform_tau, uniform_error = uniform_samples(tau, e_after)
        try:
            identified = identify_mode(uniform_tau, uniform_error)
        except ValueError:
            identified = None
    nan = math.nan
    result.update(
        identified_frequency_hz=identified.frequency_hz if identified else nan,
        identified_damping_ratio=identified.damping_ratio if identified else nan,
        identified_frequency_std_hz=identified.frequency_std_hz if identified else nan,
        identified_damping_std=identified.damping_std if identified else nan,
    )

    if frequency_hz is not None:
        mode = (frequency_hz, damping_ratio if damping_ratio is not None else 0.0, "given")
    elif identified is not None:
        mode = (identified.frequency_hz, min(max(identified.damping_ratio, 0.0), 0.999), "identified")
    else:
        mode = (nan, nan, "none")
    result.update(mode_frequency_hz=mode[0], mode_damping_ratio=mode[1], mode_source=mode[2])

    if mode[2] == "none" or tau.size < _MIN_FIT_SAMPLES:
        result.update(residual_vibration_m=nan, static_error_m=nan, lag_amplitude_m=nan, fit_rms_m=nan)
        return MoveMetrics(**result)
    span = float(tau[-1] - tau[0]) if tau.size > 1 else 0.0
    max_rate = 0.45 / float(np.median(np.diff(tau))) * 2 * math.pi if tau.size > 1 else math.inf
    rates = _lag_rates(kv, identified, max(span, 1e-9), max_rate)
    result.update(fit_residual_vibration(tau, e_after, mode[0], mode[1], rates))
    return MoveMetrics(**result)

