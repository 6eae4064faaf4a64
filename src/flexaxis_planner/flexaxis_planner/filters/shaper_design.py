"""Numerical shaper designs: damped EI family, damped UM-ZV, and SI (specified insensitivity).

All designs work in normalised time (design natural frequency ω = 1 rad/s) and are
cached; ``shapers`` scales the times by 1/ω.

The residual at the true mode λω (same ζ) is the literature's (Singer and Seering;
Singhose; Klipper) V(λ) = e^{−ζλ t_N}·|F(p(λ))| with p(λ) = λ(−ζ + j√(1 − ζ²)),
F(s) = Σ A_i e^{−s t_i} and t_N the last impulse: the residual relative to an unshaped
impulse at t_N, i.e. after the shaper's own end. (``Filter.residual_ratio`` is the other
ratio, |F(p)|/F(0), relative to an impulse at t = 0.)
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy.optimize import linprog, root

__all__ = ["ei_family", "ei_family_undamped", "um_zv_times", "specified_insensitivity", "residual_curve"]


def _pole(lam: np.ndarray | float, zeta: float) -> np.ndarray:
    return np.asarray(lam, dtype=float) * complex(-zeta, math.sqrt(1.0 - zeta * zeta))


def residual_curve(amplitudes: np.ndarray, times: np.ndarray, lam: np.ndarray, zeta: float) -> np.ndarray:
    """V(λ) = e^{−ζλ t_N}|F(p(λ))| for impulses given in normalised time (t_N = the last time)."""
    p = _pole(lam, zeta)
    t_last = float(np.max(times)) if np.size(times) else 0.0
    return np.abs(np.exp(-np.multiply.outer(p, np.asarray(times) - t_last)) @ amplitudes)


def ei_family_undamped(humps: int, tolerance: float) -> tuple[np.ndarray, np.ndarray]:
    """Closed forms for ζ = 0 (Singhose): EI, 2-hump EI, 3-hump EI; times in units of the period T.

    - EI: A = [(1+V)/4, (1−V)/2, (1+V)/4], t = [0, ½, 1]·T;
    - 2-hump: X = (V²(√(1−V²)+1))^{1/3}, A₁ = (3X² + 2X + 3V²)/(16X), A = [A₁, ½−A₁, ½−A₁, A₁], t = [0, ½, 1, 3/2]·T;
    - 3-hump: A₁ = (1 + 3V + 2√(2(V+1)V))/16, A₂ = (1−V)/4, A₃ = 1 − 2(A₁+A₂), t = [0, …, 2]·T.
    """
    v = tolerance
    if humps == 1:
        a = np.array([(1 + v) / 4, (1 - v) / 2, (1 + v) / 4])
    elif humps == 2:
        x = (v * v * (math.sqrt(1 - v * v) + 1)) ** (1.0 / 3.0)
        a1 = (3 * x * x + 2 * x + 3 * v * v) / (16 * x)
        a = np.array([a1, 0.5 - a1, 0.5 - a1, a1])
    elif humps == 3:
        a1 = (1 + 3 * v + 2 * math.sqrt(2 * (v + 1) * v)) / 16
        a2 = (1 - v) / 4
        a = np.array([a1, a2, 1 - 2 * (a1 + a2), a2, a1])
    else:
        raise ValueError(f"humps must be 1, 2 or 3, got {humps}")
    return a, 0.5 * np.arange(a.size)


EI_MIN_TOLERANCE = 1e-7
"""Smallest EI tolerance whose damped design this module resolves (its residual's zeros merge below)."""


def _extrema(a: np.ndarray, t: np.ndarray, zeta: float, humps: int) -> tuple[np.ndarray, np.ndarray]:
    """Zero and hump frequencies (λ) of a shaper's residual curve near λ = 1."""
    lam = np.linspace(0.05, 1.95, 20001)
    v = residual_curve(a, t, lam, zeta)
    interior = np.arange(1, lam.size - 1)
    minima = interior[(v[interior] <= v[interior - 1]) & (v[interior] <= v[interior + 1])]
    maxima = interior[(v[interior] >= v[interior - 1]) & (v[interior] >= v[interior + 1])]
    zeros = lam[minima][np.argsort(np.abs(lam[minima] - 1.0))[: humps + 1]]
    zeros.sort()
    inside = maxima[(lam[maxima] > zeros[0]) & (lam[maxima] < zeros[-1])]
    return zeros, np.sort(lam[inside])


def _ei_equations(x: np.ndarray, m: int, humps: int, tolerance: float, zeta: float) -> np.ndarray:
    a = x[:m]
    t = np.concatenate([[0.0], x[m:2 * m - 1]])
    rest = x[2 * m - 1:]
    n_zero_free = humps + 1 - (1 if humps % 2 == 0 else 0)
    zeros = rest[:n_zero_free]
    hump_freqs = rest[n_zero_free:]
    if humps % 2 == 0:
        zeros = np.insert(zeros, n_zero_free // 2, 1.0)
    else:
        hump_freqs = np.insert(hump_freqs, (humps - 1) // 2, 1.0)
    dp = complex(-zeta, math.sqrt(1.0 - zeta * zeta))
    eqs = [a.sum() - 1.0]
    for lam in zeros:
        f = np.exp(-_pole(lam, zeta) * t) @ a
        eqs += [f.real, f.imag]
    for lam in hump_freqs:  # V = |Σ A_i e^{−p(t_i − t_N)}| equal to the tolerance, dV/dλ = 0
        e = np.exp(-_pole(lam, zeta) * (t - t[-1]))
        f = e @ a
        df = (e * (-dp * (t - t[-1]))) @ a
        eqs += [abs(f) ** 2 - tolerance**2, 2.0 * (np.conj(f) * df).real]
    return np.array(eqs)


def _solve_ei(x0: np.ndarray, m: int, humps: int, tolerance: float, zeta: float) -> np.ndarray | None:
    with np.errstate(all="ignore"):  # the solver may probe far-off points; failures are detected below
        sol = root(_ei_equations, x0, args=(m, humps, tolerance, zeta), method="hybr", tol=1e-14)
        if not np.all(np.isfinite(sol.x)):
            return None
        residual = _ei_equations(sol.x, m, humps, tolerance, zeta)
    if not np.all(np.isfinite(residual)) or np.max(np.abs(residual)) > 1e-10:
        return None
    t = np.concatenate([[0.0], sol.x[m:2 * m - 1]])
    if np.any(np.diff(t) <= 0):
        return None
    return sol.x


@lru_cache(maxsize=256)
def ei_family(humps: int, tolerance: float, zeta: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """EI (humps=1), 2-hump and 3-hump EI for a damped mode; times normalised to ω = 1.

    The design conditions generalise the undamped closed forms: the residual curve has
    ``humps`` local maxima equal to the tolerance and ``humps + 1`` exact zeros around
    the design frequency, with the middle hump (odd) or middle zero (even) at the design
    frequency. No closed form exists for ζ > 0 (the published ones are curve fits), so
    the system is solved with scipy (continuation in ζ from the exact ζ = 0 solution).
    """
    a0, t_periods = ei_family_undamped(humps, tolerance)
    t0 = t_periods * 2.0 * math.pi
    if zeta == 0.0:
        return tuple(a0.tolist()), tuple(t0.tolist())
    m = a0.size
    zeros, hump_freqs = _extrema(a0, t0, 0.0, humps)
    if zeros.size != humps + 1 or hump_freqs.size != humps:  # the zeros around λ = 1 merge as V -> 0 (EI -> ZVD)
        raise ValueError(
            f"tolerance {tolerance:g} is too small for the {humps}-hump EI design at damping {zeta:g}: the zeros of "
            f"its residual curve merge at the design frequency (resolved down to about {EI_MIN_TOLERANCE:g}); "
            f"tolerance must be in [{EI_MIN_TOLERANCE:g}, 1), or use zvd"
        )
    if humps % 2 == 0:
        zeros = np.delete(zeros, humps // 2)
    else:
        hump_freqs = np.delete(hump_freqs, (humps - 1) // 2)
    x = np.concatenate([a0, t0[1:], zeros, hump_freqs])
    steps = 1
    while steps <= 64:
        ok = True
        xs = x.copy()
        for z in np.linspace(0.0, zeta, steps + 1)[1:]:
            guess = xs.copy()
            guess[m:2 * m - 1] = xs[m:2 * m - 1] * math.sqrt(1.0 - (z - zeta / steps) ** 2) / math.sqrt(1.0 - z * z)
            sol = _solve_ei(guess, m, humps, tolerance, float(z))
            if sol is None:
                sol = _solve_ei(xs, m, humps, tolerance, float(z))
            if sol is None:
                ok = False
                break
            xs = sol
        if ok:
            a = xs[:m]
            t = np.concatenate([[0.0], xs[m:2 * m - 1]])
            return tuple(a.tolist()), tuple(t.tolist())
        steps *= 4
    name = {1: "ei", 2: "2hump_ei", 3: "3hump_ei"}[humps]
    raise ValueError(f"{name}: no design found for damping_ratio={zeta} and tolerance={tolerance}; "
                     "try a smaller damping_ratio (the EI family is solved for lightly damped modes)")


@lru_cache(maxsize=256)
def um_zv_times(zeta: float) -> tuple[float, float, float]:
    """Impulse times of the unity-magnitude ZV shaper A = [1, −1, 1], normalised to ω = 1.

    ζ = 0: t = [0, T/6, T/3] exactly. ζ > 0: the two times solving F(p) = 0 exactly
    (the published forms are curve fits), found with scipy by continuation in ζ from the
    undamped solution.
    """
    if zeta == 0.0:
        period = 2.0 * math.pi
        return 0.0, period / 6.0, period / 3.0

    def solve(z: float, guess: np.ndarray) -> np.ndarray | None:
        p = complex(-z, math.sqrt(1.0 - z * z))

        def eqs(x):
            f = 1.0 - np.exp(-p * x[0]) + np.exp(-p * x[1])
            return [f.real, f.imag]

        with np.errstate(all="ignore"):
            sol = root(eqs, guess, method="hybr", tol=1e-14)
            t2, t3 = sol.x
            ok = bool(np.isfinite(t2) and np.isfinite(t3)) and 0 < t2 <= t3 and max(abs(v) for v in eqs(sol.x)) < 1e-10
        return sol.x if ok else None

    for steps in (1, 8, 64):
        x = np.array([2.0 * math.pi / 6.0, 2.0 * math.pi / 3.0])
        for z in np.linspace(0.0, zeta, steps + 1)[1:]:
            x = solve(float(z), x)
            if x is None:
                break
        if x is not None:
            return 0.0, float(x[0]), float(x[1])
    raise ValueError(f"um_zv: no design found for damping_ratio={zeta}")


def _lp_shaper(times: np.ndarray, lam: np.ndarray, zeta: float, directions: int) -> tuple[float, np.ndarray]:
    """min_A max_{λ, θ} Re(F(p(λ)) e^{−jθ}) over A ≥ 0, ΣA = 1 (polygonal bound on |F|)."""
    p = _pole(lam, zeta)
    e = np.exp(-np.multiply.outer(p, times - times[-1]))  # (L, M), V relative to the last grid time
    theta = np.arange(directions) * (2.0 * math.pi / directions)
    rot = np.exp(-1j * theta)
    rows = (e[:, None, :] * rot[None, :, None]).real.reshape(-1, times.size)
    a_ub = np.hstack([rows, -np.ones((rows.shape[0], 1))])
    b_ub = np.zeros(rows.shape[0])
    a_eq = np.hstack([np.ones((1, times.size)), np.zeros((1, 1))])
    c = np.zeros(times.size + 1)
    c[-1] = 1.0
    bounds = [(0.0, None)] * times.size + [(None, None)]
    res = linprog(c, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=[1.0], bounds=bounds, method="highs")
    if res.status != 0:
        return math.inf, np.zeros(times.size)
    return float(res.x[-1]), res.x[:-1]


@lru_cache(maxsize=64)
def specified_insensitivity(
    band: tuple[float, float],
    tolerance: float,
    zeta: float,
    resolution: int = 48,
    directions: int = 12,
    max_impulses: int = 400,
    refinements: int = 7,
    fine_directions: int = 24,
) -> tuple[tuple[float, ...], tuple[float, ...], float]:
    """Shortest positive shaper with V(λ) ≤ tolerance for every λ in ``band`` (normalised to ω = 1).

    Impulses may sit on a grid of spacing Δ = 2π/(resolution·λ_high); for a given
    duration MΔ the amplitudes come from a linear program that bounds |F| by a
    ``directions``-gon (conservative by cos(π/directions)); the shortest feasible M is
    found by bisection (feasibility grows with M). The band is enforced on a frequency
    grid refined by exchange until a dense check passes. The duration is then refined
    continuously: the M + 1 impulses on a grid of spacing c·Δ, c bisected (``refinements``
    steps) between (M − 2)/M and 1 with a ``fine_directions``-gon, so that the shaper is
    not up to one Δ (2 % of a period) too long. The search stops at 8 periods of the band's low end or ``max_impulses`` grid
    points. Returns (amplitudes, times, worst V over the band).
    """
    lo, hi = band
    step = 2.0 * math.pi / (resolution * hi)
    grid = np.linspace(lo, hi, 48)
    dense = np.linspace(lo, hi, 4001)
    max_m = min(int(math.ceil(16.0 * math.pi / lo / step)), max_impulses - 1)

    def feasible(m: int, lam: np.ndarray, scale: float = 1.0, sides: int = directions):
        value, a = _lp_shaper(np.arange(m + 1) * step * scale, lam, zeta, sides)
        return value <= tolerance * math.cos(math.pi / sides), a

    def checked(m: int, scale: float) -> np.ndarray | None:
        """Amplitudes on the grid c·Δ that pass the dense check (exchanging worst frequencies), else None."""
        nonlocal grid
        for _ in range(4):
            ok, a = feasible(m, grid, scale, fine_directions)
            if not ok:
                return None
            a = np.where(a > 1e-10, a, 0.0)
            a = a / a.sum()
            v = residual_curve(a, np.arange(m + 1) * step * scale, dense, zeta)
            if np.max(v) <= tolerance:
                return a
            grid = np.unique(np.concatenate([grid, dense[np.argsort(v)[-8:]]]))
        return None

    m_lo = 0
    m_hi = max(1, int(math.ceil(math.pi / hi / step)))
    for _ in range(12):
        while True:
            ok, _ = feasible(m_hi, grid)
            if ok:
                break
            if m_hi >= max_m:
                raise ValueError(f"si: no shaper of up to {max_m * step / (2 * math.pi):.2f} design periods keeps "
                                 f"V <= {tolerance} over the band; widen the tolerance or narrow the band")
            m_lo = m_hi
            m_hi = min(2 * m_hi, max_m)
        lo_m, hi_m = m_lo, m_hi  # infeasible at lo_m (or 0), feasible at hi_m
        while hi_m - lo_m > 1:
            mid = (lo_m + hi_m) // 2
            if feasible(mid, grid)[0]:
                hi_m = mid
            else:
                lo_m = mid
        _, a = feasible(hi_m, grid)
        times = np.arange(hi_m + 1) * step
        a = np.where(a > 1e-10, a, 0.0)
        a = a / a.sum()
        v = residual_curve(a, times, dense, zeta)
        if np.max(v) <= tolerance:
            c_lo, c_hi = (hi_m - 2) / hi_m, 1.0
            for _ in range(refinements if hi_m > 2 else 0):
                c = 0.5 * (c_lo + c_hi)
                shorter = checked(hi_m, c)
                if shorter is None:
                    c_lo = c
                else:
                    c_hi, a, times = c, shorter, np.arange(hi_m + 1) * step * c
            keep = a > 0
            a, times = a[keep], times[keep]
            times = times - times[0]
            worst = float(np.max(residual_curve(a, times, dense, zeta)))
            return tuple(a.tolist()), tuple(times.tolist()), worst
        # exchange: add the worst frequencies, retry from the current duration
        worst_idx = np.argsort(v)[-8:]
        grid = np.unique(np.concatenate([grid, dense[worst_idx]]))
        m_lo, m_hi = hi_m - 1, hi_m
    raise ValueError("si: the band constraint did not converge; try a coarser tolerance")  # pragma: no cover
