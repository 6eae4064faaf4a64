"""Frequency-response analysis of a recorded excitation: H1 with coherence, and the modes in it.

From an input u (the setpoint position) and an output y (the measured position) on one grid of
period dt:

- ``frequency_response``: Welch's estimates (Hann window, half-overlapping segments of 1 /
  ``resolution_hz`` seconds): H1 = P_uy / P_uu, the coherence γ² = |P_uy|² / (P_uu P_yy), and the
  relative response G = (H1 e^{sτ} − 1) / s² (s = j2πf): the position error per commanded
  acceleration (s²), τ = ``delay_s`` the transport delay of the recording (default half a period:
  a setpoint held over its period, the servo's zero-order hold, lags its samples by dt/2; left in,
  it adds −τ/s to G, 6 % of a 9.8 Hz mode's plateau at 5 Hz). A mode of eq. (1) contributes
  −1 / (s² + 2ζωs + ω²) to G exactly (the servo loop with full feedforward has H = 1 without it),
  a structural mode a complex multiple of that, so G is a sum of second-order terms.
- ``fit_modes``: the modes of G: the strongest peak of |G| first, then, one at a time, the peak of
  what the fit leaves, every mode refitted jointly, G ≈ Σ R_i / (s² + 2ζ_iω_i s + ω_i²) + c,
  weighted by the H1 estimate's standard deviation √((1 − γ²) / (2 n γ²)) |H1| (n segments,
  Bendat & Piersol); a new mode is kept when it lowers χ² by more than ``MIN_CHI2_DROP`` and its
  residue stands out of its uncertainty. Each mode's uncertainty (1σ, frequency and damping) is
  from the fit's covariance scaled by the reduced χ²: statistical only (neighbouring Welch bins are
  correlated, and the bias of H1 at a sharp peak, leakage and a ringing that outlasts its segment's
  input, is not in it: on a 60 s sweep at 0.1 Hz the 9.8 Hz mode comes out 0.04 % and its damping
  3 % off, about 4σ). Each mode's band is f ± max(2σ, the resolution), which covers that. Two modes closer than twice the resolution cannot be told apart by the data:
  they are reported as one, at the stronger's frequency, with a band that covers both.

The laws are scored on this response by :func:`flexaxis_sim.identify.recommend.score_on_response`
(the planner's law table is the recommendation's to import).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize, signal

from flexaxis_msgs_py.checks import require_finite_array, require_in_range, require_nonnegative, require_positive

__all__ = ["FrequencyResponse", "ResponseMode", "frequency_response", "fit_modes", "MIN_CHI2_DROP", "MIN_COHERENCE"]

MIN_COHERENCE = 0.5
"""Bins below this coherence carry no weight in the fit and the scores."""
MIN_CHI2_DROP = 0.5
"""A further mode is kept when χ² falls below this fraction of the fit without it."""
MAX_MODES = 6


@dataclass(frozen=True)
class FrequencyResponse:
    """Welch estimates on bins ``frequency_hz``: ``h`` (H1), ``coherence`` (γ²), ``relative`` (G, s²)."""

    frequency_hz: np.ndarray
    h: np.ndarray
    coherence: np.ndarray
    relative: np.ndarray
    resolution_hz: float
    segments: int
    band_hz: tuple[float, float]

    @property
    def in_band(self) -> np.ndarray:
        """The bins inside the band with coherence >= MIN_COHERENCE."""
        f = self.frequency_hz
        return (f >= self.band_hz[0]) & (f <= self.band_hz[1]) & (self.coherence >= MIN_COHERENCE) & (f > 0)

    @property
    def relative_sigma(self) -> np.ndarray:
        """The standard deviation of G from H1's: √((1 − γ²)/(2 n γ²)) |H1| / ω² (per component)."""
        g2 = np.clip(self.coherence, 1e-12, 1.0 - 1e-9)
        omega2 = (2.0 * np.pi * np.maximum(self.frequency_hz, 1e-12)) ** 2
        return np.sqrt((1.0 - g2) / (2.0 * self.segments * g2)) * np.abs(self.h) / omega2


@dataclass(frozen=True)
class ResponseMode:
    """One mode of the response: frequency, damping, their 1σ uncertainties, the band it covers and a note."""

    frequency_hz: float
    damping_ratio: float
    frequency_sigma_hz: float
    damping_sigma: float
    band_hz: tuple[float, float]
    peak: float
    """|R| / (2ζω²): the height of its own term in |G| (s²)."""
    note: str = ""

    def as_dict(self) -> dict:
        return {"frequency_hz": self.frequency_hz, "damping_ratio": self.damping_ratio,
                "frequency_sigma_hz": self.frequency_sigma_hz, "damping_sigma": self.damping_sigma,
                "band_hz": list(self.band_hz), "peak_s2": self.peak, "note": self.note}


def frequency_response(input_m: np.ndarray, output_m: np.ndarray, dt: float, *, resolution_hz: float = 0.1,
                       band_hz: tuple[float, float] | None = None, delay_s: float | None = None) -> FrequencyResponse:
    """H1, coherence and G of ``output_m`` over ``input_m``; ``band_hz`` defaults to where the input carries
    at least 1 % of its peak power. ValueError naming the argument at fault."""
    u = require_finite_array("input_m", input_m)
    y = require_finite_array("output_m", output_m)
    if u.shape != y.shape:
        raise ValueError(f"input_m and output_m must have one length (one grid), got {u.size} and {y.size}")
    period = require_positive("dt", dt)
    if not np.ptp(u) > 1e-9 * max(float(np.max(np.abs(u))), 1e-3):
        raise ValueError(f"input_m carries no power: it spans {np.ptp(u):.3g} m (is it an excitation?)")
    delay = 0.5 * period if delay_s is None else require_nonnegative("delay_s", delay_s)
    record = u.size * period
    resolution = require_in_range("resolution_hz", resolution_hz, 4.0 / record, 0.5 / period)
    nperseg = int(round(1.0 / (resolution * period)))
    f, puu = signal.welch(u, fs=1.0 / period, window="hann", nperseg=nperseg, noverlap=nperseg // 2)
    _, pyy = signal.welch(y, fs=1.0 / period, window="hann", nperseg=nperseg, noverlap=nperseg // 2)
    _, puy = signal.csd(u, y, fs=1.0 / period, window="hann", nperseg=nperseg, noverlap=nperseg // 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = np.where(puu > 0, puy / puu, np.nan)
        coherence = np.where((puu > 0) & (pyy > 0), np.abs(puy) ** 2 / (puu * pyy), 0.0)
        s2 = -(2.0 * np.pi * f) ** 2
        relative = np.where(f > 0, (h * np.exp(2j * np.pi * f * delay) - 1.0) / s2, np.nan)
    segments = 1 + (u.size - nperseg) // (nperseg - nperseg // 2)
    if band_hz is None:
        excited = f[(puu >= 0.01 * puu.max()) & (f > 0)]
        if excited.size < 2:
            raise ValueError(f"input_m carries power in {excited.size} bin(s) only: give band_hz")
        band = (float(excited.min()), float(excited.max()))
    else:
        band = (require_positive("band_hz[0]", band_hz[0]), require_positive("band_hz[1]", band_hz[1]))
        if not band[0] < band[1]:
            raise ValueError(f"band_hz must satisfy low < high, got {band}")
    return FrequencyResponse(f, h, np.clip(coherence, 0.0, 1.0), relative, float(f[1] - f[0]), int(segments), band)


def _model(params: np.ndarray, s: np.ndarray, count: int) -> np.ndarray:
    """Σ R_i / (s² + 2ζ_iω_i s + ω_i²) + c for params [f_i, ζ_i, Re R_i, Im R_i]*count + [Re c, Im c]."""
    out = np.full(s.shape, params[4 * count] + 1j * params[4 * count + 1])
    for i in range(count):
        f, z, re, im = params[4 * i: 4 * i + 4]
        w = 2.0 * np.pi * f
        out += (re + 1j * im) / (s * s + 2.0 * z * w * s + w * w)
    return out


@dataclass
class _Fit:
    params: np.ndarray
    chi2: float
    cov: np.ndarray | None
    count: int


def _fit(s: np.ndarray, g: np.ndarray, sigma: np.ndarray, start: np.ndarray, count: int, band: tuple[float, float]
         ) -> _Fit | None:
    def residual(p: np.ndarray) -> np.ndarray:
        r = (_model(p, s, count) - g) / sigma
        return np.concatenate([r.real, r.imag])

    lo = [band[0], 1e-4, -np.inf, -np.inf] * count + [-np.inf, -np.inf]
    hi = [band[1], 0.5, np.inf, np.inf] * count + [np.inf, np.inf]
    x0 = np.clip(start, np.array(lo) + 1e-12, np.array(hi) - 1e-12)
    scale = np.array([1.0, 0.01, *(2 * [max(abs(complex(*start[2:4])), 1e-30)])] * count + [1e-6, 1e-6])
    try:
        sol = optimize.least_squares(residual, x0, bounds=(lo, hi), x_scale=scale, method="trf", max_nfev=2000)
    except (ValueError, np.linalg.LinAlgError):
        return None
    chi2 = float(np.sum(sol.fun**2))
    dof = max(sol.fun.size - sol.x.size, 1)
    try:
        cov = np.linalg.pinv(sol.jac.T @ sol.jac) * max(chi2 / dof, 1.0)
    except np.linalg.LinAlgError:
        cov = None
    return _Fit(sol.x, chi2, cov, count)


def _start_for_peak(s: np.ndarray, g: np.ndarray, k: int, zeta: float = 0.02) -> list[float]:
    """Initial f, ζ, R of a mode whose term peaks at bin k with value g[k]: R = g[k]·2jζω²."""
    w = float(np.abs(s[k]))
    r = complex(g[k]) * (2j * zeta * w * w)
    return [w / (2.0 * np.pi), zeta, r.real, r.imag]


def fit_modes(response: FrequencyResponse, *, max_modes: int = MAX_MODES) -> list[ResponseMode]:
    """The modes of G in the band (module docs), strongest first; [] when no bin is coherent."""
    use = response.in_band
    if np.count_nonzero(use) < 8:
        return []
    f = response.frequency_hz[use]
    s = 2j * np.pi * f
    g = response.relative[use]
    sigma = np.maximum(response.relative_sigma[use], 1e-6 * np.max(np.abs(g)))
    band = (float(f[0]), float(f[-1]))
    best: _Fit | None = None
    baseline = float(np.sum(np.abs((g - np.mean(g)) / sigma) ** 2))
    for count in range(1, max_modes + 1):
        left = g if best is None else g - _model(best.params, s, best.count)
        k = int(np.argmax(np.abs(left) / sigma if best is not None else np.abs(left)))
        prior = [] if best is None else list(best.params[: 4 * best.count])
        const = [0.0, 0.0] if best is None else list(best.params[4 * best.count:])
        trial = _fit(s, g, sigma, np.array(prior + _start_for_peak(s, left, k) + const), count, band)
        if trial is None:
            break
        previous = baseline if best is None else best.chi2
        if trial.chi2 > MIN_CHI2_DROP * previous or not _significant(trial, count - 1):
            break
        best = trial
    if best is None:
        return []
    return _merge_close(_modes_of(best, response.resolution_hz), 2.0 * response.resolution_hz)


def _significant(fit: _Fit, i: int) -> bool:
    """The residue of mode i stands out of its uncertainty by 5σ, and its damping is not at a bound."""
    p = fit.params[4 * i: 4 * i + 4]
    if fit.cov is None or not (1e-4 < p[1] < 0.5):
        return False
    var = fit.cov[4 * i + 2, 4 * i + 2] + fit.cov[4 * i + 3, 4 * i + 3]
    return abs(complex(p[2], p[3])) > 5.0 * math.sqrt(max(var, 0.0))


def _modes_of(fit: _Fit, resolution_hz: float) -> list[ResponseMode]:
    """The fitted modes, each with the band f ± max(2σ, resolution): the data cannot place two modes within one bin."""
    out = []
    for i in range(fit.count):
        f, z, re, im = fit.params[4 * i: 4 * i + 4]
        cov = fit.cov if fit.cov is not None else np.full((fit.params.size,) * 2, np.nan)
        sf = math.sqrt(max(cov[4 * i, 4 * i], 0.0))
        sz = math.sqrt(max(cov[4 * i + 1, 4 * i + 1], 0.0))
        w = 2.0 * math.pi * f
        half = max(2.0 * sf, resolution_hz)
        out.append(ResponseMode(float(f), float(z), sf, sz, (float(f - half), float(f + half)),
                                abs(complex(re, im)) / (2.0 * z * w * w)))
    return sorted(out, key=lambda m: -m.peak)


def _merge_close(modes: list[ResponseMode], apart_hz: float) -> list[ResponseMode]:
    """Modes closer than ``apart_hz`` as one (the stronger's values) with a band over both, strongest first."""
    kept: list[ResponseMode] = []
    for mode in modes:
        near = next((k for k in kept if abs(k.frequency_hz - mode.frequency_hz) < apart_hz), None)
        if near is None:
            kept.append(mode)
            continue
        band = (min(near.band_hz[0], mode.band_hz[0]), max(near.band_hz[1], mode.band_hz[1]))
        note = (f"modes at {near.frequency_hz:.3g} and {mode.frequency_hz:.3g} Hz closer than the resolution allows "
                f"({apart_hz:.3g} Hz): one mode, its band covering both")
        kept[kept.index(near)] = ResponseMode(near.frequency_hz, near.damping_ratio, near.frequency_sigma_hz,
                                              near.damping_sigma, band, near.peak, note)
    return kept
