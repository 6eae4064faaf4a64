"""A long timed path's interpolation and its shaped samples against an independent evaluation (issue 29's
planning figure: the array code that plans a 1000-point path must give the path JTC's interpolation gives).

The reference is scipy's: ``BPoly.from_derivatives`` (the quintic or cubic Hermite segments, in Bernstein form)
for the path, and Σ A_i · path(t − t_i) for its ZVD-shaped samples. Neither evaluation is exact; the tolerance
is the sum of their round-off bounds, each from the conditioning of its own representation:

- the knots (truncated powers): each jump of derivative m at a point is a difference of the two segments'
  derivatives there, so it carries a round-off of eps times the magnitudes summed in them (S_m, below), and a
  jump's error reaches derivative r at time t as S_m · (t − t_k)^(m−r)/(m−r)!;
- the Bernstein form: the r-th derivative on a segment of length T is n!/(n−r)!/T^r times r-th differences of
  the coefficients, each at most 2^r·max|b| in size, so its round-off is at most eps·(n + 1)·2^r·max|b|·n!/(n−r)!/T^r.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.interpolate import BPoly, PPoly

from flexaxis_planner.bases import knots as knots_module
from flexaxis_planner.bases.knots import KnotProfile
from flexaxis_planner.bases.timed_path import sample_path, shape_path, timed_path
from flexaxis_planner.filters.shapers import make_shaper

DT = 1e-3
STRIDE = 7
"""Every 7th servo sample is compared (the bounds' sums are (samples x points) arrays)."""
EPS = float(np.finfo(float).eps)
FACTORIAL = np.array([math.factorial(k) for k in range(8)], dtype=float)


def long_points(count: int = 1000) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``count`` points of a slow cosine over 10 s (0.2 Hz, ±0.3 m) from 0.01 s on, at rest at the last one."""
    t = np.linspace(0.01, 10.0, count)
    w = 2 * np.pi * 0.2
    p, v, a = 0.5 - 0.3 * np.cos(w * t), 0.3 * w * np.sin(w * t), 0.3 * w * w * np.cos(w * t)
    p[-1], v[-1], a[-1] = p[-2], 0.0, 0.0
    return t, p, v, a


def reference(times: np.ndarray, fields: list[np.ndarray], start: np.ndarray) -> BPoly:
    """scipy's Hermite interpolation from ``start`` (p, v, a at time 0) through the points' fields."""
    x = np.concatenate([[0.0], times])
    y = np.stack([np.concatenate([[start[k]], f]) for k, f in enumerate(fields)], axis=1)
    return BPoly.from_derivatives(x, y, orders=2 * len(fields) - 1, extrapolate=False)


def knot_round_off(ref: BPoly, t: np.ndarray, order: int) -> np.ndarray:
    """eps · Σ_k Σ_m S_m(k)·R_{m−order}(t − x_k): the knots' round-off bound (module docstring), S_m(k) the
    magnitudes summed in the jump of derivative m at breakpoint k (the left segment's terms at its end, the
    right one's at its start, the held positions)."""
    x = ref.x
    c = PPoly.from_bernstein_basis(ref).c[::-1]  # c[j, segment]: coefficient of τ^j
    degree = c.shape[0] - 1
    span = np.diff(x)
    scale = np.zeros((x.size, degree + 1))
    for m in range(degree + 1):
        scale[1:, m] += sum(FACTORIAL[j] / FACTORIAL[j - m] * np.abs(c[j]) * span ** (j - m) for j in range(m, degree + 1))
        scale[:-1, m] += FACTORIAL[m] * np.abs(c[m])
    scale[:, 0] += np.abs(ref(x, extrapolate=True))
    since = np.maximum(t[:, None] - x[None, :], 0.0) * (t[:, None] >= x[None, :])
    return EPS * sum((since ** (m - order) / FACTORIAL[m - order]) @ scale[:, m] for m in range(order, degree + 1))


def bernstein_round_off(ref: BPoly, t: np.ndarray, order: int) -> np.ndarray:
    """eps·(n + 1)·2^r·max|b|·n!/(n − r)!/T^r on the segment holding each t (module docstring)."""
    n = ref.c.shape[0] - 1
    segment = np.clip(np.searchsorted(ref.x, t, side="right") - 1, 0, ref.x.size - 2)
    biggest = np.max(np.abs(ref.c), axis=0)[segment]
    span = np.diff(ref.x)[segment]
    return EPS * (n + 1) * 2**order * biggest * FACTORIAL[n] / FACTORIAL[n - order] / span**order


@pytest.mark.parametrize("interpolation", ["quintic", "cubic"])
def test_a_1000_point_path_is_scipys_hermite_interpolation_to_the_round_off_of_both(interpolation):
    times, p, v, a = long_points()
    fields = [p, v, a] if interpolation == "quintic" else [p, v]
    start = np.array([0.2, 0.0, 0.0])
    path = timed_path(times, *(f[:, None] for f in fields), start=start[:, None])
    assert path.interpolation == interpolation
    samples = sample_path(path, DT)[::STRIDE]
    t = np.arange(0, samples.shape[0] * STRIDE, STRIDE) * DT
    ref = reference(times, fields, start)
    for order in range(3):
        expected = ref.derivative(order)(t) if order else ref(t)
        bound = knot_round_off(ref, t, order) + bernstein_round_off(ref, t, order)
        error = np.abs(samples[:, order, 0] - expected)
        assert np.all(error <= bound), (order, float(np.max(error / bound)))
        # a round-off bound, not a loose one: over the first second 1e-8 of the field's peak, at the end (the
        # knots' error grown by (t − t_k)^5/120 from the first point's jerk steps) still 1e-4 of it
        peak = float(np.abs(expected).max())
        assert float(bound[t <= 1.0].max()) < 1e-8 * peak and float(bound.max()) < 1e-4 * peak


def test_the_zvd_shaped_path_is_the_weighted_sum_of_scipys_path_delayed_to_each_impulse():
    times, p, v, a = long_points()
    start = np.array([0.2, 0.0, 0.0])
    path = timed_path(times, p[:, None], v[:, None], a[:, None], start=start[:, None])
    shaper = make_shaper("zvd", 9.8, 0.0132)
    shaped = shape_path(path, [shaper], DT)[::STRIDE]
    t = np.arange(0, shaped.shape[0] * STRIDE, STRIDE) * DT
    ref = reference(times, [p, v, a], start)
    end = ref.x[-1]
    for order in range(3):
        expected = np.zeros_like(t)
        bound = np.zeros_like(t)
        for weight, delay in zip(shaper.amplitudes, shaper.times):
            u = t - delay
            inside = (u >= 0.0) & (u <= end)
            value = np.where(u < 0.0, start[order], 0.0) + np.where(u > end, p[-1] if order == 0 else 0.0, 0.0)
            value[inside] = (ref.derivative(order) if order else ref)(u[inside])
            expected += weight * value
            clipped = np.clip(u, 0.0, end)
            bound += abs(weight) * (knot_round_off(ref, clipped, order) + bernstein_round_off(ref, clipped, order))
        error = np.abs(shaped[:, order, 0] - expected)
        assert np.all(error <= bound), (order, float(np.max(error / bound)))


def direct_round_off(profile: KnotProfile, t: np.ndarray, order: int) -> np.ndarray:
    """eps · (knots + 1) · Σ_k |c_k| R_{m_k − order}(t − t_k): the bound of a sum of that many terms."""
    x = t[:, None] - profile.times[None, :]
    power = profile.orders[None, :] - order
    active = (x >= 0.0) & (power >= 0)
    terms = np.where(active, np.abs(np.where(active, x, 0.0)) ** np.maximum(power, 0) / FACTORIAL[np.maximum(power, 0)], 0.0)
    return EPS * (profile.times.size + 1) * (terms @ np.abs(profile.coefficients) + (abs(profile.initial) if order == 0 else 0.0))


@pytest.mark.parametrize("summed", ["walked", "in blocks"])
@pytest.mark.parametrize("breakpoints", [1, 2, 31, 32, 33, 64, 65, 200])
def test_the_table_of_any_profile_is_its_global_sum_at_every_breakpoint(breakpoints, summed, monkeypatch):
    """Block sizes and their edges: random knots of orders 0…5, several at one time, a non-zero start; the
    table's derivatives at each breakpoint (right limits) against ``direct_derivative``'s global sum, the
    table walked knot by knot (a point move's) and summed in blocks (a long path's) alike."""
    if summed == "in blocks":
        monkeypatch.setattr(knots_module, "_WALK_KNOTS", 0)
    rng = np.random.default_rng(breakpoints)
    times = np.sort(rng.uniform(0.0, 2.0, breakpoints))
    knots = [(float(times[i]), int(m), float(rng.normal())) for i in range(breakpoints) for m in
             rng.choice(6, size=int(rng.integers(1, 4)), replace=False)]
    profile = KnotProfile.build(0.3, knots)
    tau, table = profile._table
    np.testing.assert_array_equal(tau, np.unique(times))
    for order in range(table.shape[1]):
        direct = profile.direct_derivative(tau, order)
        bound = 2.0 * direct_round_off(profile, tau, order)  # both sides evaluate the same sum
        assert np.all(np.abs(table[:, order] - direct) <= bound), order
    # and between the breakpoints through the table's Taylor expansion
    t = np.sort(rng.uniform(-0.1, 2.1, 300))
    for order in range(4):
        np.testing.assert_array_less(np.abs(profile.derivative(t, order) - profile.direct_derivative(t, order)),
                                     2.0 * direct_round_off(profile, t, order) + 1e-300)
