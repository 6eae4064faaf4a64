"""Filters against independent numerics: transfer functions, ramp responses and filtered profiles."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.signal import fftconvolve

from flexaxis_planner.bases.knots import KnotProfile
from flexaxis_planner.filters import Box, Cascade, DampedBox, ImpulseShaper, damped_box_for_mode, residual_ratio
from flexaxis_planner.filters.shapers import make_shaper
from flexaxis_planner.machine import Mode


def _kernel(filt, tau):
    """h(τ) of the continuous filters under test, written out here."""
    if isinstance(filt, Box):
        return 1.0 / filt.width_s if 0 <= tau < filt.width_s else 0.0
    c = filt.decay_rate / (1 - math.exp(-filt.decay_rate * filt.width_s))
    return c * math.exp(-filt.decay_rate * tau) if 0 <= tau < filt.width_s else 0.0


@pytest.mark.parametrize("width", [0.05, 0.1, 0.37])
def test_box_transfer_is_sinc_with_zeros_at_multiples(width):
    w = np.linspace(0.1, 400.0, 3001)
    box = Box(width)
    np.testing.assert_allclose(np.abs(box.transfer(1j * w)), np.abs(np.sinc(w * width / 2 / np.pi)), atol=1e-14)
    for k in (1, 2, 3):
        assert residual_ratio(box, k / width) < 1e-14


@pytest.mark.parametrize("filt", [Box(0.1), DampedBox(0.1, 0.8), DampedBox(0.07, 12.0)])
@pytest.mark.parametrize("s", [0.0, 3.0 + 20.0j, -0.8 + 61.0j, 1e-9j])
def test_transfer_matches_numerical_laplace(filt, s):
    re = quad(lambda t: _kernel(filt, t) * (np.exp(-s * t)).real, 0, filt.width_s, epsabs=1e-14, limit=200)[0]
    im = quad(lambda t: _kernel(filt, t) * (np.exp(-s * t)).imag, 0, filt.width_s, epsabs=1e-14, limit=200)[0]
    assert complex(filt.transfer(s)) == pytest.approx(complex(re, im), abs=1e-11)


@pytest.mark.parametrize("zeta", [0.0132, 0.1, 0.4])
def test_damped_box_cancels_the_damped_mode_where_the_box_does_not(zeta):
    mode = Mode(9.8, zeta)
    damped = damped_box_for_mode(mode)
    assert residual_ratio(damped, 9.8, zeta) < 1e-12
    assert residual_ratio(Box(1 / 9.8), 9.8, zeta) > 0.5 * zeta
    assert damped_box_for_mode(Mode(9.8, 0.0)).__class__ is Box


@pytest.mark.parametrize("filt", [Box(0.1), DampedBox(0.1, 0.8), DampedBox(0.1, 40.0),
                                  Cascade([Box(0.1), make_shaper("zv", 7.0)]),
                                  Cascade([make_shaper("zvd", 20.0, 0.05), DampedBox(0.1, 0.8)])])
@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_ramp_response_matches_quadrature(filt, n):
    """H_n(x) = ∫ h(s)(x − s)^{n−1}/(n−1)! ds by quadrature; a cascade's h is Σ A_i k(s − t_i), built here."""
    if isinstance(filt, Cascade):
        cont = filt.boxes[0] if filt.boxes else filt.damped

        def h(s):
            return sum(a * _kernel(cont, s - t) for a, t in zip(filt.shaper.amplitudes, filt.shaper.times))
        corners = [t for t in filt.shaper.times] + [t + cont.width_s for t in filt.shaper.times]
    else:
        def h(s):
            return _kernel(filt, s)
        corners = [0.0, filt.duration_s]
    breaks = sorted(set(corners))
    for x in (0.3 * filt.duration_s, 0.999 * filt.duration_s, 1.7 * filt.duration_s):
        ref = sum(quad(lambda s: h(s) * (x - s) ** (n - 1) / math.factorial(n - 1), a, min(b, x),
                       epsabs=1e-15, epsrel=1e-12, limit=200)[0] for a, b in zip(breaks[:-1], breaks[1:]) if a < x)
        assert float(filt.ramp_response(n, np.array([x]))[0]) == pytest.approx(ref, rel=1e-9, abs=1e-15)


BASE = KnotProfile.build(0.2, [(0.0, 2, 4.0), (0.25, 2, -4.0), (0.4, 2, -4.0), (0.65, 2, 4.0)])


def _sampled_kernel(filt, dt):
    if isinstance(filt, ImpulseShaper):
        k = np.zeros(int(round(filt.duration_s / dt)) + 1)
        for a, t in zip(filt.amplitudes, filt.times):
            k[int(round(t / dt))] += a
        return k
    tau = (np.arange(int(math.ceil(filt.duration_s / dt)) + 1) + 0.5) * dt  # midpoint rule
    return np.array([_kernel(filt, x) for x in tau]) * dt


@pytest.mark.parametrize("filt", [ImpulseShaper([0.3, 0.5, 0.2], [0.0, 0.05, 0.12]), Box(0.1), DampedBox(0.1, 5.0)])
def test_filtered_profile_matches_numerical_convolution(filt):
    dt = 1e-5
    t = np.arange(int(1.0 / dt)) * dt
    base = BASE.derivative(t, 0)
    kernel = _sampled_kernel(filt, dt)
    # the midpoint rule evaluates the continuous convolution half a step later
    shift = 0.0 if isinstance(filt, ImpulseShaper) else dt / 2
    ref = fftconvolve(base - BASE.initial, kernel)[: t.size] + BASE.initial
    ours = filt.evaluate(BASE, t + shift, 0)
    assert np.max(np.abs(ours - ref)[int(0.05 / dt):]) < 5e-8
    ours_v = filt.evaluate(BASE, t, 1)
    fd = np.gradient(filt.evaluate(BASE, t, 0), dt)
    assert np.max(np.abs(ours_v - fd)[1:-1]) < 1e-4


def test_cascade_transfer_duration_and_peak():
    a, b = Box(0.1), Box(0.04)
    cas = Cascade([a, b])
    s = np.array([2 + 30j, 0.5j, 7.0])
    np.testing.assert_allclose(cas.transfer(s), a.transfer(s) * b.transfer(s), rtol=1e-14)
    assert cas.duration_s == pytest.approx(0.14)
    assert cas.kernel_peak == pytest.approx(1 / 0.1, rel=1e-9)  # box*box: trapezoid of height 1/max(W)


def test_impulse_convolution_merges_equal_times():
    zv = make_shaper("zv", 10.0)
    zvd = make_shaper("zvd", 10.0)
    both = zv.convolve(zv)
    np.testing.assert_allclose(both.amplitudes, zvd.amplitudes, atol=1e-15)
    np.testing.assert_allclose(both.times, zvd.times, atol=1e-15)


def test_cascade_cancels_two_modes():
    cas = Cascade([make_shaper("zv", 9.8, 0.0132), make_shaper("zvd", 31.0, 0.05)])
    assert residual_ratio(cas, 9.8, 0.0132) < 1e-12
    assert residual_ratio(cas, 31.0, 0.05) < 1e-12
    with pytest.raises(ValueError, match="at most one damped box"):
        Cascade([DampedBox(0.1, 1.0), DampedBox(0.05, 2.0)])
