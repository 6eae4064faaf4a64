"""The excitation move: a linear swept sine of one joint around where it stands, from rest to rest.

    p(t) = c + X · w(t) · sin φ(t),   φ(t) = 2π (f₀ t + (f₁ − f₀) t² / (2T)),   0 ≤ t ≤ T

The instantaneous frequency φ'(t)/2π runs linearly from f₀ to f₁ over the duration T.
The envelope w rises over the first ``envelope_s`` T_e and falls over the last by the
quintic smoothstep s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ (the minimum-jerk shape: s, s', s'' vanish
at both ends), and is 1 between. So p, v and a are zero at t = 0 and t = T and
continuous everywhere; the jerk stays bounded (it steps to zero at T unless sin φ(T) = 0).

The amplitude X is the largest the joint allows: by Leibniz, |p⁽ⁿ⁾| ≤ X Σ_k C(n, k)
|w⁽ᵏ⁾|_max |g⁽ⁿ⁻ᵏ⁾|_max with g = sin φ, |g'| ≤ ω, |g''| ≤ |α| + ω², |g'''| ≤ 3|α|ω + ω³
(ω the largest angular frequency, α = 2π(f₁ − f₀)/T) and |s'| ≤ 15/8, |s''| ≤ 10/√3,
|s'''| ≤ 60; X is the smallest of v_max/B₁, a_max/B₂, j_max/B₃ (if a jerk limit is
given) and the room to the nearer end of the stroke. A requested ``amplitude_m`` above
that is refused, as is an amplitude below ``min_amplitude_m``, an end frequency above
``nyquist_fraction`` of the sampling's Nyquist frequency, and a duration too short for
the envelope's rise and fall.

The profile answers ``derivative(t, order)`` and ``derivatives(t, count)`` like every base
(``KnotProfile``, ``plans.Followed``); ``sample(dt)`` gives the servo-rate arrays, and
``sweep_motion`` the unfiltered ``Motion`` of every joint (the others held where they stand)
that a streamer samples like any law's. Its ``base_kind`` is ``"sweep"``: no base kind of
``plans`` replans it yet (a preemption has to stop it first).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flexaxis_msgs_py.checks import require_in_range, require_int, require_nonnegative, require_positive
from flexaxis_planner.bases.knots import KnotProfile
from flexaxis_planner.machine import Limits
from flexaxis_planner.motion import JointPlan, Motion

__all__ = ["SweepProfile", "SampledSweep", "plan_sweep", "sweep_motion", "sweep_derivative_bounds", "ENVELOPE_PEAKS"]

# max over [0, 1] of |s^(k)| for the quintic smoothstep s = 10τ³ − 15τ⁴ + 6τ⁵, k = 0..3:
# s' = 30τ²(1−τ)² peaks at τ = 1/2; s'' = 60τ(1−τ)(1−2τ) at τ = (3 ± √3)/6; s''' = 60 − 360τ + 360τ² at τ = 0, 1.
ENVELOPE_PEAKS = (1.0, 15.0 / 8.0, 10.0 / math.sqrt(3.0), 60.0)


def _smoothstep(tau: np.ndarray, order: int) -> np.ndarray:
    """s^(order)(τ) of the quintic smoothstep, τ in [0, 1]."""
    if order == 0:
        return tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
    if order == 1:
        return 30.0 * tau**2 * (1.0 - tau) ** 2
    if order == 2:
        return 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau)
    if order == 3:
        return 60.0 - 360.0 * tau + 360.0 * tau**2
    return np.zeros_like(tau)


def sweep_derivative_bounds(start_hz: float, end_hz: float, duration_s: float, envelope_s: float) -> np.ndarray:
    """B_n with |p^(n) − c| ≤ X·B_n, n = 0..3, from the Leibniz bound in the module docstring."""
    omega = 2.0 * math.pi * max(start_hz, end_hz)
    alpha = abs(2.0 * math.pi * (end_hz - start_hz) / duration_s)
    g = (1.0, omega, alpha + omega**2, 3.0 * alpha * omega + omega**3)
    w = [ENVELOPE_PEAKS[k] / envelope_s**k for k in range(4)]
    return np.array([sum(math.comb(n, k) * w[k] * g[n - k] for k in range(n + 1)) for n in range(4)])


@dataclass(frozen=True)
class SampledSweep:
    """The sweep on the servo grid: times t (s) and position p (m), velocity v, acceleration a, jerk j."""

    t: np.ndarray
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    j: np.ndarray


@dataclass(frozen=True)
class SweepProfile:
    """p(t) = center_m + amplitude_m · w(t) · sin φ(t) on [0, duration_s], center_m outside (see the module)."""

    center_m: float
    amplitude_m: float
    start_hz: float
    end_hz: float
    duration_s: float
    envelope_s: float

    @property
    def initial(self) -> float:
        """The position before the move (a base's p(0))."""
        return self.center_m

    @property
    def end_time(self) -> float:
        """The instant the joint is back at rest where it started."""
        return self.duration_s

    def frequency_hz(self, t: np.ndarray | float) -> np.ndarray:
        """The sweep law: the instantaneous frequency φ'(t)/2π (Hz)."""
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration_s)
        return self.start_hz + (self.end_hz - self.start_hz) * t / self.duration_s

    def phase(self, t: np.ndarray | float) -> np.ndarray:
        """φ(t) (rad)."""
        t = np.asarray(t, dtype=float)
        return 2.0 * math.pi * (self.start_hz * t + 0.5 * (self.end_hz - self.start_hz) * t**2 / self.duration_s)

    def envelope(self, t: np.ndarray | float, order: int = 0) -> np.ndarray:
        """w^(order)(t): zero outside [0, T], the smoothstep over each ramp, 1 between."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        te, total = self.envelope_s, self.duration_s
        out = np.zeros_like(t)
        rise = (t >= 0.0) & (t < te)
        fall = (t > total - te) & (t <= total)
        flat = (t >= te) & (t <= total - te)
        out[rise] = _smoothstep(t[rise] / te, order) / te**order
        out[fall] = (-1.0) ** order * _smoothstep((total - t[fall]) / te, order) / te**order
        if order == 0:
            out[flat] = 1.0
        return out

    def _carrier(self, t: np.ndarray, order: int) -> np.ndarray:
        """g^(order)(t) for g = sin φ (linear sweep: φ''' = 0)."""
        phi = self.phase(t)
        omega = 2.0 * math.pi * self.frequency_hz(t)
        alpha = 2.0 * math.pi * (self.end_hz - self.start_hz) / self.duration_s
        s, c = np.sin(phi), np.cos(phi)
        if order == 0:
            return s
        if order == 1:
            return omega * c
        if order == 2:
            return alpha * c - omega**2 * s
        if order == 3:
            return -3.0 * alpha * omega * s - omega**3 * c
        raise ValueError(f"order must be in [0, 3], got {order}")

    def derivative(self, t: np.ndarray | float, order: int = 0) -> np.ndarray:
        """The order-th derivative (order 0..3) at t, by Leibniz's rule on w · sin φ."""
        scalar = np.ndim(t) == 0
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.zeros_like(tt)
        for k in range(order + 1):
            out += math.comb(order, k) * self.envelope(tt, k) * self._carrier(tt, order - k)
        out *= self.amplitude_m
        if order == 0:
            out += self.center_m
        return out[0] if scalar else out.reshape(np.shape(t))

    def derivatives(self, t: np.ndarray, count: int = 4) -> np.ndarray:
        """Derivatives 0..count−1 at t, shape (count, len(t))."""
        flat = np.atleast_1d(np.asarray(t, dtype=float)).ravel()
        return np.stack([self.derivative(flat, r) for r in range(count)])

    def sample(self, dt: float) -> SampledSweep:
        """The servo-rate samples k·dt, k = 0 .. ceil(T/dt): the last at rest."""
        period = require_positive("dt", dt)
        n = int(math.ceil(self.duration_s / period - 1e-9)) + 1
        t = np.arange(n) * period
        p, v, a, j = self.derivatives(t, 4)
        return SampledSweep(t, p, v, a, j)


def plan_sweep(
    position_m: float,
    min_position_m: float,
    max_position_m: float,
    max_velocity: float,
    max_acceleration: float,
    dt: float,
    start_frequency_hz: float,
    end_frequency_hz: float,
    duration_s: float,
    *,
    max_jerk: float | None = None,
    envelope_s: float | None = None,
    amplitude_m: float | None = None,
    min_amplitude_m: float = 1e-6,
    nyquist_fraction: float = 0.5,
) -> SweepProfile:
    """The swept sine of one joint standing at ``position_m``; ValueError naming the parameter at fault.

    ``envelope_s`` defaults to two periods of the lower frequency; ``amplitude_m`` to the largest the limits and the stroke allow.
    """
    period = require_positive("dt", dt)
    nyquist = 0.5 / period
    fraction = require_in_range("nyquist_fraction", nyquist_fraction, 0.0, 1.0, low_inclusive=False)
    f_top = fraction * nyquist
    f0 = require_in_range("start_frequency_hz", start_frequency_hz, 0.0, f_top, low_inclusive=False)
    f1 = require_in_range("end_frequency_hz", end_frequency_hz, 0.0, f_top, low_inclusive=False)
    total = require_positive("duration_s", duration_s)
    te = 2.0 / min(f0, f1) if envelope_s is None else require_positive("envelope_s", envelope_s)
    if total < 2.0 * te:
        raise ValueError(f"duration_s must be >= {2.0 * te:g} s (twice envelope_s = {te:g} s: "
                         f"the envelope's rise and fall), got {total:g}")
    if te < 2.0 * period:
        raise ValueError(f"envelope_s must be >= {2.0 * period:g} s (two servo periods), got {te:g}")
    low = require_in_range("min_position_m", min_position_m, -math.inf, math.inf)
    high = require_in_range("max_position_m", max_position_m, -math.inf, math.inf)
    centre = require_in_range("position_m", position_m, low, high)
    bounds = sweep_derivative_bounds(f0, f1, total, te)
    caps = {
        "the stroke": min(centre - low, high - centre),
        "max_velocity": require_positive("max_velocity", max_velocity) / bounds[1],
        "max_acceleration": require_positive("max_acceleration", max_acceleration) / bounds[2],
    }
    if max_jerk is not None and math.isfinite(max_jerk):
        caps["max_jerk"] = require_positive("max_jerk", max_jerk) / bounds[3]
    binding = min(caps, key=caps.get)
    largest = caps[binding]
    floor = require_nonnegative("min_amplitude_m", min_amplitude_m)
    if largest < floor or largest <= 0.0:
        raise ValueError(
            f"the sweep cannot fit: {binding} allows an amplitude of {largest:.3g} m at position_m = {centre:g} "
            f"(stroke [{low:g}, {high:g}] m, {f0:g}-{f1:g} Hz), below min_amplitude_m = {floor:g} m"
        )
    if amplitude_m is None:
        amplitude = largest
    else:
        amplitude = require_in_range("amplitude_m", amplitude_m, max(floor, 0.0), largest, low_inclusive=False)
    return SweepProfile(centre, amplitude, f0, f1, total, te)


def sweep_motion(profile: SweepProfile, positions: np.ndarray, joint: int, limits: list[Limits]) -> Motion:
    """The sweep of joint ``joint`` as an unfiltered one-move ``Motion`` of every joint, the others held at
    ``positions``; starts and ends where it stands."""
    start = np.array(positions, dtype=float)
    index = require_int("joint", joint, 0, start.size - 1)
    if start[index] != profile.center_m:
        raise ValueError(f"positions[{index}] must be the sweep's centre {profile.center_m:g} m, got {start[index]:g}")
    held = [JointPlan(KnotProfile.build(float(p), [])) for p in start]
    held[index] = JointPlan(profile)
    return Motion("sweep", start, start.copy(), profile.duration_s, list(limits), held, base_kind="sweep",
                  base_duration_s=profile.duration_s,
                  metadata={"sweep": {"joint": index, "start_frequency_hz": profile.start_hz,
                                      "end_frequency_hz": profile.end_hz, "amplitude_m": profile.amplitude_m,
                                      "envelope_s": profile.envelope_s}})
