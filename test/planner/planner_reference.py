"""Independent references for the planner tests: eq. (1) simulated exactly, the residual as a projection, LP bounds.

The simulation writes eq. (1) as a state space in physical coordinates (motor lag q, load
position x, scaled load rate), discretises it exactly for inputs that are linear between
samples (first-order hold) and runs the oscillatory mode's own modal coordinate, a
first-order complex recursion. The residual is that coordinate's distance from its rest
value once the reference stops: a projection of the exact discrete state onto the mode,
with no transfer-function round trip and no fit. It shares no code with flexaxis_planner
or flexaxis_sim.

Round-off: each step of the recursion rounds at eps·|z| (z ~ the move's distance), so the
state after N steps carries about sqrt(N)·eps·D, and the rest value's 1 − e^{λΔt} carries
eps/|λΔt| relative (4e-14 at 9.8 Hz and 0.1 ms): about 1e-13 of the move in all, where
tf2ss → cont2discrete → zpk2sos → sosfilt and a fit left 1e-8 of it (the z-domain
polynomials of a near-identity discrete system cancel to (ωΔt)³ ≈ 2e-7, and their round-off
varied with the platform).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import linalg, signal


def eq1_state_space(frequency_hz: float, damping_ratio: float, kv: float | None = None,
                    kfv: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C) of eq. (1), x/x_ref = (k_fv s/k_v + 1)/(s/k_v + 1) · (2ζs/ω + 1)/(s²/ω² + 2ζs/ω + 1).

    Motor y = k_fv·u + q with q' = −k_v q + k_v (1 − k_fv) u (kv=None: y = u, the bare mode);
    load x' = ω r + 2ζω y, r' = ω (y − x) − 2ζ x' (r = (x' − 2ζω y)/ω, so no derivative of y
    enters). Every entry is of the order of ω or k_v: the realisation is well scaled.
    """
    w = 2.0 * math.pi * frequency_hz
    z = damping_ratio
    # load block: states (x, r), input y
    a_load = np.array([[0.0, w], [-w, -2.0 * z * w]])
    b_load = np.array([2.0 * z * w, w * (1.0 - 4.0 * z * z)])
    if kv is None:
        return a_load, b_load[:, None], np.array([[1.0, 0.0]])
    a = np.zeros((3, 3))
    a[0, 0] = -kv
    a[1:, 0] = b_load          # y's q part drives the load
    a[1:, 1:] = a_load
    b = np.concatenate([[kv * (1.0 - kfv)], kfv * b_load])[:, None]
    return a, b, np.array([[0.0, 1.0, 0.0]])


def mode_coordinate(position: np.ndarray, dt: float, frequency_hz: float, damping_ratio: float,
                    kv: float | None = None, kfv: float = 0.0) -> tuple[complex, complex, complex]:
    """(λ, z_N − z*, c): the mode's pole, its modal coordinate's offset from rest at the last sample, its output gain.

    ``position`` is sampled at k·dt, linear between samples, and at rest on its last value
    from there on (the system starts at rest on position[0]). The load's oscillation after
    the last sample is 2·Re(c·(z_N − z*)·e^{λτ}).
    """
    a, b, c_out = eq1_state_space(frequency_hz, damping_ratio, kv, kfv)
    poles, vectors = np.linalg.eig(a)
    k = int(np.argmax(poles.imag))        # the pair's upper pole
    lam = complex(poles[k])
    left = np.linalg.inv(vectors)[k]       # row k of V⁻¹: the projection onto the mode
    g = complex(left @ b[:, 0])            # z' = λ z + g u
    c = complex(c_out[0] @ vectors[:, k])  # x's part of the mode
    # exact first-order hold over one step: [e^{λh}, φ1, φ2] from the exponential of an augmented matrix
    row = linalg.expm(np.array([[lam * dt, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]], dtype=complex))[0]
    e, phi1, phi2 = row
    u = np.asarray(position, dtype=float) - float(position[0])
    drive = g * dt * ((phi1 - phi2) * u[:-1] + phi2 * u[1:])   # z_{k+1} = e z_k + drive_k
    zeta_n = signal.lfilter([1.0], [1.0, -e], drive)[-1] if drive.size else 0.0
    rest = -g * u[-1] / lam                # the coordinate at rest on the last value
    return lam, complex(zeta_n - rest), c


def law_residual(position: np.ndarray, dt: float, t_f: float, frequency_hz: float, damping_ratio: float = 0.0,
                 kv: float | None = None, kfv: float = 0.0, reference_time: float | None = None) -> float:
    """Residual amplitude (m) a sampled reference leaves on eq. (1): the mode's oscillation after it stops.

    ``position`` ends on the first sample at rest (at or after ``t_f``); the amplitude is that of
    the free oscillation e^{−σ(t − t_ref)} cos(ω_d t + φ) at t_ref = ``reference_time`` (default t_f).
    """
    lam, offset, c = mode_coordinate(position, dt, frequency_hz, damping_ratio, kv, kfv)
    t_last = (np.asarray(position).shape[0] - 1) * dt
    ref = t_f if reference_time is None else reference_time
    return float(2.0 * abs(c * offset) * math.exp(lam.real * (ref - t_last)))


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
