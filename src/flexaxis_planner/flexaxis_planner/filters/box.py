"""The box FIR and the damped box: the filters of the jerk and damped-jerk laws.

- ``Box``: h = 1/W on [0, W), F(s) = (1 − e^{−sW})/(sW), zeros at s = j2πk/W; a
  bang-bang base through it is the 7-segment jerk-limited law (eq. (5)'s sinc);
- ``DampedBox``: h = c·e^{−στ} on [0, W), zeros at s = −σ + j2πk/W, i.e. on a damped
  mode's poles for σ = ζω, W = k/f_d; its output is a knot profile plus a closed-form
  correction within W of each knot (``DampedBoxOutput``);
- ``box_for_mode``, ``damped_box_for_mode``: the two tuned to a ``Mode``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np
from scipy.special import gammainc

from flexaxis_msgs_py.checks import require_positive
from flexaxis_planner.bases.knots import KnotProfile
from flexaxis_planner.filters.filter import Filter
from flexaxis_planner.machine import Mode

__all__ = ["Box", "DampedBox", "DampedBoxOutput", "box_for_mode", "damped_box_for_mode"]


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

    def transfer(self, s: complex | np.ndarray) -> np.ndarray:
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

    def transfer(self, s: complex | np.ndarray) -> np.ndarray:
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
