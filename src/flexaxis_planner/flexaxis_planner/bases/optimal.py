"""Time-optimal zero-vibration bases: bisection on the duration over a linear programme.

For a duration T split into N equal intervals (h = T/N) the base's acceleration is
piecewise constant (order-2 knots), or, with a jerk limit, piecewise linear with a
constant jerk per interval (order-3 knots). A rest-to-rest move of distance D is
feasible at T when a profile exists with

- v(0) = v(T) = 0, p(T) − p(0) = D (and a(0) = a(T) = 0 with a jerk limit);
- |a| ≤ a_max, |v| ≤ v_max (and |j| ≤ j_max) everywhere;
- zero residual vibration at every mode p_m = −ζω + jω_d: A(p_m) = ∫ a(τ) e^{−p_m τ} dτ = 0
  (the mode's response to x_ref is X(p)·(…), X(p) = A(p)/p² for a rest-to-rest move);
  robust: also dA/dp(p_m) = −∫ τ a(τ) e^{−p_m τ} dτ = 0, i.e. zero derivative of the
  residual with respect to the frequency.

These are linear in the interval values, so feasibility is a linear programme (HiGHS,
``bases.highs_lp``, warm-started from the previous LP of the same shape): the longest distance
D*(T) within the limits, s*(T) = |D|/D*(T) (``peak_scale``). Feasibility is monotone in T (resting first keeps A(p) = 0),
so the minimum duration is found by bisection between the bang-bang duration (a lower
bound) and a known feasible one. The interval integrals are the moments
E_m = ∫_0^h τ^m e^{−pτ} dτ = (m·E_{m−1} − h^m e^{−ph})/p.

The LP's bounds are tightened by a relative ``margin`` so that the exact projection of
its solution onto the equalities (distance, rest, residual) stays within the limits; the
velocity bound is tightened further by j_max·h²/8 with a jerk limit (v is quadratic
inside an interval and may overshoot its knot values by at most that).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
import ruckig
from scipy import sparse

from flexaxis_planner.band_residual import CHECK_FREQUENCIES, band_frequencies, held_residual, residual_of_steps
from flexaxis_planner.bases.bangbang import size_bangbang
from flexaxis_planner.bases.highs_lp import solve_lp
from flexaxis_planner.bases.jerk_limited import ruckig_move
from flexaxis_planner.bases.knots import KnotProfile, ramp
from flexaxis_planner.machine import Limits

__all__ = ["BandLimit", "band_check", "OptimalProfile", "zero_vibration_profile", "peak_scale", "interval_moments", "interval_edges", "poles_of", "within_limits",
           "JointModes", "joint_poles", "ZeroVibrationMove", "plan_zero_vibration"]

MARGIN = 1e-5
SMOOTHING = 1e-4
FIRST_GUESS = 0.05
FIRST_GUESS_ROBUST = 0.3
MAX_INTERVALS = 2500
"""Intervals a programme may have (the exact projection of its solution holds a few N² entries): a
longer move, a tighter jerk tightening or a faster mode makes the law fall back instead of filling the memory."""


def _sparse_rows(rows: int, cols: int, entries: Sequence[tuple[np.ndarray, int | np.ndarray, Any]]) -> sparse.csr_matrix:
    """A rows × cols sparse matrix from (row indices, column indices, values) triplets (values broadcast)."""
    r = np.concatenate([np.broadcast_to(i, np.shape(entries[0][0])) for i, _, _ in entries])
    c = np.concatenate([np.broadcast_to(j, np.shape(entries[0][0])) for _, j, _ in entries])
    v = np.concatenate([np.broadcast_to(np.asarray(x, dtype=float), np.shape(entries[0][0])) for _, _, x in entries])
    return sparse.csr_matrix((v, (r, c)), shape=(rows, cols))


class ProgrammeTooLarge(ValueError):
    """The move needs more than MAX_INTERVALS intervals."""
"""The root search's first duration: the lower bound plus this many mode periods."""
MAX_CUT_ENTRIES = 100_000
"""Intervals × residual bounds a band programme may have (its bound rows are dense): beyond, the law falls back."""


@dataclass(frozen=True)
class OptimalProfile:
    """The interval values of a zero-vibration base: ``levels`` are accelerations (order 2) or jerks (order 3)."""

    edges: np.ndarray
    order: int
    levels: np.ndarray
    distance: float

    @property
    def duration_s(self) -> float:
        return float(self.edges[-1])

    @property
    def intervals(self) -> int:
        return int(self.levels.size)

    def profile(self, start_position: float) -> KnotProfile:
        """The base in the knot basis: one jump of the ``order``-th derivative per interval, closed at T."""
        n = self.levels.size
        jumps = np.diff(np.concatenate([[0.0], self.levels, [0.0]]))
        knots = [(float(self.edges[k]) if k < n else self.duration_s, self.order, float(c))
                 for k, c in enumerate(jumps)]
        prof = KnotProfile.build(float(start_position), knots)
        return prof.closed(self.duration_s, float(start_position) + self.distance, max_order=self.order)


def interval_moments(pole: complex, h: np.ndarray | float, count: int) -> np.ndarray:
    """E_m = ∫_0^h τ^m e^{−pτ} dτ for m = 0..count−1 (integration by parts), per interval width h."""
    h = np.asarray(h, dtype=float)
    e = np.exp(-pole * h)
    out = np.empty((count,) + h.shape, dtype=complex)
    out[0] = (1.0 - e) / pole
    for m in range(1, count):
        out[m] = (m * out[m - 1] - h**m * e) / pole
    return out


def _switch_times(T: float, distance: float, max_velocity: float, max_acceleration: float,
                  max_jerk: float | None) -> list[float]:
    """Where the jerk switches in the move of duration T that ramps (τ = a/j) to a, holds, coasts, mirrors.

    a is the largest acceleration the limits let the move reach: min(a_max, √(v_max·j), ∛(D·j²));
    τ = 0 without a jerk limit. The acceleration phase x solves a(x − τ)(T − x) = D.
    """
    if max_jerk is None:
        a, tau = max_acceleration, 0.0
    else:
        a = min(max_acceleration, math.sqrt(max_velocity * max_jerk), (distance * max_jerk**2) ** (1.0 / 3.0))
        tau = a / max_jerk
    disc = (T + tau) ** 2 - 4.0 * (T * tau + distance / a)
    x = 0.5 * (T + tau - math.sqrt(disc)) if disc > 0.0 else 0.5 * (T + tau)
    return [0.0, tau, x - tau, x, T - x, T - x + tau, T - tau, T]


def interval_edges(duration_s: float, distance: float, max_velocity: float, max_acceleration: float,
                   max_jerk: float | None,
                   poles: Sequence[complex], *, robust: bool, intervals: int,
                   widest_s: float = math.inf) -> np.ndarray:
    """The LP's interval edges on [0, T]: ``intervals`` equal ones, refined where the mode needs them.

    The intervals are at most T/``intervals`` (and ``widest_s``) wide everywhere and at most
    a sixth of the shortest mode period in windows of ±(1.5, robust 2.5) longest periods
    around the places where the acceleration (order 3: the jerk) switches in the
    limit-holding move of duration T (``_switch_times``). Between the windows
    the optimum holds a limit, which a coarse interval represents exactly. A short move
    (or a slow mode) gets the uniform grid; a long one stays at a few hundred intervals.
    """
    T = float(duration_s)
    coarse = min(T / intervals, widest_s)
    periods = [2.0 * math.pi / p.imag for p in poles]
    fine = min(min(periods) / 6.0, coarse) if periods else coarse
    if fine >= coarse * (1.0 - 1e-12):
        n = max(1, math.ceil(T / coarse - 1e-9))
        return np.linspace(0.0, T, n + 1)
    centres = _switch_times(T, abs(distance), max_velocity, max_acceleration, max_jerk)
    half = (2.5 if robust else 1.5) * max(periods)
    windows: list[list[float]] = []
    for lo, hi in sorted((max(c - half, 0.0), min(c + half, T)) for c in centres):
        if windows and lo <= windows[-1][1]:
            windows[-1][1] = max(windows[-1][1], hi)
        else:
            windows.append([lo, hi])
    pieces, at = [], 0.0
    for lo, hi in windows:
        pieces += [(at, lo, coarse), (lo, hi, fine)]
        at = hi
    pieces.append((at, T, coarse))
    edges = [0.0]
    for lo, hi, step in pieces:
        if hi - lo > 1e-12 * T:
            k = max(1, math.ceil((hi - lo) / step - 1e-9))
            edges += list(np.linspace(lo, hi, k + 1)[1:])
    edges[-1] = T
    return np.asarray(edges)


def _residual_rows(poles: Sequence[complex], edges: np.ndarray, order: int, robust: bool) -> np.ndarray:
    """Rows r with r·x = Re/Im of A(p) (and ∫ τ a e^{−pτ}) for x = interval values (and a at knots, order 3).

    Order 2: x = a_k (N). Order 3: x = [j_k (N), a_k at the knots (N+1)]; a(t_k + τ) = a_k + j_k τ.
    """
    h = np.diff(edges)
    n = h.size
    t = edges[:-1]
    duration_s = float(edges[-1])
    rows = []
    for p in poles:
        shift = np.exp(-p * (t - duration_s))  # referred to T: bounded for σ ≥ 0; zeros unchanged
        e = interval_moments(p, h, 4)
        if order == 2:
            blocks = [shift * e[0]]
            if robust:  # ∫ (t_k + τ) a_k e^{−p(t_k+τ)} dτ
                blocks.append(shift * (t * e[0] + e[1]))
        else:
            a_coef = np.zeros(n + 1, dtype=complex)
            a_coef[:n] = shift * e[0]
            blocks = [np.concatenate([shift * e[1], a_coef])]
            if robust:
                a_rob = np.zeros(n + 1, dtype=complex)
                a_rob[:n] = shift * (t * e[0] + e[1])
                blocks.append(np.concatenate([shift * (t * e[1] + e[2]), a_rob]))
        for b in blocks:
            scale = 1.0 / np.max(np.abs(b))
            rows.append((b * scale).real)
            rows.append((b * scale).imag)
    return np.array(rows)


def _sampled_rows(poles: Sequence[complex], edges: np.ndarray, order: int, robust: bool,
                  sample_period_s: float) -> np.ndarray:
    """Rows on the levels for Re/Im of the held samples' transform S(p) = Σ_k (x_k − x_{k−1}) e^{−p k·dt}.

    The servo holds x_k = x(k·dt) for one period (ZOH): S(p) is what the mode sees. With
    x(t) = Σ_i c_i [R_{m}(t − t_i) − R_{m}(t − t_{i+1})] (m = order) and z_k = e^{−p k·dt},
    S = Σ_{k<K} x_k (z_k − z_{k+1}) + x_K z_K; robust: Σ_k (x_k − x_{k−1}) k·dt·z_k likewise.
    """
    duration_s = float(edges[-1])
    n = edges.size - 1
    dt = float(sample_period_s)
    count = int(math.ceil(duration_s / dt - 1e-9)) + 1
    tk = np.arange(count) * dt
    x = ramp(order, tk[:, None] - edges[None, :])  # x_k = Σ_i c_i (x[k, i] − x[k, i+1])
    weights = []
    for p in poles:
        z = np.exp(-p * (tk - tk[-1]))  # referred to the last sample (bounded); zeros unchanged
        weights.append(z)
        if robust:
            weights.append(tk * z)
    u = np.array([np.append(w[:-1] - w[1:], w[-1]) for w in weights])
    # one real product (a complex one against the real x is an order of magnitude slower)
    at_edges = np.vstack([u.real, u.imag]) @ x
    b = at_edges[:len(weights)] + 1j * at_edges[len(weights):]
    b = b[:, :-1] - b[:, 1:]
    b = b / np.max(np.abs(b), axis=1, keepdims=True)
    out = np.stack([b.real, b.imag], axis=1).reshape(2 * len(weights), -1)
    if order == 3:
        out = np.hstack([out, np.zeros((out.shape[0], n + 1))])
    return out


def _cut_rows(cuts: Sequence[tuple[complex, float]], edges: np.ndarray, order: int) -> np.ndarray:
    """Rows r on the levels with r·x = Re(e^{−jθ} z) for each cut (p, θ), a_max·R(ω) = |z| (``band_residual``).

    z = Σ_k x_k e^{p(T − t_k)} ∫_0^{h_k} e^{−pτ} dτ, times p for accelerations (order 2: the jumps of a
    piecewise-constant acceleration; order 3: x are the jerks). Each cut is an outer face of |z| ≤ bound.
    """
    h = np.diff(edges)
    t = edges[:-1]
    p = np.array([c[0] for c in cuts], dtype=complex)
    theta = np.array([c[1] for c in cuts], dtype=float)
    z = np.exp(p[:, None] * (float(edges[-1]) - t[None, :])) * (1.0 - np.exp(-p[:, None] * h[None, :])) / p[:, None]
    if order == 2:
        z = z * p[:, None]
    return (np.exp(-1j * theta)[:, None] * z).real


def peak_scale(distance: float, edges: np.ndarray, max_velocity: float, max_acceleration: float,
               max_jerk: float | None, poles: Sequence[complex], *, robust: bool = False,
               sample_period_s: float | None = None, margin: float = MARGIN,
               cuts: Sequence[tuple[complex, float]] = (), cut_bound: float = 0.0
               ) -> tuple[float, OptimalProfile | None]:
    """s*(T): the smallest s such that a zero-vibration base on ``edges`` (0 … T) fits in s·(limits).

    Every condition but the distance is homogeneous (rest, zero residual, |x| ≤ cap), so
    s*(T) = |D| / D*(T), D*(T) the longest distance a zero-vibration base of duration T covers
    within the limits: one LP (maximise the distance) whose limits are column bounds and whose
    rows are only the dynamics and the residual conditions. The move is feasible at T iff
    s*(T) ≤ 1; s* is non-increasing in T (resting first keeps the residual zero). Returns s*
    and, when s* ≤ 1, the base (the LP's solution scaled by s*). With ``sample_period_s`` the
    residual conditions are those of the held samples (``_sampled_rows``), else of the
    continuous profile (``_residual_rows``). ``cuts`` (p, θ) bound the residual instead of zeroing it:
    |Re(e^{−jθ} z(p))| ≤ ``cut_bound`` (``_cut_rows``; homogeneous too, as the bound is a fraction of a_max).
    """
    edges = np.asarray(edges, dtype=float)
    h = np.diff(edges)
    n = h.size
    if n > MAX_INTERVALS:
        raise ProgrammeTooLarge(f"the programme needs {n} intervals on {float(edges[-1]):.4g} s, more than "
                                f"{MAX_INTERVALS} (a long move, a fast mode or a tight jerk limit)")
    if cuts and n * len(cuts) > MAX_CUT_ENTRIES:
        raise ProgrammeTooLarge(f"the band programme needs {n} intervals × {len(cuts)} residual bounds, more than "
                                f"{MAX_CUT_ENTRIES} entries (a long move against the mode period or a tight jerk limit)")
    T = float(edges[-1])
    d = float(distance)
    order = 2 if max_jerk is None else 3
    vm = max_velocity * (1.0 - margin)
    am = max_acceleration * (1.0 - margin)
    if not poles:
        res = np.zeros((0, n if order == 2 else 2 * n + 1))
    else:
        res = (_residual_rows(poles, edges, order, robust) if sample_period_s is None
               else _sampled_rows(poles, edges, order, robust, sample_period_s))
    k = np.arange(n)
    if order == 2:
        # x = [a_0..a_{N−1}, v_0..v_N]; v_{k+1} − v_k − h_k a_k = 0; p(T) = Σ h_k(v_k + v_{k+1})/2
        nv = 2 * n + 1
        dyn = _sparse_rows(n, nv, [(k, n + k + 1, 1.0), (k, n + k, -1.0), (k, k, -h)])
        pos = np.zeros(nv)
        pos[n:2 * n] += h / 2.0
        pos[n + 1:2 * n + 1] += h / 2.0
        caps = np.concatenate([np.full(n, am), [0.0], np.full(n - 1, vm), [0.0]])
    else:
        # x = [j_0..j_{N−1}, a_0..a_N, v_0..v_N]
        jm = float(max_jerk) * (1.0 - margin)
        wider = np.maximum(np.append(h, 0.0), np.append(0.0, h))  # the widest interval at each knot
        v_caps = np.maximum(vm - jm * wider**2 / 8.0, 0.0)
        nv = n + 2 * (n + 1)
        ia, iv = n, 2 * n + 1
        dyn = _sparse_rows(2 * n, nv, [(k, ia + k + 1, 1.0), (k, ia + k, -1.0), (k, k, -h),
                                       (n + k, iv + k + 1, 1.0), (n + k, iv + k, -1.0), (n + k, ia + k, -h),
                                       (n + k, k, -h * h / 2)])
        pos = np.zeros(nv)
        pos[:n] = h**3 / 6.0
        pos[ia:ia + n] = h * h / 2.0
        pos[iv:iv + n] = h
        caps = np.concatenate([np.full(n, jm), [0.0], np.full(n - 1, am), [0.0], [0.0], v_caps[1:n], [0.0]])
    res_full = np.hstack([res, np.zeros((res.shape[0], nv - res.shape[1]))])
    cut = np.zeros((0, n)) if not cuts else _cut_rows(cuts, edges, order)
    cut_scale = np.max(np.abs(cut), axis=1, initial=0.0) if cuts else np.zeros(0)
    cut = cut / np.where(cut_scale > 0.0, cut_scale, 1.0)[:, None]
    cut_full = np.hstack([cut, np.zeros((cut.shape[0], nv - n))])
    if (not np.all(np.isfinite(res_full)) or not np.all(np.isfinite(dyn.data))
            or not np.all(np.isfinite(cut_full))):
        return math.inf, None
    a_eq = sparse.vstack([dyn, sparse.csr_matrix(res_full), sparse.csr_matrix(cut_full)]).tocsc()
    # the levels split x_k = x⁺_k − x⁻_k (both in [0, cap]): a small L1 term on them (weight
    # SMOOTHING·h_k/T per cap) picks the calmest of the many optimal vertices (no chattering
    # levels while coasting); it biases D* by ≤ SMOOTHING·|D*|.
    a_eq = sparse.hstack([a_eq, -a_eq[:, :n]]).tocsc()
    sign = 1.0 if d >= 0.0 else -1.0
    cost = np.concatenate([-sign * pos / max(abs(d), 1e-300), sign * pos[:n] / max(abs(d), 1e-300)])
    cost[:n] += SMOOTHING * h / (T * caps[0])
    cost[nv:] += SMOOTHING * h / (T * caps[0])
    bounds = np.column_stack([-np.concatenate([caps, caps[:n]]), np.concatenate([caps, caps[:n]])])
    bounds[:n, 0] = 0.0
    bounds[nv:, 0] = 0.0
    ranged = None
    if cuts:  # the cut rows are ranged: |row·x| ≤ bound (scaled with its row)
        b = float(cut_bound) / np.where(cut_scale > 0.0, cut_scale, 1.0)
        ranged = np.column_stack([-b, b])
    x = solve_lp(cost, a_eq, np.zeros(a_eq.shape[0]), bounds, ranged=ranged)
    if x is None:
        return math.inf, None
    levels = x[:n] - x[nv:]
    reach = sign * float(pos[:n] @ levels + pos[n:] @ x[n:nv])  # D*(T)
    if not reach > 1e-12 * abs(d):
        return math.inf, None
    scale = abs(d) / reach
    if scale > 1.0:
        return scale, None
    return scale, _checked(levels * scale, d, edges, order, res, max_velocity, max_acceleration, max_jerk)


def _checked(levels: np.ndarray, d: float, edges: np.ndarray, order: int, res: np.ndarray, max_velocity: float,
             max_acceleration: float, max_jerk: float | None) -> OptimalProfile | None:
    """The levels projected onto the equalities, or None when the projection leaves the limits."""
    fixed = _project(levels, d, edges, order, res)
    if fixed is None:
        return None
    candidate = OptimalProfile(edges, order, fixed, d)
    return candidate if within_limits(candidate, max_velocity, max_acceleration, max_jerk) else None


def _project(levels: np.ndarray, d: float, edges: np.ndarray, order: int, res: np.ndarray) -> np.ndarray | None:
    """The minimum-norm correction of the levels that meets the equalities exactly (to round-off)."""
    h = np.diff(edges)
    n = h.size
    t = edges[:-1]
    T = float(edges[-1])
    if order == 2:
        # v(T) = Σ a_k h_k; p(T) = Σ a_k h_k (T − t_k − h_k/2); residual rows act on a directly
        m = np.vstack([h, h * (T - t - h / 2.0), res])
    else:
        # a_k = Σ_{i<k} h_i j_i: express every equality in the jerks alone
        lower = np.tril(np.ones((n + 1, n)), -1) * h[None, :]  # a at knots 0..N from j
        a_end = lower[-1]
        # v(T) = Σ (h_k a_k + h_k² j_k/2); p(T) = Σ over intervals of h_k v_k + h_k² a_k/2 + h_k³ j_k/6
        a_int = lower[:n]
        step = h[:, None] * a_int + np.diag(h * h / 2.0)
        v_end = step.sum(axis=0)
        v_knots = np.vstack([np.zeros(n), np.cumsum(step, axis=0)[:-1]])
        p_end = h @ v_knots + (h * h / 2.0) @ a_int + h**3 / 6.0
        res_j = res[:, :n] + res[:, n:] @ lower
        m = np.vstack([a_end, v_end, p_end, res_j])
    target = np.zeros(m.shape[0])
    target[1 if order == 2 else 2] = d
    err = m @ levels - target
    corr, *_ = np.linalg.lstsq(m, err, rcond=None)
    fixed = levels - corr
    if not np.all(np.isfinite(fixed)):
        return None
    # the equalities must hold to round-off (an over-determined set, e.g. more conditions than intervals, fails)
    scale = np.abs(m) @ np.abs(fixed) + np.abs(target)
    return fixed if np.all(np.abs(m @ fixed - target) <= 1e-10 * np.maximum(scale, 1e-300)) else None


def within_limits(prof: OptimalProfile, max_velocity: float, max_acceleration: float,
                  max_jerk: float | None) -> bool:
    """Every limit held on the knots (and between them for the quadratic velocity of order 3)."""
    h = np.diff(prof.edges)
    if prof.order == 2:
        a = prof.levels
        v = np.concatenate([[0.0], np.cumsum(a * h)])
        return bool(np.all(np.abs(a) <= max_acceleration) and np.all(np.abs(v) <= max_velocity))
    j = prof.levels
    assert max_jerk is not None
    a = np.concatenate([[0.0], np.cumsum(j * h)])
    v = np.concatenate([[0.0], np.cumsum(a[:-1] * h + j * h * h / 2.0)])
    # inside an interval v peaks where a = 0: v_k − a_k²/(2 j_k)
    inner = np.where((a[:-1] * a[1:] < 0) & (j != 0), v[:-1] - a[:-1] ** 2 / (2.0 * np.where(j != 0, j, 1.0)), 0.0)
    return bool(np.all(np.abs(j) <= max_jerk) and np.all(np.abs(a) <= max_acceleration)
                and np.all(np.abs(v) <= max_velocity) and np.all(np.abs(inner) <= max_velocity)
                and h.size > 0)


def _grid_for(distance: float, max_velocity: float, max_acceleration: float, max_jerk: float | None,
              poles: Sequence[complex], robust: bool, intervals: int) -> Callable[[float], np.ndarray]:
    """T ↦ the LP's edges for this move (``interval_edges``), the velocity tightening kept under 0.5 %."""
    # with a jerk limit the velocity bound is tightened by j·h²/8: keep that under 0.5 % of v_max
    widest = math.inf if max_jerk is None else math.sqrt(0.04 * max_velocity / max_jerk)
    return lambda T: interval_edges(T, distance, max_velocity, max_acceleration, max_jerk, poles, robust=robust,
                                    intervals=intervals, widest_s=widest)


def zero_vibration_profile(distance: float, max_velocity: float, max_acceleration: float, max_jerk: float | None,
                           poles: Sequence[complex], lower_s: float, upper_s: float, *, robust: bool = False,
                           intervals: int = 120, sample_period_s: float | None = None, first_guess_s: float | None = None,
                           relative_tolerance: float = 1e-3, max_iterations: int = 30) -> OptimalProfile | None:
    """The shortest feasible base in [``lower_s``, ``upper_s``]: the root of s*(T) = 1 (``peak_scale``).

    ``lower_s`` must be a lower bound (the bang-bang duration is one); ``upper_s`` is grown
    ×1.25 until feasible. The root stays bracketed; each step is the secant of log s* against
    log T through the last two points (first slope −2: s* ∝ 1/T² when the acceleration
    binds), kept inside the bracket. Stops when the bracket is narrower than
    ``relative_tolerance``·T or the feasible end's s* is within ``relative_tolerance`` of 1
    (T is then within about half that of the root). ``first_guess_s`` (inside the bracket) is
    tried first and narrows it from either side. None when nothing up to 16·``lower_s`` is feasible.
    """
    grid = _grid_for(distance, max_velocity, max_acceleration, max_jerk, poles, robust, intervals)

    def f(T: float) -> tuple[float, OptimalProfile | None]:
        return peak_scale(distance, grid(T), max_velocity, max_acceleration, max_jerk, poles, robust=robust,
                          sample_period_s=sample_period_s)

    return _root(f, lower_s, upper_s, first_guess_s, relative_tolerance, max_iterations)


def _root(f: Callable[[float], tuple[float, OptimalProfile | None]], lower_s: float, upper_s: float,
          first_guess_s: float | None = None, relative_tolerance: float = 1e-3,
          max_iterations: int = 30) -> OptimalProfile | None:
    """The root search of ``zero_vibration_profile`` on any s*(T) = ``f(T)`` (its docs)."""
    lo, hi = float(lower_s), float(upper_s)
    points: list[tuple[float, float]] = []
    best: OptimalProfile | None = None
    if first_guess_s is not None and lo < first_guess_s < hi:
        s_hi, best = f(first_guess_s)
        if math.isfinite(s_hi):
            points.append((math.log(first_guess_s), math.log(max(s_hi, 1e-300))))
        if best is not None:
            hi = first_guess_s
        else:
            lo = first_guess_s
    # give up far beyond the starting upper bound (a shaper on the same base), not the lower bound alone:
    # a short move on a slow mode needs several times its bang-bang duration
    cap = 16.0 * max(float(lower_s), float(upper_s), 1e-9)
    while best is None:
        if hi > cap:
            return None
        s_hi, best = f(hi)
        if math.isfinite(s_hi):
            points.append((math.log(hi), math.log(max(s_hi, 1e-300))))
        if best is None:
            lo, hi = hi, hi * 1.25
    for _ in range(max_iterations):
        if hi - lo <= relative_tolerance * hi or s_hi >= 1.0 - relative_tolerance:
            break
        if len(points) < 2 or points[-1][0] == points[-2][0]:
            slope = -2.0
        else:
            (x0, y0), (x1, y1) = points[-2], points[-1]
            slope = (y1 - y0) / (x1 - x0) if y1 != y0 else -2.0
            slope = slope if slope < 0 else -2.0
        x, y = points[-1]
        guess = math.exp(x - y / slope) * (1.0 + 0.25 * relative_tolerance)  # aim just feasible
        width = hi - lo
        if not math.isfinite(guess):  # an LP failed (s* = inf): bisect
            guess = 0.5 * (lo + hi)
        t = min(max(guess, lo + 0.02 * width), hi - 0.02 * width)
        s_t, found = f(t)
        if math.isfinite(s_t):
            points.append((math.log(t), math.log(max(s_t, 1e-300))))
        if found is not None:
            hi, s_hi, best = t, s_t, found
        else:
            lo = t
    return best


def poles_of(modes: Sequence[tuple[float, float]]) -> list[complex]:
    """Upper poles −ζω + jω√(1 − ζ²) of (frequency_hz, damping_ratio) pairs."""
    return [2.0 * math.pi * f * complex(-z, math.sqrt(1.0 - z * z)) for f, z in modes]


@dataclass(frozen=True)
class ZeroVibrationMove:
    """Per-joint zero-vibration bases of one common duration, or the reason there are none."""

    profiles: list[OptimalProfile | None]
    duration_s: float
    lower_bound_s: float
    planning_time_s: float
    failure: str | None = None


def _lower_bound_s(distance: float, max_velocity: float, max_acceleration: float, max_jerk: float | None) -> float:
    """The time-optimal rest-to-rest duration without the vibration constraints (a lower bound)."""
    unlimited = size_bangbang(distance, max_velocity, max_acceleration).duration_s
    if max_jerk is None:
        return unlimited
    try:
        lim = Limits(max_velocity, max_acceleration, max_jerk)
        return ruckig_move([0.0], [0.0], [0.0], [distance], [lim], second_order=False).duration_s
    except (ruckig.RuckigError, ValueError):  # Ruckig refuses extreme ratios: the jerk-free bound still holds
        return unlimited


@lru_cache(maxsize=512)
def _shortest(distance: float, max_velocity: float, max_acceleration: float, max_jerk: float | None,
              poles: tuple[complex, ...], robust: bool, intervals: int, sample_period_s: float | None
              ) -> tuple[OptimalProfile | None, float]:
    """One joint's shortest zero-vibration base (zero residual of the held samples) and its lower bound; cached."""
    lower = _lower_bound_s(distance, max_velocity, max_acceleration, max_jerk)
    periods = sum(2.0 * math.pi / p.imag for p in poles)
    upper = lower + (periods if robust else 0.5 * periods)  # ZV (robust: ZVD) on the same base
    # the root is typically 0.02-0.05 of a period above the lower bound (robust: 0.15-0.3)
    guess = lower + (FIRST_GUESS_ROBUST if robust else FIRST_GUESS) * periods
    prof = zero_vibration_profile(distance, max_velocity, max_acceleration, max_jerk, poles, lower, upper,
                                  robust=robust, intervals=intervals, first_guess_s=guess)
    return _held(prof, distance, max_velocity, max_acceleration, max_jerk, poles, robust, intervals,
                 sample_period_s), lower


@lru_cache(maxsize=512)
def _at_duration(distance: float, duration_s: float, max_velocity: float, max_acceleration: float,
                 max_jerk: float | None, poles: tuple[complex, ...], robust: bool, intervals: int,
                 sample_period_s: float | None) -> OptimalProfile | None:
    """One joint's zero-vibration base of exactly ``duration_s`` (a slower joint's duration); cached."""
    grid = _grid_for(distance, max_velocity, max_acceleration, max_jerk, poles, robust, intervals)
    prof = peak_scale(distance, grid(duration_s), max_velocity, max_acceleration, max_jerk, poles, robust=robust)[1]
    return _held(prof, distance, max_velocity, max_acceleration, max_jerk, poles, robust, intervals, sample_period_s)


def _held(prof: OptimalProfile | None, distance: float, max_velocity: float, max_acceleration: float,
          max_jerk: float | None, poles: Sequence[complex], robust: bool, intervals: int,
          sample_period_s: float | None) -> OptimalProfile | None:
    """``prof`` with zero residual of its held samples at ``sample_period_s`` (no period: ``prof`` itself).

    The continuous and the held residual differ by the aliases of A(p + 2πjm/dt) (about
    1e-6 of bang-bang's at 1 kHz for a 10 Hz mode). First the minimum-norm correction of
    the levels (the LP's margin leaves room for it); when that would break a limit (a fast
    mode, a long move at a limit), one LP on the held samples' conditions at the same
    duration, and at most four more each 0.1 % longer.
    """
    if prof is None or sample_period_s is None:
        return prof
    rows = _sampled_rows(poles, prof.edges, prof.order, robust, sample_period_s)
    fixed = _checked(prof.levels, prof.distance, prof.edges, prof.order, rows, max_velocity, max_acceleration,
                     max_jerk)
    grid = _grid_for(distance, max_velocity, max_acceleration, max_jerk, poles, robust, intervals)
    for stretch in range(5):
        if fixed is not None:
            return fixed
        fixed = peak_scale(distance, grid(prof.duration_s * (1.0 + 1e-3 * stretch)), max_velocity, max_acceleration,
                           max_jerk, poles, robust=robust, sample_period_s=sample_period_s)[1]
    return fixed


@dataclass(frozen=True)
class BandLimit:
    """The band-robust condition of one joint: R(ω) ≤ ``tolerance`` (``band_residual``, in units of
    a_max/ω²) at every frequency of each (low_hz, high_hz, damping_ratio) band."""

    bands: tuple[tuple[float, float, float], ...]
    tolerance: float

    def poles(self, frequencies_hz: np.ndarray, damping_ratio: float) -> np.ndarray:
        w = 2.0 * math.pi * np.asarray(frequencies_hz, dtype=float)
        return w * complex(-damping_ratio, math.sqrt(1.0 - damping_ratio**2))


BAND_SLACK = 1e-3
"""The dense check's slack: every checked frequency within ``tolerance``·(1 + BAND_SLACK)."""
CUT_BOUND = 0.99
"""The cuts bound |z| by this fraction of the tolerance: between two faces |z| may exceed it by 1/cos(half
the angle between them), which the check's slack then absorbs after fewer rounds (costs ~1e-4 of T)."""
MAX_CUT_ROUNDS = 12
_DIRECTIONS = tuple(math.pi * k / 6.0 for k in range(6))
"""The first cuts at each LP frequency: the 12-gon around |z| ≤ bound (each row is two-sided)."""


def _first_cuts(band: BandLimit, duration_s: float) -> list[tuple[complex, float]]:
    """Octagon cuts at frequencies spaced Δω·T ≤ π/3 over each band (9 to 81 per band)."""
    cuts: list[tuple[complex, float]] = []
    for lo, hi, z in band.bands:
        count = int(min(max(math.ceil(2.0 * math.pi * (hi - lo) * duration_s / (math.pi / 3.0)) + 1, 9), 81))
        for p in band.poles(np.linspace(lo, hi, count), z):
            cuts += [(complex(p), th) for th in _DIRECTIONS]
    return cuts


def _sampled_positions(prof: OptimalProfile, sample_period_s: float) -> np.ndarray:
    """The positions the servo streams: x(min(k·dt, T)), k = 0..⌈T/dt⌉ (the last one the target)."""
    count = int(math.ceil(prof.duration_s / sample_period_s - 1e-9)) + 1
    t = np.minimum(np.arange(count) * sample_period_s, prof.duration_s)
    return prof.profile(0.0).derivatives(t, 1)[0]


def band_check(prof: OptimalProfile, band: BandLimit, max_acceleration: float, sample_period_s: float | None,
               count: int = CHECK_FREQUENCIES) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """R over each band at ``count`` frequencies: (frequencies_hz, R, damping_ratio) per band; of the held
    samples at ``sample_period_s``, else of the continuous profile (the jumps of its levels)."""
    out = []
    if sample_period_s is not None:
        x = _sampled_positions(prof, sample_period_s)
    jumps = np.diff(np.concatenate([[0.0], prof.levels, [0.0]]))
    for lo, hi, z in band.bands:
        f = band_frequencies((lo, hi), count)
        if sample_period_s is not None:
            r = held_residual(x, sample_period_s, f, z, max_acceleration)
        else:
            r = residual_of_steps(prof.edges, jumps, prof.order, f, z, max_acceleration, end_s=prof.duration_s)
        out.append((f, r, z))
    return out


def _new_cuts(prof: OptimalProfile, band: BandLimit, checked: list[tuple[np.ndarray, np.ndarray, float]],
              max_acceleration: float) -> list[tuple[complex, float]]:
    """A cut at each local maximum of R above the tolerance, facing the residual's phase there."""
    cuts = []
    for f, r, z in checked:
        over = np.flatnonzero(r > band.tolerance * (1.0 + BAND_SLACK))
        peaks = [i for i in over if (i == 0 or r[i] >= r[i - 1]) and (i == r.size - 1 or r[i] >= r[i + 1])]
        for i in peaks:
            p = complex(band.poles(f[i], z))
            row = _cut_rows([(p, 0.0)], prof.edges, prof.order)[0] + 1j * _cut_rows([(p, 0.5 * math.pi)],
                                                                                 prof.edges, prof.order)[0]
            phase = float(np.angle(row @ prof.levels))  # z = c·x with c = Re(c) + j·Im(c): the face at arg z
            cuts.append((p, phase))
    return cuts


def _passes(checked: list[tuple[np.ndarray, np.ndarray, float]], tolerance: float) -> bool:
    return all(float(np.max(r)) <= tolerance * (1.0 + BAND_SLACK) for _, r, _ in checked)


@lru_cache(maxsize=512)
def _band_limited(distance: float, max_velocity: float, max_acceleration: float, max_jerk: float | None,
                  band: BandLimit, intervals: int, sample_period_s: float | None,
                  duration_s: float | None = None) -> tuple[OptimalProfile | None, float]:
    """One joint's shortest base (or the base of exactly ``duration_s``) with R ≤ tolerance over the band.

    The LP bounds R at finitely many (frequency, direction) cuts; the planned move (its held samples at
    ``sample_period_s``) is then checked at ``CHECK_FREQUENCIES`` frequencies per band, and every local
    maximum over tolerance·(1 + BAND_SLACK) adds the cut facing its residual, until the check passes (at most
    ``MAX_CUT_ROUNDS`` rounds). Cuts only remove profiles that break the bound, so the shortest duration is kept.
    Returns the base (None: none found) and the lower bound.
    """
    lower = _lower_bound_s(distance, max_velocity, max_acceleration, max_jerk)
    edge_poles = [complex(p) for lo, hi, z in band.bands for p in band.poles(np.array([lo, hi]), z)]
    slowest = max(1.0 / lo for lo, _, _ in band.bands)
    upper = lower + 1.5 * slowest
    grid = _grid_for(distance, max_velocity, max_acceleration, max_jerk, edge_poles, True, intervals)
    cuts = _first_cuts(band, upper)  # from the move alone: a plan depends on its inputs, not on earlier plans
    bound = band.tolerance * max_acceleration * CUT_BOUND

    def at(T: float) -> tuple[float, OptimalProfile | None]:
        return peak_scale(distance, grid(T), max_velocity, max_acceleration, max_jerk, (), cuts=cuts,
                          cut_bound=bound)

    prof: OptimalProfile | None = None
    T = duration_s
    for _ in range(MAX_CUT_ROUNDS):
        if T is not None:
            prof = at(T)[1]
        if prof is None:
            if duration_s is not None:
                return None, lower
            if T is None:
                prof = _root(at, lower, upper, lower + FIRST_GUESS_ROBUST * slowest)
            else:  # the cuts added made T infeasible: the shortest is longer (cuts only remove profiles)
                prof = _root(at, T, max(upper, 1.25 * T), T * (1.0 + 2e-3))
            if prof is None:
                return None, lower
        T = prof.duration_s
        checked = band_check(prof, band, max_acceleration, sample_period_s)
        if _passes(checked, band.tolerance):
            return prof, lower
        cuts += _new_cuts(prof, band, checked, max_acceleration)
        prof = None
    return None, lower


JointModes = Sequence[tuple[float, float]] | Sequence[Sequence[tuple[float, float]]]
"""(frequency_hz, damping_ratio) pairs shared by every joint, or one list of such pairs per joint."""


def _is_pair(mode: object) -> bool:
    return (isinstance(mode, Sequence) and not isinstance(mode, str) and len(mode) == 2
            and all(isinstance(x, (int, float, np.floating, np.integer)) for x in mode))


def joint_poles(modes: JointModes, joints: int) -> list[tuple[complex, ...]]:
    """Each joint's poles: ``modes`` shared by every joint (pairs), or one list of pairs per joint."""
    if all(_is_pair(m) for m in modes):  # the shared form (an empty list: no modes)
        shared = tuple(poles_of(modes))  # type: ignore[arg-type]
        return [shared] * joints
    if len(modes) != joints:
        raise ValueError(f"modes must be (frequency_hz, damping_ratio) pairs shared by every joint, or one list of "
                         f"pairs per joint ({joints} joints), got {len(modes)} entries")
    out = []
    for j, own in enumerate(modes):
        if isinstance(own, str) or not isinstance(own, Sequence) or not all(_is_pair(m) for m in own):
            raise ValueError(f"modes[{j}] must be a list of (frequency_hz, damping_ratio) pairs, got {own!r}")
        out.append(tuple(poles_of(own)))  # type: ignore[arg-type]
    return out


def plan_zero_vibration(distances: Sequence[float], limits: Sequence[Limits], modes: JointModes,
                        *, robust: bool, intervals: int, sample_period_s: float | None,
                        bands: Sequence[BandLimit] | None = None) -> ZeroVibrationMove:
    """Every joint's shortest zero-vibration base, all stretched to the slowest joint's duration.

    ``modes``: pairs (frequency_hz, damping_ratio) shared by every joint, or one list of pairs
    per joint (each joint's residual is then zero at its own modes). ``bands``, one per joint: each
    joint's residual is bounded over its bands instead (``BandLimit``, ``_band_limited``; ``modes`` and
    ``robust`` are then unused). A joint that is not the slowest is solved again at the common duration
    (feasible: resting first keeps its residual). ``failure`` names what went wrong, if anything.
    """
    start = time.perf_counter()
    if bands is not None and len(bands) != len(distances):
        raise ValueError(f"bands must hold one BandLimit per joint ({len(distances)}), got {len(bands)}")
    poles = joint_poles(modes, len(distances)) if bands is None else [()] * len(distances)
    what = "zero-vibration" if bands is None else "band-limited"

    def shortest(j: int) -> tuple[OptimalProfile | None, float]:
        if bands is None:
            return _shortest(1.0, *unit[j], poles[j], robust, intervals, sample_period_s)  # type: ignore[misc]
        return _band_limited(1.0, *unit[j], bands[j], intervals, sample_period_s)  # type: ignore[misc]

    def at_duration(j: int, duration_s: float) -> OptimalProfile | None:
        if bands is None:
            return _at_duration(1.0, duration_s, *unit[j], poles[j], robust, intervals,  # type: ignore[misc]
                                sample_period_s)
        return _band_limited(1.0, *unit[j], bands[j], intervals, sample_period_s, duration_s)[0]  # type: ignore[misc]

    # every joint is solved for a unit distance with its limits divided by |D| (the LP is then well
    # scaled for any distance), and its levels multiplied by D afterwards
    unit = [None if d == 0.0 else (float(lim.max_velocity) / abs(d), float(lim.max_acceleration) / abs(d),
                                   None if lim.max_jerk is None else float(lim.max_jerk) / abs(d))
            for d, lim in zip(distances, limits)]
    moving = [j for j, d in enumerate(distances) if d != 0.0]
    try:
        solved = {j: shortest(j) for j in moving}
    except ProgrammeTooLarge as exc:
        return ZeroVibrationMove([], 0.0, 0.0, time.perf_counter() - start, str(exc))
    except OverflowError:  # the limits over a vanishing distance overflow the unit scaling
        shortest = min(abs(float(distances[j])) for j in moving)
        return ZeroVibrationMove([], 0.0, 0.0, time.perf_counter() - start,
                                 f"a {shortest:.3g} m move is too short for the programme's scaling")
    failed = [j for j in moving if solved[j][0] is None]
    if failed:
        return ZeroVibrationMove([], 0.0, 0.0, time.perf_counter() - start,
                                 f"no {what} profile found for joint(s) {failed} within the limits")
    duration = max((solved[j][0].duration_s for j in moving), default=0.0)  # type: ignore[union-attr]
    bound = max((solved[j][1] for j in moving), default=0.0)
    profiles: list[OptimalProfile | None] = [None] * len(distances)
    for j in moving:
        prof = solved[j][0]
        if prof is not None and prof.duration_s != duration:
            try:
                prof = at_duration(j, duration)
            except ProgrammeTooLarge as exc:
                return ZeroVibrationMove([], 0.0, 0.0, time.perf_counter() - start, str(exc))
            if prof is None:
                return ZeroVibrationMove([], 0.0, 0.0, time.perf_counter() - start,
                                         f"joint {j} has no {what} profile at the common duration "
                                         f"{duration:.6g} s")
        d = float(distances[j])
        profiles[j] = OptimalProfile(prof.edges, prof.order, prof.levels * d, d)  # type: ignore[union-attr]
    return ZeroVibrationMove(profiles, duration, bound, time.perf_counter() - start)
