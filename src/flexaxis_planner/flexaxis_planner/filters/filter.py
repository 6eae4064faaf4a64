"""The Filter type: a linear, causal command filter of unit DC gain and finite duration.

Every vibration-cancelling law is a base profile convolved with a filter (ARCHITECTURE.md,
"The one idea"). A filter is its impulse response h(τ) of unit area on [0, duration_s]:

- ``transfer(s)``: F(s) = ∫ h(τ) e^{−sτ} dτ;
- ``ramp_response(n, τ)``: H_n(τ), the n-fold integral of h (H_0 = h, H_1 the step
  response, H_2 the ramp response); the output for a base in the truncated-power basis
  is p0 + Σ c_k H_{m_k+1}(t − t_k) (see ``bases.knots``);
- ``evaluate(profile, t, order)``: that output or one of its derivatives, exactly
  (``prepare(profile)`` precomputes it once for many evaluations).

Derivatives are taken almost everywhere: the Dirac parts of h', h'' (and of h for an
impulse train) are dropped, i.e. the jerk of a shaped bang-bang profile is reported as
the one-sided value 0 between its acceleration steps.

Two residuals of a filter at a true mode (ω, ζ), p = −ζω + jω_d:

- the literature's residual vibration (Singer and Seering; Singhose; Klipper),
  V = e^{−ζω·T_F}|F(p)|/F(0), relative to an unshaped move ending at the filter's end
  T_F (the last impulse): what "each law's residual after its own end" measures; shaper
  designs meet their tolerance in it (``Filter.standard_residual``, ``standard_residual``);
- the filter ratio |F(p)|/F(0), relative to an unshaped move starting at t = 0: the shaped
  move's residual over the unshaped move's with the same base, both measured at the same
  instant (``Filter.residual_ratio``, ``residual_ratio``). The two differ by e^{−ζω·T_F}.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Protocol

import numpy as np

from flexaxis_msgs_py.checks import require_damping, require_frequency
from flexaxis_planner.bases.knots import KnotProfile

__all__ = ["Evaluator", "Filter", "mode_pole", "residual_ratio", "standard_residual"]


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

    def prepare(self, profile: KnotProfile) -> Evaluator:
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

    def residual_ratio(self, frequency_hz: float | np.ndarray, damping_ratio: float = 0.0) -> np.ndarray:
        """The filter ratio |F(−ζω + jω_d)| / F(0) at the true mode(s) (no input checks; arrays in, arrays out)."""
        return np.abs(self.transfer(mode_pole(frequency_hz, damping_ratio))) / abs(self.transfer(0.0))

    def standard_residual(self, frequency_hz: float | np.ndarray, damping_ratio: float = 0.0) -> np.ndarray:
        """The literature's V = e^{−ζω·T_F}|F(p)| / F(0) at the true mode(s), T_F = ``duration_s``."""
        decay = np.exp(-damping_ratio * 2.0 * np.pi * np.asarray(frequency_hz, dtype=float) * self.duration_s)
        return decay * self.residual_ratio(frequency_hz, damping_ratio)


def _checked_residual(filt: Filter | None, measure: str, frequency_hz: float, damping_ratio: float) -> float:
    f = require_frequency("frequency_hz", frequency_hz)
    z = require_damping("damping_ratio", damping_ratio)
    return 1.0 if filt is None else float(getattr(filt, measure)(f, z))


def residual_ratio(filt: Filter | None, frequency_hz: float, damping_ratio: float = 0.0) -> float:
    """V = |F(−ζω + jω_d)| / F(0) of ``filt`` at one true mode, inputs checked (1.0 for ``None``: unshaped)."""
    return _checked_residual(filt, "residual_ratio", frequency_hz, damping_ratio)


def standard_residual(filt: Filter | None, frequency_hz: float, damping_ratio: float = 0.0) -> float:
    """V = e^{−ζω·T_F}|F(p)| / F(0) of ``filt`` at one true mode, inputs checked (1.0 for ``None``: unshaped)."""
    return _checked_residual(filt, "standard_residual", frequency_hz, damping_ratio)
