"""Independent references for the planner tests: the residual a sampled reference leaves on eq. (1), LP bounds.

The residual comes from ``eq1_reference`` (test/): eq. (1) as a well-scaled state space, exact
for the samples joined linearly, the residual as the projection of the exact discrete state onto
the mode (round-off about 1e-13 of the move). Nothing here shares code with flexaxis_planner or
flexaxis_sim.
"""

from __future__ import annotations

import math

import numpy as np
from eq1_reference import mode_residual


def law_residual(position: np.ndarray, dt: float, t_f: float, frequency_hz: float, damping_ratio: float = 0.0,
                 kv: float | None = None, kfv: float = 0.0, reference_time: float | None = None) -> float:
    """Residual amplitude (m) a sampled reference leaves on eq. (1): the mode's oscillation after it stops.

    ``position`` ends on the first sample at rest (at or after ``t_f``); the amplitude is that of
    the free oscillation e^{−σ(t − t_ref)} cos(ω_d t + φ) at t_ref = ``reference_time`` (default t_f).
    """
    ref = t_f if reference_time is None else reference_time
    return mode_residual(position, dt, ref, frequency_hz, damping_ratio, kv, kfv, hold="foh")


def zero_vibration_bound(distance: float, max_velocity: float, max_acceleration: float, max_jerk: float | None,
                         modes: list[tuple[float, float]], robust: bool = False, nodes: int = 240,
                         lower: float | None = None, upper: float | None = None, tolerance: float = 2e-5) -> float:
    """Shortest zero-vibration rest-to-rest duration, formulated apart from the planner's programme.

    The unknowns are node values of a piecewise-linear signal on ``nodes`` intervals: the
    velocity (no jerk limit: a = v' piecewise constant) or the acceleration (jerk limit).
    Residual conditions are ∫ v e^{−pt} dt = 0 (⇔ A(p) = pV(p) = 0 at rest) or
    ∫ a e^{−pt} dt = 0, and robust ∫ t·(…) e^{−pt} dt = 0, by 6-point Gauss-Legendre
    quadrature per interval; limits on the nodes; plain bisection on feasibility.
    """
    from scipy.optimize import linprog

    gx, gw = np.polynomial.legendre.leggauss(6)
    poles = [2 * math.pi * f * complex(-z, math.sqrt(1 - z * z)) for f, z in modes]

    def feasible(T: float) -> bool:
        n = nodes
        h = T / n
        # hat functions: value at node i, linear between nodes; quadrature points per interval
        tq = ((np.arange(n)[:, None] + (gx[None, :] + 1) / 2) * h).ravel()
        wq = np.tile(gw * h / 2, n)
        frac = ((gx + 1) / 2)
        hat = np.zeros((tq.size, n + 1))
        for k in range(n):
            rows = slice(k * 6, (k + 1) * 6)
            hat[rows, k] = 1 - frac
            hat[rows, k + 1] = frac
        eq, rhs = [], []
        for p in poles:
            weights = [np.exp(-p * tq)]
            if robust:
                weights.append(tq * np.exp(-p * tq))
            for w in weights:
                row = (wq * w) @ hat
                row = row / np.max(np.abs(row))
                eq += [row.real, row.imag]
                rhs += [0.0, 0.0]
        trap = np.full(n + 1, h)
        trap[[0, -1]] = h / 2
        if max_jerk is None:
            # x = v at nodes; a_k = (v_{k+1} − v_k)/h; Σ trapezoid v = D
            eq.append(trap / distance)
            rhs.append(1.0)
            diff = (np.eye(n + 1, k=1) - np.eye(n + 1))[:n] / h
            a_ub = np.vstack([diff, -diff])
            b_ub = np.full(2 * n, max_acceleration)
            bounds = [(0, 0)] + [(-max_velocity, max_velocity)] * (n - 1) + [(0, 0)]
        else:
            # x = a at nodes; v = cumulative trapezoid; p(T) = Σ_k (h v_k + h² (2a_k + a_{k+1})/6)
            cum = np.zeros((n + 1, n + 1))
            for k in range(n):
                cum[k + 1] = cum[k]
                cum[k + 1, k] += h / 2
                cum[k + 1, k + 1] += h / 2
            pos = h * cum[:n].sum(axis=0)
            for k in range(n):
                pos[k] += h * h / 3
                pos[k + 1] += h * h / 6
            eq += [cum[-1], pos / distance]
            rhs += [0.0, 1.0]
            diff = (np.eye(n + 1, k=1) - np.eye(n + 1))[:n] / h
            a_ub = np.vstack([diff, -diff, cum, -cum])
            b_ub = np.concatenate([np.full(2 * n, max_jerk), np.full(2 * (n + 1), max_velocity)])
            bounds = [(0, 0)] + [(-max_acceleration, max_acceleration)] * (n - 1) + [(0, 0)]
        out = linprog(np.zeros(n + 1), A_ub=a_ub, b_ub=b_ub, A_eq=np.array(eq), b_eq=np.array(rhs),
                      bounds=bounds, method="highs")
        return out.status == 0

    lo = lower if lower is not None else 0.5 * distance / max_velocity
    hi = upper if upper is not None else 4.0 * (distance / max_velocity + max_velocity / max_acceleration)
    assert feasible(hi)
    while hi - lo > tolerance * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if feasible(mid) else (mid, hi)
    return hi


def held_residual(position: np.ndarray, dt: float, frequency_hz: float, damping_ratio: float) -> float:
    """|Σ_k (x_k − x_{k−1}) e^{−p k·dt}|·e^{−σ t_K}: the mode's residual amplitude (per unit gain) left by the
    held samples x_k, relative to the last sample time (closed form of the staircase's response)."""
    w = 2 * math.pi * frequency_hz
    p = w * complex(-damping_ratio, math.sqrt(1 - damping_ratio**2))
    k = np.arange(position.size)
    steps = np.diff(np.concatenate([[position[0]], position]))
    return float(abs(np.sum(steps * np.exp(-p * (k - k[-1]) * dt))))


def shortest_band_shaper_s(band_hz: tuple[float, float], tolerance: float, damping_ratio: float, *,
                           impulses: int = 121, frequencies: int = 161, sides: int = 64,
                           relative_tolerance: float = 2e-4) -> float:
    """Duration (s) of the shortest positive shaper with V = e^{−ζω t_N}|Σ A_i e^{−p t_i}| ≤ tolerance on the band.

    Formulated apart from the project's SI design: ``impulses`` free amplitudes on an
    equal grid over [0, T] (the last at T), the band sampled at ``frequencies`` points in Hz,
    |·| ≤ tol imposed on the ``sides``-gon inscribed in the circle (Re(V e^{−jθ}) ≤ tol·cos(π/sides)),
    feasibility LP (HiGHS), plain bisection on T between 0 and 8 periods of the band's low end.
    """
    from scipy.optimize import linprog

    f = np.linspace(band_hz[0], band_hz[1], frequencies)
    w = 2.0 * math.pi * f
    poles = -damping_ratio * w + 1j * w * math.sqrt(1.0 - damping_ratio**2)
    theta = 2.0 * math.pi * np.arange(sides) / sides

    def feasible(T: float) -> bool:
        t = np.linspace(0.0, T, impulses)
        e = np.exp(-poles[:, None] * (t[None, :] - T))  # V relative to the last impulse at T
        rows = np.concatenate([(e * np.exp(-1j * th)).real for th in theta])
        res = linprog(np.zeros(impulses), A_ub=rows, b_ub=np.full(rows.shape[0], tolerance * math.cos(math.pi / sides)),
                      A_eq=np.ones((1, impulses)), b_eq=[1.0], bounds=[(0.0, None)] * impulses, method="highs")
        return res.status == 0

    lo, hi = 0.0, 8.0 / band_hz[0]
    while hi - lo > relative_tolerance * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if feasible(mid) else (mid, hi)
    return hi


def band_residual_reference(position: np.ndarray, dt: float, frequencies_hz: np.ndarray, damping_ratio: float,
                            max_acceleration: float) -> np.ndarray:
    """The held samples' residual after the move over a_max/(ω·ω_d), at each frequency: ``held_residual`` (the
    staircase's closed form) times ω²/a_max, one frequency at a time."""
    return np.array([held_residual(position, dt, f, damping_ratio) * (2 * math.pi * f) ** 2 / max_acceleration
                     for f in np.atleast_1d(frequencies_hz)])


def band_bound(distance: float, max_velocity: float, max_acceleration: float, bands: list[tuple[float, float, float]],
               tolerance: float, *, nodes: int = 200, frequencies: int = 61, sides: int = 24,
               lower: float, upper: float, relative_tolerance: float = 2e-4) -> float:
    """Shortest rest-to-rest duration whose residual stays within ``tolerance``·a_max/(ω·ω_d) over the bands.

    Formulated apart from the planner: velocity node values (a piecewise constant, no jerk limit), the
    residual ω·|∫ v(t) e^{p(T−t)} dt|·ω/a_max (rest to rest: ∫ a e^{−pt} = p∫ v e^{−pt}) by 6-point
    Gauss-Legendre quadrature per interval, |·| bounded on the ``sides``-gon *around* the circle
    (Re(z e^{−jθ}) ≤ tol: a relaxation, so the result is a lower bound up to the discretisation) at
    ``frequencies`` points per band, plain bisection on feasibility (HiGHS through scipy's linprog).
    """
    from scipy.optimize import linprog

    gx, gw = np.polynomial.legendre.leggauss(6)
    theta = 2.0 * math.pi * np.arange(sides) / sides

    def feasible(T: float) -> bool:
        n = nodes
        h = T / n
        tq = ((np.arange(n)[:, None] + (gx[None, :] + 1) / 2) * h).ravel()
        wq = np.tile(gw * h / 2, n)
        frac = (gx + 1) / 2
        hat = np.zeros((tq.size, n + 1))
        for k in range(n):
            hat[k * 6:(k + 1) * 6, k] = 1 - frac
            hat[k * 6:(k + 1) * 6, k + 1] = frac
        ub = []
        for lo, hi, z in bands:
            w = 2 * math.pi * np.linspace(lo, hi, frequencies)
            p = w * complex(-z, math.sqrt(1 - z * z))
            rows = (np.exp(p[:, None] * (T - tq[None, :])) * wq[None, :]) @ hat * (w**2 / max_acceleration)[:, None]
            ub += [(rows * np.exp(-1j * th)).real for th in theta]
        trap = np.full(n + 1, h)
        trap[[0, -1]] = h / 2
        diff = (np.eye(n + 1, k=1) - np.eye(n + 1))[:n] / h
        a_ub = np.vstack([diff, -diff, *ub])
        b_ub = np.concatenate([np.full(2 * n, max_acceleration), np.full(a_ub.shape[0] - 2 * n, tolerance)])
        bounds = [(0, 0)] + [(-max_velocity, max_velocity)] * (n - 1) + [(0, 0)]
        out = linprog(np.zeros(n + 1), A_ub=a_ub, b_ub=b_ub, A_eq=trap[None, :] / distance, b_eq=[1.0],
                      bounds=bounds, method="highs")
        return out.status == 0

    lo, hi = lower, upper
    assert feasible(hi)
    while hi - lo > relative_tolerance * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if feasible(mid) else (mid, hi)
    return hi
