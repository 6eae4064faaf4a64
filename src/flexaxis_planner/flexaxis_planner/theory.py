"""Closed forms of the paper (sections 2.1–2.4), corrected where the printed form is wrong.

Notation: ω = 2πf the mode's natural angular frequency, τ = T_f·ω/2π the move duration
in mode periods, D the distance, A the acceleration. The residual vibration of a command
x_ref on an undamped mode (x'' = ω²(x_ref − x)) is the amplitude of the error after the
move, |∫ x_ref''(t) e^{jωt} dt| / ω; "ratio" forms divide it by D.

The servo loop of eq. (1), L(s) = (1 + k_fv s/k_v)/(1 + s/k_v), scales that amplitude
by |L(jω)| (the residue of L·M·X_ref at the mode pole), ``closed_loop_factor``.

Which residual: the closed forms are amplitudes after the law's own end (or those over D),
on an undamped mode. Shaped residuals use the literature's standard
V = e^{−ζω·T_F}|F(p)|/F(0) (``standard_residual``, re-exported: the law read after its own
end against its base after the base's end, as Singer and Seering, Singhose and Klipper define
it and as the shapers are designed). ``residual_ratio`` (re-exported) is the filter ratio
|F(p)|/F(0), the law against its base read at the same instant. At ζ = 0 the two are equal.
"""

from __future__ import annotations

import math

from flexaxis_msgs_py.checks import require_finite, require_frequency, require_nonnegative, require_positive
from flexaxis_planner.bases.bangbang import size_bangbang
from flexaxis_planner.filters import Filter, residual_ratio, standard_residual

__all__ = [
    "residual_ratio",
    "standard_residual",
    "closed_loop_factor",
    "bangbang_residual_ratio",
    "trapezoid_residual_amplitude",
    "jerk_law_residual_ratio",
    "sine_law_residual_ratio",
    "square_sine_residual_ratio",
    "minjerk_residual_ratio",
    "psi",
    "jerk_law_residual_amplitude",
    "jerk_of_law",
    "zv_closed_loop_residual",
    "zvd_closed_loop_residual",
    "shaped_closed_loop_residual",
    "bangbang_cycle_time",
    "zv_cycle_time",
    "zvd_cycle_time",
    "jerk_law_cycle_time",
    "jerk_law_phases",
]


def _omega(frequency_hz: float) -> float:
    return 2.0 * math.pi * require_frequency("frequency_hz", frequency_hz)


def _tau(duration_s: float, frequency_hz: float) -> float:
    return require_positive("duration_s", duration_s) * require_frequency("frequency_hz", frequency_hz)


def closed_loop_factor(frequency_hz: float, kv: float = math.inf, kfv: float = 0.0) -> float:
    """|L(jω)| = √((1 + k_fv²ω²/k_v²)/(1 + ω²/k_v²)), the servo factor of eqs. (1) and (5); 1 for k_v = ∞."""
    w = _omega(frequency_hz)
    kv = require_positive("kv", kv, allow_inf=True)
    kfv = require_nonnegative("kfv", kfv)
    if math.isinf(kv):
        return 1.0
    return math.sqrt((1.0 + (kfv * w / kv) ** 2) / (1.0 + (w / kv) ** 2))


def bangbang_residual_ratio(duration_s: float, frequency_hz: float) -> float:
    """sinc²(πτ/2) (sinc x = sin x/x): the triangular bang-bang in acceleration, T_f = 2√(D/A)."""
    x = math.pi * _tau(duration_s, frequency_hz) / 2.0
    return (math.sin(x) / x) ** 2


def trapezoid_residual_amplitude(acceleration: float, plateau_s: float, coast_s: float, frequency_hz: float) -> float:
    """(4A/ω²)·|sin(ωT₁/2)·sin(ω(T₁+T₂)/2)| in metres: bang-bang with plateau T₁ and coast T₂.

    With T₂ = 0 and D = A·T₁² this is D·sinc²(πτ/2).
    """
    a = require_nonnegative("acceleration", acceleration)
    t1 = require_nonnegative("plateau_s", plateau_s)
    t2 = require_nonnegative("coast_s", coast_s)
    w = _omega(frequency_hz)
    return 4.0 * a / w**2 * abs(math.sin(w * t1 / 2.0) * math.sin(w * (t1 + t2) / 2.0))


def sine_law_residual_ratio(duration_s: float, frequency_hz: float) -> float:
    """Cycloidal (sine-acceleration) law: |sin(πτ) / (πτ(τ² − 1))|, limit ½ at τ = 1.

    Eq. (2) as printed reads sin(πτ/2)/(πτ(τ² − 1)), which diverges at τ = 1 although the
    residual of a finite command is finite there; the argument of the sine is πτ
    (from ∫ a e^{jωt} dt = (e^{jωT} − 1)·Ω·A/(ω² − Ω²), Ω = 2π/T).
    """
    tau = _tau(duration_s, frequency_hz)
    if abs(tau - 1.0) < 1e-9:
        return 0.5
    return abs(math.sin(math.pi * tau) / (math.pi * tau * (tau * tau - 1.0)))


def square_sine_residual_ratio(duration_s: float, frequency_hz: float) -> float:
    """Square-sine law (acceleration ∝ ±sin²(2πt/T), two lobes): 16 sin²(πτ/2) / (π²τ²|τ² − 4|), 0 at τ = 2.

    Not printed in the paper (its eq. (2) sentence names both laws); derived the same way.
    """
    tau = _tau(duration_s, frequency_hz)
    if abs(tau - 2.0) < 1e-9:
        return abs(tau - 2.0) / 4.0  # the double zero of sin² meets the simple zero of τ² − 4
    return 16.0 * math.sin(math.pi * tau / 2.0) ** 2 / (math.pi**2 * tau * tau * abs(tau * tau - 4.0))


def minjerk_residual_ratio(duration_s: float, frequency_hz: float) -> float:
    """Eq. (4), minimum-jerk quintic of eq. (3): (15/(π⁵τ⁵))·|3πτ cos(πτ) + (π²τ² − 3) sin(πτ)|."""
    tau = _tau(duration_s, frequency_hz)
    x = math.pi * tau
    if x < 1e-3:
        return 1.0 - x * x / 14.0  # series: the bracket is −x⁵/15·(1 − x²/14 + …)
    return 15.0 / x**5 * abs(3.0 * x * math.cos(x) + (x * x - 3.0) * math.sin(x))


def psi(jerk_time_s: float, accel_time_s: float, cruise_time_s: float, frequency_hz: float) -> float:
    """Ψ(T_j, T_a, T_v) = |sin((T_a + T_j)ω/2)·sin((T_a + 2T_j + T_v)ω/2)| of eq. (5)."""
    w = _omega(frequency_hz)
    tj, ta, tv = (require_nonnegative(n, v) for n, v in
                  (("jerk_time_s", jerk_time_s), ("accel_time_s", accel_time_s), ("cruise_time_s", cruise_time_s)))
    return abs(math.sin((ta + tj) * w / 2.0) * math.sin((ta + 2.0 * tj + tv) * w / 2.0))


def jerk_law_residual_amplitude(acceleration: float, jerk_time_s: float, accel_time_s: float, cruise_time_s: float,
                                frequency_hz: float, kv: float = math.inf, kfv: float = 0.0) -> float:
    """Eq. (5): (4A/ω²)·|L(jω)|·|sinc(T_jω/2)|·Ψ(T_j, T_a, T_v), in metres.

    The 7-segment law is the bang-bang base (plateau T_a + T_j, coast T_v + T_j) times the
    box, hence the base's Ψ form times |sinc(ωT_j/2)|. The paper writes the left side as
    max|ε/x̄_ref|, but the right side is an amplitude in metres (4A/ω²): it is max|ε|.
    """
    a = require_nonnegative("acceleration", acceleration)
    w = _omega(frequency_hz)
    tj = require_positive("jerk_time_s", jerk_time_s)
    x = w * tj / 2.0
    return (4.0 * a / w**2 * closed_loop_factor(frequency_hz, kv, kfv) * abs(math.sin(x) / x)
            * psi(tj, accel_time_s, cruise_time_s, frequency_hz))


def jerk_law_residual_ratio(distance: float, max_velocity: float, max_acceleration: float, jerk_time_s: float,
                            frequency_hz: float) -> float:
    """Eq. (5) over the time-optimal bang-bang's residual on the same move (k_v = ∞): the jerk law with jerk
    phases T_j against the trapezoid of the same limits."""
    ta, tv, acc = jerk_law_phases(distance, max_velocity, max_acceleration, jerk_time_s)
    bb = size_bangbang(distance, max_velocity, max_acceleration)
    unshaped = trapezoid_residual_amplitude(bb.acceleration, bb.plateau_s, bb.coast_s, frequency_hz)
    return jerk_law_residual_amplitude(acc, jerk_time_s, ta, tv, frequency_hz) / unshaped


def jerk_of_law(acceleration: float, jerk_time_s: float) -> float:
    """J = A/T_j; tuned T_j = 2π/ω gives J = A·ω/2π.

    Eq. (6) prints J = (2π/ω)·A_m, which is not a jerk (m/s² · s); the correct form is
    J = A_m/T_j = A_m·ω/2π.
    """
    return require_nonnegative("acceleration", acceleration) / require_positive("jerk_time_s", jerk_time_s)


def shaped_closed_loop_residual(filt: Filter, unshaped_amplitude: float, frequency_hz: float,
                                damping_ratio: float = 0.0, kv: float = math.inf, kfv: float = 0.0) -> float:
    """Residual after any filter in the loop of eq. (1), after the shaped law's end: A·V(f, ζ)·|L(jω)|.

    ``unshaped_amplitude`` A is what the same base leaves on the bare mode after its own end
    (e.g. ``trapezoid_residual_amplitude``); V = e^{−ζω·T_F}|F(p)|/F(0) is the standard residual.
    """
    return (require_nonnegative("unshaped_amplitude", unshaped_amplitude) * standard_residual(filt, frequency_hz, damping_ratio)
            * closed_loop_factor(frequency_hz, kv, kfv))


def zv_closed_loop_residual(unshaped_amplitude: float, frequency_hz: float, design_frequency_hz: float,
                            kv: float = math.inf, kfv: float = 0.0) -> float:
    """ZV in closed loop: A·|1 + e^{−jπω/ω₁}|/2·|L(jω)|, ω₁ the design frequency.

    For k_fv = 0 (T = 1/k_v) this equals the paper's printed
    A/(2 + 2T²ω²)·√((1 + cos φ − Tω sin φ)² + (Tω + Tω cos φ + sin φ)²), φ = πω/ω₁,
    which is |(1 + e^{jφ})(1 + jTω)|·A/(2(1 + T²ω²)). The paper calls ω₁ = 2π/T₁; the
    formula holds with ω₁ the design frequency (T₁ = π/ω₁, the second impulse).
    """
    phi = math.pi * require_frequency("frequency_hz", frequency_hz) / require_frequency("design_frequency_hz",
                                                                                      design_frequency_hz)
    return (require_nonnegative("unshaped_amplitude", unshaped_amplitude) * abs(math.cos(phi / 2.0))
            * closed_loop_factor(frequency_hz, kv, kfv))


def zvd_closed_loop_residual(unshaped_amplitude: float, frequency_hz: float, design_frequency_hz: float,
                             kv: float = math.inf, kfv: float = 0.0) -> float:
    """ZVD in closed loop: A·(1 + cos φ)/2·|L(jω)|, φ = πω/ω₁.

    The paper's printed ZVD expression, (1 + cos φ)·√((Tω + sin φ)² + (1 + Tω sin φ)²)·A/(2 + 2T²ω²)
    once factored, does not reduce to this: |ZVD(jω)| = |(1 + e^{−jφ})/2|² = (1 + cos φ)/2
    and the loop only contributes the factor 1/√(1 + T²ω²). Both vanish at φ = π.
    """
    phi = math.pi * require_frequency("frequency_hz", frequency_hz) / require_frequency("design_frequency_hz",
                                                                                      design_frequency_hz)
    return (require_nonnegative("unshaped_amplitude", unshaped_amplitude) * (1.0 + math.cos(phi)) / 2.0
            * closed_loop_factor(frequency_hz, kv, kfv))


def bangbang_cycle_time(distance: float, max_acceleration: float, max_velocity: float = math.inf) -> float:
    """T = 2√(D/A) (triangular), or D/v + v/A when v_max is reached (√(DA) > v_max)."""
    d = abs(require_finite("distance", distance))
    a = require_positive("max_acceleration", max_acceleration)
    v = require_positive("max_velocity", max_velocity, allow_inf=True)
    if math.sqrt(d * a) <= v:
        return 2.0 * math.sqrt(d / a)
    return d / v + v / a


def zv_cycle_time(distance: float, max_acceleration: float, frequency_hz: float, damping_ratio: float = 0.0) -> float:
    """T_f = 2√(D/A) + T_d/2 (ZV adds half a damped period), for a base below v_max.

    The paper prints T_f = ½(√(16D/A) − T₁) = 2√(D/A) − T₁/2: the shaper's duration is
    subtracted and halved; a convolution can only add its full duration.
    """
    wd = _omega(frequency_hz) * math.sqrt(1.0 - damping_ratio**2)
    return bangbang_cycle_time(distance, max_acceleration) + math.pi / wd


def zvd_cycle_time(distance: float, max_acceleration: float, frequency_hz: float, damping_ratio: float = 0.0) -> float:
    """T_f = 2√(D/A) + T_d (ZVD adds one damped period), for a base below v_max.

    The paper prints ½(√(16D/A) + T₁) = 2√(D/A) + T₁/2, a quarter of the true addition
    if T₁ is the half period (the second impulse time).
    """
    wd = _omega(frequency_hz) * math.sqrt(1.0 - damping_ratio**2)
    return bangbang_cycle_time(distance, max_acceleration) + 2.0 * math.pi / wd


def jerk_law_cycle_time(jerk_time_s: float, accel_time_s: float, cruise_time_s: float) -> float:
    """T_f = 4T_j + 2T_a + T_v (Fig. 3)."""
    return (4.0 * require_nonnegative("jerk_time_s", jerk_time_s) + 2.0 * require_nonnegative("accel_time_s", accel_time_s)
            + require_nonnegative("cruise_time_s", cruise_time_s))


def jerk_law_phases(distance: float, max_velocity: float, max_acceleration: float,
                    jerk_time_s: float) -> tuple[float, float, float]:
    """(T_a, T_v, A) of the shortest jerk law with jerk phases T_j (see :mod:`flexaxis_planner.bases.bangbang`)."""
    tj = require_positive("jerk_time_s", jerk_time_s)
    base = size_bangbang(require_finite("distance", distance), require_positive("max_velocity", max_velocity),
                         require_positive("max_acceleration", max_acceleration), tj)
    return max(base.plateau_s - tj, 0.0), max(base.coast_s - tj, 0.0), base.acceleration

