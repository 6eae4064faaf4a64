"""Exact residual of a filtered bang-bang law on eq. (1), damped mode included.

With p = −σ + jω_d the mode's upper pole (σ = ζω), the error x_ref − x of eq. (1) after
the reference stops is the free oscillation 2·Re[L(p)·A(p)·e^{pt}/(2jω_d)], because the
mode's residue (ω² + 2ζωp)/(p − p̄) times 1/p² equals −1/(2jω_d). Here A(s) is the
Laplace transform of the reference's acceleration and L(s) = (1 + k_fv s/k_v)/(1 + s/k_v)
the servo factor. Its amplitude at T_f is

    R = |L(p)|·|A(p)|·e^{−σ T_f}/ω_d,

and a law that is a base convolved with a filter F has A(s) = F(s)·A_base(s), where the
bang-bang base (acceleration steps Δa_k at t_k) has A_base(s) = Σ_k Δa_k e^{−s t_k}/s.
With ζ = 0 and L = 1 this is the paper's (4A/ω²)·|sinc|·Ψ of eq. (5) and D·sinc²(πτ/2).
"""

from __future__ import annotations

import numpy as np

from flexaxis_planner.bases import BangBang
from flexaxis_planner.filters import Filter, mode_pole

__all__ = ["servo_factor", "bangbang_acceleration_transform", "law_residual_amplitude", "bangbang_residual_amplitude"]


def servo_factor(s: complex | np.ndarray, kv: float, kfv: float) -> complex | np.ndarray:
    """L(s) = (1 + k_fv s/k_v)/(1 + s/k_v) of eq. (1)."""
    s = np.asarray(s, dtype=complex)
    return (1.0 + kfv * s / kv) / (1.0 + s / kv)


def bangbang_acceleration_transform(base: BangBang, s: complex | np.ndarray) -> np.ndarray:
    """A_base(s) = Σ_k Δa_k e^{−s t_k}/s for the base's acceleration steps."""
    s = np.asarray(s, dtype=complex)
    total = np.zeros(s.shape, dtype=complex)
    for t_k, _, jump in base.knots():
        total = total + jump * np.exp(-s * t_k)
    return total / s


def law_residual_amplitude(base: BangBang, filt: Filter | None, frequency_hz: float | np.ndarray,
                           damping_ratio: float, kv: float, kfv: float) -> np.ndarray:
    """R (m) at T_f = base + filter duration for true mode(s) ``frequency_hz``, ζ = ``damping_ratio``."""
    p = np.asarray(mode_pole(frequency_hz, damping_ratio), dtype=complex)
    transform = bangbang_acceleration_transform(base, p)
    if filt is not None:
        transform = transform * filt.transfer(p) / filt.transfer(0.0)
    duration = base.duration_s + (filt.duration_s if filt is not None else 0.0)
    sigma, wd = -p.real, p.imag
    return np.abs(servo_factor(p, kv, kfv)) * np.abs(transform) * np.exp(-sigma * duration) / wd


def bangbang_residual_amplitude(base: BangBang, frequency_hz: float | np.ndarray, damping_ratio: float,
                                kv: float, kfv: float) -> np.ndarray:
    """R (m) of the unfiltered base at its own T_f."""
    return law_residual_amplitude(base, None, frequency_hz, damping_ratio, kv, kfv)

