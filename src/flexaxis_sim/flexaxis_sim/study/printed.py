"""The paper's formulas exactly as printed, kept to show where they differ from simulation.

The corrected forms live in ``flexaxis_planner.theory``; these are only compared, never used
to design a law.
"""

from __future__ import annotations

import math

__all__ = ["printed_sine_law_ratio", "printed_zv_ratio", "printed_zvd_ratio", "printed_zv_cycle_time",
           "printed_zvd_cycle_time", "printed_optimal_jerk", "paper_impulse_delay_s"]


def printed_sine_law_ratio(tau: float) -> float:
    """Eq. (2) as printed: |sin(πτ/2)/(πτ(τ² − 1))| (infinite at τ = 1)."""
    if tau == 1.0:
        return math.inf
    return abs(math.sin(math.pi * tau / 2.0) / (math.pi * tau * (tau * tau - 1.0)))


def _phi_and_t_omega(frequency_hz: float, design_frequency_hz: float, kv: float) -> tuple[float, float]:
    """φ = πω/ω₁ and Tω with T = 1/k_v (section 2.4)."""
    return math.pi * frequency_hz / design_frequency_hz, 2.0 * math.pi * frequency_hz / kv


def printed_zv_ratio(frequency_hz: float, design_frequency_hz: float, kv: float) -> float:
    """Section 2.4, ZV: the printed max|ε/x̄| divided by the unshaped closed-loop residual A·|L(jω)| (k_fv = 0).

    Printed: A/(2 + 2T²ω²)·√((1 + cos φ − Tω sin φ)² + (Tω + Tω cos φ + sin φ)²).
    """
    phi, tw = _phi_and_t_omega(frequency_hz, design_frequency_hz, kv)
    c, s = math.cos(phi), math.sin(phi)
    printed = math.hypot(1.0 + c - tw * s, tw + tw * c + s) / (2.0 + 2.0 * tw * tw)
    return printed * math.sqrt(1.0 + tw * tw)


def printed_zvd_ratio(frequency_hz: float, design_frequency_hz: float, kv: float) -> float:
    """Section 2.4, ZVD, normalised like ``printed_zv_ratio``.

    Printed: A/(2 + 2T²ω²)·√((Tω + Tω cos φ + cos φ sin φ + sin φ)² + (1 + cos φ + Tω sin φ + Tω cos φ sin φ)²).
    """
    phi, tw = _phi_and_t_omega(frequency_hz, design_frequency_hz, kv)
    c, s = math.cos(phi), math.sin(phi)
    printed = math.hypot(tw + tw * c + c * s + s, 1.0 + c + tw * s + tw * c * s) / (2.0 + 2.0 * tw * tw)
    return printed * math.sqrt(1.0 + tw * tw)


def paper_impulse_delay_s(frequency_hz: float, damping_ratio: float) -> float:
    """T₁ = π/(ω√(1 − ζ²)), the second impulse of the paper's ZVD matrix (half a damped period)."""
    return math.pi / (2.0 * math.pi * frequency_hz * math.sqrt(1.0 - damping_ratio**2))


def printed_zv_cycle_time(distance: float, acceleration: float, frequency_hz: float, damping_ratio: float,
                          impulse_delay_s: float | None = None) -> float:
    """T_f = ½(√(16x̄/A) − T₁) as printed for ZV (T₁ = half a damped period unless ``impulse_delay_s``)."""
    t1 = paper_impulse_delay_s(frequency_hz, damping_ratio) if impulse_delay_s is None else impulse_delay_s
    return 0.5 * (math.sqrt(16.0 * distance / acceleration) - t1)


def printed_zvd_cycle_time(distance: float, acceleration: float, frequency_hz: float, damping_ratio: float,
                           impulse_delay_s: float | None = None) -> float:
    """T_f = ½(√(16x̄/A) + T₁) as printed for ZVD (T₁ = half a damped period unless ``impulse_delay_s``)."""
    t1 = paper_impulse_delay_s(frequency_hz, damping_ratio) if impulse_delay_s is None else impulse_delay_s
    return 0.5 * (math.sqrt(16.0 * distance / acceleration) + t1)


def printed_optimal_jerk(acceleration: float, frequency_hz: float) -> float:
    """Eq. (6) as printed, J = (2π/ω)·A_m (its unit is m/s, not m/s³)."""
    return acceleration / frequency_hz
