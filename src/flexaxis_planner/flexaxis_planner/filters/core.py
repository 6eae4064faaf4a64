"""Command filters: impulse trains (input shapers), the box FIR, the damped box, and cascades.

Every vibration-cancelling law is a base profile convolved with one of these filters
(ARCHITECTURE.md, "The one idea"). A filter is described by its impulse response h(τ) of unit area on
[0, duration_s]:

- ``transfer(s)``: F(s) = ∫ h(τ) e^{−sτ} dτ;
- ``ramp_response(n, τ)``: H_n(τ), the n-fold integral of h (H_0 = h, H_1 the step
  response, H_2 the ramp response); the output for a base in the truncated-power basis
  is p0 + Σ c_k H_{m_k+1}(t − t_k) (see ``knots``);
- ``evaluate(profile, t, order)``: that output or one of its derivatives, exactly
  (``prepare(profile)`` precomputes it once for many evaluations).

Derivatives are taken almost everywhere: the Dirac parts of h', h'' (and of h for an
impulse train) are dropped, i.e. the jerk of a shaped bang-bang profile is reported as
the one-sided value 0 between its acceleration steps.

The residual-vibration ratio of any filter at a true mode (ω, ζ) is
V = |F(−ζω + jω_d)| / F(0) (``residual_ratio``).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from collections.abc import Mapping
from typing import Any, Protocol

import numpy as np
from scipy.special import gammainc

from flexaxis_planner.bases.knots import KnotProfile
from flexaxis_planner.machine import Mode
from flexaxis_msgs_py.checks import require_damping, require_frequency, require_positive

__all__ = [
    "Filter",
    "ImpulseShaper",
    "Box",
    "DampedBox",
    "Cascade",
    "identity_filter",
    "residual_ratio",
    "mode_pole",
]


def mode_pole(frequency_hz: float | np.ndarray, damping_ratio: float) -> np.ndarray | complex:
    """Upper pole of a mode: −ζω + jω√(1 − ζ²)."""
    omega = 2.0 * np.pi * np.asarray(frequency_hz, dtype=float)
    return omega * complex(-damping_ratio, math.sqrt(1.0 - damping_ratio**2))


class Evaluator(Protocol):
    """Anything that evaluates a profile: ``derivative(t, order)`` and ``derivatives(t, count)`` (count, len(t))."""

    def derivative(self, t: np.ndarray, order: int = 0) -> np.ndarray: ...

    def derivatives(self, t: np.ndarray, count: int = 4) -> np.ndarray: ...


class Filter(ABC):
    """A linear, causal command filter of unit DC gain and finite duration."""

    name: str = "filter"

    @property
    @abstractmethod
    def duration_s(self) -> float:
        """Length of the impulse response (the time the filter adds to a move)."""

    @abstractmethod
    def transfer(self, s: complex | np.ndarray) -> np.ndarray:
        """F(s)."""

    @property
    @abstractmethod
    def kernel_peak(self) -> float:
        """max h(τ) in 1/s (inf for impulse trains): the output jerk per unit base acceleration step."""

    @property
    def is_positive(self) -> bool:
        """True when h ≥ 0: the output then stays within the base's velocity and acceleration bounds."""
        return True

    @property
    def needs_headroom(self) -> bool:
        """True when the output may exceed the base's limits (negative impulses)."""
        return not self.is_positive

    def shape_knots(self, profile: KnotProfile) -> KnotProfile | None:
        """The filtered profile in the knot basis, or None when it is not piecewise polynomial."""
        return None

    def prepare(self, profile: KnotProfile) -> "Evaluator":
        """An object whose ``derivative(t, order)`` gives the filtered profile (precomputed once)."""
        shaped = self.shape_knots(profile)
        if shaped is None:  # pragma: no cover - filters without knots override prepare
            raise NotImplementedError
        return shaped

    def evaluate(self, profile: KnotProfile, t: np.ndarray, order: int = 0) -> np.ndarray:
        """``order``-th derivative of (h * profile)(t)."""
        return self.prepare(profile).derivative(t, order)

    def ramp_response(self, n: int, tau: np.ndarray) -> np.ndarray:
        """H_n(τ): n-fold integral of h (n = 0 gives h itself, almost everywhere)."""
        unit = KnotProfile(0.0, np.zeros(1), np.array([max(n - 1, 0)]), np.ones(1))
        return self.evaluate(unit, np.asarray(tau, dtype=float), max(0, 1 - n))

    def residual(self, frequency_hz: float | np.ndarray, damping_ratio: float = 0.0) -> np.ndarray:
        """V = |F(−ζω + jω_d)| / F(0) at the true mode(s)."""
        return np.abs(self.transfer(mode_pole(frequency_hz, damping_ratio))) / abs(self.transfer(0.0))


@dataclass(frozen=True, eq=False)
class ImpulseShaper(Filter):
    """F(s) = Σ A_i e^{−s t_i}: an input shaper. Times start at 0 and ascend; amplitudes sum to 1."""

    amplitudes: np.ndarray
    times: np.ndarray
    name: str = "shaper"
    design: Mapping[str, Any] = field(default_factory=dict)  # read-only design record (shared by cached designs)

    def __post_init__(self) -> None:
        a = np.array(self.amplitudes, dtype=float).ravel()
        t = np.array(self.times, dtype=float).ravel()
        if a.size == 0 or a.size != t.size:
            raise ValueError(f"amplitudes and times must be non-empty and of equal length, got {a.size} and {t.size}")
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(t))):
            raise ValueError("amplitudes and times must be finite")
        order = np.argsort(t, kind="stable")
        a, t = a[order], t[order]
        if t[0] < 0:
            raise ValueError(f"impulse times must be >= 0, got {t[0]}")
        total = a.sum()
        if not abs(total - 1.0) < 1e-9:
            raise ValueError(f"amplitudes must sum to 1, got {total}")
        t = t - t[0]
        a.setflags(write=False)
        t.setflags(write=False)
        object.__setattr__(self, "amplitudes", a)
        object.__setattr__(self, "times", t)

    @property
    def duration_s(self) -> float:
        return float(self.times[-1])

    @property
    def kernel_peak(self) -> float:
        return math.inf

    @property
    def is_positive(self) -> bool:
        return bool(np.all(self.amplitudes >= 0))

    def transfer(self, s):
        s = np.asarray(s, dtype=complex)
        return np.exp(-s[..., None] * self.times) @ self.amplitudes

    def shape_knots(self, profile: KnotProfile) -> KnotProfile:
        """Σ A_i p(t − t_i): every knot is copied to each impulse with weight A_i."""
        k = profile.times.size
        times = (profile.times[None, :] + self.times[:, None]).ravel()
        orders = np.tile(profile.orders, self.times.size)
        coefficients = (self.amplitudes[:, None] * profile.coefficients[None, :]).ravel()
        if k == 0:
            return profile
        return KnotProfile.from_arrays(profile.initial, times, orders, coefficients)

    def convolve(self, other: "ImpulseShaper") -> "ImpulseShaper":
        """The cascade of two impulse trains (impulses at equal times merged)."""
        t = (self.times[:, None] + other.times[None, :]).ravel()
        a = (self.amplitudes[:, None] * other.amplitudes[None, :]).ravel()
        rounded = np.round(t, 12)
        uniq, inverse = np.unique(rounded, return_inverse=True)
        merged = np.zeros(uniq.size)
        np.add.at(merged, inverse, a)
        times = np.array([t[inverse == i].mean() for i in range(uniq.size)])
        keep = merged != 0.0
        return ImpulseShaper(merged[keep], times[keep], name=f"{self.name}*{other.name}")


def identity_filter() -> ImpulseShaper:
    """The unshaped command: one unit impulse at 0."""
    return ImpulseShaper(np.ones(1), np.zeros(1), name="none")


def _one_minus_exp_over(z: np.ndarray, width: float) -> np.ndarray:
    """(1 − e^{−zW}) / z, with its limit W at z = 0."""
    z = np.asarray(z, dtype=complex)
    small = np.abs(z * width) < 1e-8
    safe = np.where(small, 1.0, z)
    exact = -np.expm1(-safe * width) / safe
    return np.where(small, width * (1.0 - z * width / 2.0), exact)


@dataclass(frozen=True, eq=False)
class Box(Filter):
    """Unit-area moving average of width W: F(s) = (1 − e^{−sW})/(sW).

    Its zeros are at s = j2πk/W, so W = k/f cancels a mode of frequency f (the jerk law:
    a 7-segment jerk-limited profile is a bang-bang base convolved with this box).
    """

    width_s: float
    name: str = "box"

    def __post_init__(self) -> None:
        object.__setattr__(self, "width_s", require_positive("jerk_time_s", self.width_s))

    @property
    def duration_s(self) -> float:
        return self.width_s

    @property
    def kernel_peak(self) -> float:
        return 1.0 / self.width_s

    def transfer(self, s):
        return _one_minus_exp_over(s, self.width_s) / self.width_s

    def shape_knots(self, profile: KnotProfile) -> KnotProfile:
        """(P(t) − P(t − W))/W with P the antiderivative: each knot of order m becomes two of order m + 1."""
        w = self.width_s
        if profile.times.size == 0:
            return profile
        times = np.concatenate([profile.times, profile.times + w])
        orders = np.concatenate([profile.orders + 1, profile.orders + 1])
        coefficients = np.concatenate([profile.coefficients / w, -profile.coefficients / w])
        return KnotProfile.from_arrays(profile.initial, times, orders, coefficients)


def _exp_remainder(n: int, y: np.ndarray) -> np.ndarray:
    """T_n(y) = n!·Σ_{k≥0} (−y)^k/(n+k)! = ₁F₁(1; n+1; −y), y ≥ 0.

    ∫_0^x e^{−σs}(x − s)^{n−1}/(n−1)! ds = x^n/n!·T_n(σx). Series for y < 2 (no
    cancellation), else the closed form n!(−y)^{−n}[e^{−y} − Σ_{k<n}(−y)^k/k!].
    """
    y = np.asarray(y, dtype=float)
    out = np.empty_like(y)
    small = y < 2.0
    if np.any(small):
        ys = y[small]
        y_max = float(ys.max())
        terms, bound = 0, 1.0
        while bound > 1e-17 and terms < 60:  # term k is at most y_max^k·n!/(n+k)!
            terms += 1
            bound *= y_max / (n + terms)
        series = np.zeros_like(ys)
        for k in range(terms, -1, -1):  # Horner on Σ (−y)^k n!/(n+k)!
            series = 1.0 - ys * series / (n + k + 1)
        out[small] = series
    if not np.all(small):
        yl = y[~small]
        partial = sum((-yl) ** k / math.factorial(k) for k in range(n))
        out[~small] = math.factorial(n) * (np.exp(-yl) - partial) / (-yl) ** n
    return out


@lru_cache(maxsize=256)
def _damped_moments(sigma: float, width: float, height: float) -> np.ndarray:
    """M_i = ∫_0^W τ^i c e^{−στ} dτ, i = 0..11: c·W^{i+1}·Σ_k (−σW)^k/(k!(i+1+k)) for σW < 1,
    else c·σ^{−(i+1)}·i!·P(i+1, σW) (regularised lower incomplete gamma)."""
    y = sigma * width
    i = np.arange(12)
    if y < 1.0:
        series = np.zeros(12)
        term = 1.0
        k = 0
        while abs(term) > 1e-18 and k < 60:
            series += term / (i + 1 + k)
            k += 1
            term *= -y / k
        moments = height * width ** (i + 1) * series
    else:
        fact = np.array([math.factorial(k) for k in i], dtype=float)
        moments = height * fact * gammainc(i + 1, y) / sigma ** (i + 1)
    moments.setflags(write=False)
    return moments


@dataclass(frozen=True, eq=False)
class DampedBox(Filter):
    """h(τ) = c·e^{−στ} on [0, W), c = σ/(1 − e^{−σW}) (unit area).

    F(s) = c(1 − e^{−(s+σ)W})/(s + σ) vanishes at s = −σ + j2πk/W: with σ = ζω and
    W = k/f_d its zeros sit on the damped mode's poles (the damped-jerk law).
    """

    width_s: float
    decay_rate: float
    name: str = "damped_box"

    def __post_init__(self) -> None:
        object.__setattr__(self, "width_s", require_positive("jerk_time_s", self.width_s))
        sigma = float(self.decay_rate)
        if not math.isfinite(sigma) or sigma <= 0:
            raise ValueError(f"decay_rate must be finite and > 0 (use Box for an undamped mode), got {sigma}")
        object.__setattr__(self, "decay_rate", sigma)

    @property
    def duration_s(self) -> float:
        return self.width_s

    @cached_property
    def height(self) -> float:
        """c = σ / (1 − e^{−σW}) = h(0)."""
        return -self.decay_rate / math.expm1(-self.decay_rate * self.width_s)

    @property
    def kernel_peak(self) -> float:
        return self.height

    def transfer(self, s):
        s = np.asarray(s, dtype=complex)
        return self.height * _one_minus_exp_over(s + self.decay_rate, self.width_s)

    @cached_property
    def _moments(self) -> np.ndarray:
        """M_i = ∫_0^W τ^i h(τ) dτ, i = 0..11 (``_damped_moments``)."""
        return _damped_moments(self.decay_rate, self.width_s, self.height)

    def _inside(self, n: int, x: np.ndarray) -> np.ndarray:
        """H_n(x) for 0 ≤ x < W: G_n(x) = c·x^n/n!·T_n(σx) (n ≥ 1), h (n = 0), h' (n = −1)."""
        sigma, c = self.decay_rate, self.height
        if n <= 0:
            return c * np.exp(-sigma * x) * (1.0 if n == 0 else -sigma)
        return c * x**n / math.factorial(n) * _exp_remainder(n, sigma * x)

    @cached_property
    def _tail_coefficients(self) -> list[np.ndarray]:
        """For each n, the coefficients b_j of P_n(x) = Σ_j b_j x^j (b_j = (−1)^i M_i/(i! j!), i = n−1−j)."""
        out = [np.zeros(0)]
        for n in range(1, 12):
            out.append(np.array([(-1) ** (n - 1 - j) * self._moments[n - 1 - j]
                                 / (math.factorial(n - 1 - j) * math.factorial(j)) for j in range(n)]))
        return out

    def _tail_polynomial(self, n: int, x: np.ndarray) -> np.ndarray:
        """P_n(x) = Σ_i (−1)^i M_i/i!·x^{n−1−i}/(n−1−i)!: H_n(x) for x ≥ W (0 for n ≤ 0), by Horner."""
        if n <= 0:
            return np.zeros_like(x)
        b = self._tail_coefficients[n]
        acc = np.full_like(x, b[-1])
        for j in range(n - 2, -1, -1):
            acc *= x
            acc += b[j]
        return acc

    def _h(self, n: int, x: np.ndarray) -> np.ndarray:
        """H_n(x) in closed form (n ≥ −1)."""
        x = np.asarray(x, dtype=float)
        inside = (x >= 0) & (x < self.width_s)
        out = np.where(x >= self.width_s, self._tail_polynomial(n, np.where(x >= 0, x, 0.0)), 0.0)
        out[inside] = self._inside(n, x[inside])
        return out

    def polynomial_part(self, profile: KnotProfile) -> KnotProfile:
        """p0 + Σ c_k P_{m_k+1}(t − t_k) as knots: the output wherever no knot is within the last W."""
        signs = np.array([(-1) ** i / math.factorial(i) for i in range(12)]) * self._moments
        times, orders, coefficients = [], [], []
        for i in range(int(profile.orders.max()) + 1 if profile.orders.size else 0):
            sel = profile.orders >= i
            times.append(profile.times[sel])
            orders.append(profile.orders[sel] - i)
            coefficients.append(profile.coefficients[sel] * signs[i])
        if not times:
            return profile
        return KnotProfile.from_arrays(profile.initial, np.concatenate(times), np.concatenate(orders),
                                       np.concatenate(coefficients))

    def prepare(self, profile: KnotProfile) -> "DampedBoxOutput":
        return DampedBoxOutput(self, profile, self.polynomial_part(profile))

    def _inside_all(self, n_max: int, x: np.ndarray) -> dict[int, np.ndarray]:
        """H_n(x) on 0 ≤ x < W for n = −1..n_max: h', h, G_1 directly, G_{n_max} by ``_exp_remainder``
        and the rest by G_{n−1} = c·x^{n−1}/(n−1)! − σ·G_n (integration by parts)."""
        sigma, c = self.decay_rate, self.height
        e = np.exp(-sigma * x)
        out = {0: c * e, -1: -sigma * c * e}
        if n_max >= 1:
            out[1] = -c * np.expm1(-sigma * x) / sigma
        if n_max >= 2:
            g = c * x**n_max / math.factorial(n_max) * _exp_remainder(n_max, sigma * x)
            out[n_max] = g
            for n in range(n_max, 2, -1):
                g = c * x ** (n - 1) / math.factorial(n - 1) - sigma * g
                out[n - 1] = g
        return out

    def correction(self, profile: KnotProfile, t: np.ndarray, orders: range | list[int]) -> np.ndarray:
        """Σ_k c_k (H_n − P_n)(t − t_k) over the knots less than W in the past (n = m_k + 1 − order).

        Returns shape (len(orders), len(t)).
        """
        out = np.zeros((len(orders), t.size))
        if profile.times.size == 0:
            return out
        # the samples within [t_k, t_k + W) of knot k form one slice of the sorted times
        sorted_t = bool(np.all(t[1:] >= t[:-1]))
        order_t = None if sorted_t else np.argsort(t, kind="stable")
        ts = t if sorted_t else t[order_t]
        lo = np.searchsorted(ts, profile.times, side="left")
        hi = np.searchsorted(ts, profile.times + self.width_s, side="left")
        counts = hi - lo
        if counts.sum() == 0:
            return out
        cols = np.repeat(np.arange(profile.times.size), counts)
        idx = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts) + np.repeat(lo, counts)
        rows = idx if sorted_t else order_t[idx]
        xs = t[rows] - profile.times[cols]
        weights = profile.coefficients[cols]
        knot_orders = profile.orders[cols]
        for m in np.unique(knot_orders):
            sel = knot_orders == m
            x_m, w_m = xs[sel], weights[sel]
            inside = self._inside_all(int(m) + 1 - min(orders), x_m)
            for i, order in enumerate(orders):
                n = int(m) + 1 - order
                if n < -1:
                    continue
                corr = inside[n] - self._tail_polynomial(n, x_m) if n >= 1 else inside[n]
                out[i] += np.bincount(rows[sel], weights=corr * w_m, minlength=t.size)
        return out


@dataclass(frozen=True, eq=False)
class DampedBoxOutput:
    """A profile through a damped box: polynomial part (knots) plus the windowed correction."""

    box: DampedBox
    profile: KnotProfile
    polynomial: KnotProfile

    def derivative(self, t: np.ndarray | float, order: int = 0) -> np.ndarray:
        t_arr = np.asarray(t, dtype=float)
        flat = np.atleast_1d(t_arr).ravel()
        out = np.asarray(self.polynomial.derivative(flat, order), dtype=float) + \
            self.box.correction(self.profile, flat, [order])[0]
        return out.reshape(t_arr.shape) if t_arr.ndim else out[0]

    def derivatives(self, t: np.ndarray, count: int = 4) -> np.ndarray:
        flat = np.atleast_1d(np.asarray(t, dtype=float)).ravel()
        return self.polynomial.derivatives(flat, count) + self.box.correction(self.profile, flat, range(count))


class Cascade(Filter):
    """Series connection of filters: F = Π F_i, h = h_1 * h_2 * ….

    Impulse trains merge into one; boxes map knots to knots; at most one damped box may
    be present (it is applied last, in closed form).
    """

    def __init__(self, filters: list[Filter], name: str | None = None) -> None:
        flat: list[Filter] = []
        for f in filters:
            flat.extend(f.parts if isinstance(f, Cascade) else [f])
        if not flat:
            raise ValueError("a cascade needs at least one filter")
        shapers: list[ImpulseShaper] = []
        boxes: list[Box] = []
        damped: list[DampedBox] = []
        for f in flat:
            if isinstance(f, ImpulseShaper):
                shapers.append(f)
            elif isinstance(f, Box):
                boxes.append(f)
            elif isinstance(f, DampedBox):
                damped.append(f)
            else:
                raise ValueError(f"cannot cascade filter of type {type(f).__name__}")
        if len(damped) > 1:
            raise ValueError("a cascade may hold at most one damped box (one damped-jerk mode); "
                             f"got {len(damped)}")
        shaper = shapers[0] if shapers else identity_filter()
        for other in shapers[1:]:
            shaper = shaper.convolve(other)
        self.parts = flat
        self.shaper = shaper
        self.boxes = boxes
        self.damped = damped[0] if damped else None
        self.name = name or "*".join(f.name for f in flat)

    @property
    def duration_s(self) -> float:
        return float(sum(f.duration_s for f in self.parts))

    @property
    def is_positive(self) -> bool:
        return all(f.is_positive for f in self.parts)

    def transfer(self, s):
        out = np.ones(np.shape(s), dtype=complex)
        for f in self.parts:
            out = out * f.transfer(s)
        return out

    def _knot_stages(self, profile: KnotProfile) -> KnotProfile:
        for box in self.boxes:
            profile = box.shape_knots(profile)
        return self.shaper.shape_knots(profile)

    def shape_knots(self, profile: KnotProfile) -> KnotProfile | None:
        return None if self.damped is not None else self._knot_stages(profile)

    def prepare(self, profile: KnotProfile) -> Evaluator:
        staged = self._knot_stages(profile)
        return staged if self.damped is None else self.damped.prepare(staged)

    @cached_property
    def kernel_peak(self) -> float:
        if not self.boxes and self.damped is None:
            return math.inf
        # h is piecewise smooth and monotone between the shifted corners of its factors:
        # sample densely, corners included.
        corners = [0.0]
        for f in self.parts:
            if isinstance(f, ImpulseShaper):
                corners = [c + t for c in corners for t in f.times]
            else:
                corners = corners + [c + f.duration_s for c in corners]
        grid = np.unique(np.concatenate([np.linspace(0.0, self.duration_s, 4001), np.array(corners)]))
        grid = np.concatenate([grid, np.maximum(grid - 1e-12 * max(self.duration_s, 1.0), 0.0)])
        return float(np.max(self.ramp_response(0, grid)))


def residual_ratio(filt: Filter | None, frequency_hz: float, damping_ratio: float = 0.0) -> float:
    """V = |F(−ζω + jω_d)| / F(0) of ``filt`` at the true mode (1.0 for ``None``: unshaped)."""
    f = require_frequency("frequency_hz", frequency_hz)
    z = require_damping("damping_ratio", damping_ratio)
    if filt is None:
        return 1.0
    return float(filt.residual(f, z))


@lru_cache(maxsize=256)
def box_for_mode(mode: Mode, multiple: int = 1, width_s: float | None = None) -> Box:
    """The jerk-law box: W = k/f (natural frequency) unless ``width_s`` is given (filters are immutable: cached)."""
    return Box(width_s if width_s is not None else multiple / mode.frequency_hz, name="jerk_box")


@lru_cache(maxsize=256)
def damped_box_for_mode(mode: Mode, multiple: int = 1, width_s: float | None = None) -> Filter:
    """The damped-jerk box: W = k/f_d and σ = ζω (a plain box when σW < 1e-12, e.g. ζ = 0)."""
    width = width_s if width_s is not None else multiple / mode.damped_frequency_hz
    if mode.decay_rate * width < 1e-12:  # the kernel is flat to within 1e-12: a plain box
        return Box(width, name="jerk_box")
    return DampedBox(width, mode.decay_rate, name="damped_box")
