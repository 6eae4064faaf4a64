"""The excitation sweep: limits and stroke on a dense grid, rest at both ends, the sweep law, refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexaxis_planner.bases.sweep import plan_sweep, sweep_motion
from flexaxis_planner.machine import Limits

DT = 1e-3
# a joint of the paper's size: 1 m/s, 10 m/s², 1000 m/s³, stroke [0, 0.5] m, standing at 0.2 m
JOINT = dict(min_position_m=0.0, max_position_m=0.5, max_velocity=1.0, max_acceleration=10.0, dt=DT)


def _dense(profile, step=2e-5):
    t = np.arange(-0.01, profile.duration_s + 0.01, step)
    return t, profile.derivatives(t, 4)


def _finite_difference_checks(t, d, step):
    """The analytic derivatives agree with the numerical derivative of the order below (O(step²) central)."""
    for r in range(1, 4):
        numeric = np.gradient(d[r - 1], step)
        scale = np.max(np.abs(d[r]))
        inner = slice(2, -2)
        assert np.max(np.abs(numeric[inner] - d[r][inner])) < 1e-3 * scale + 1e-12, f"derivative {r}"


@pytest.mark.parametrize("start_hz, end_hz, jerk, stroke_high", [
    (2.0, 40.0, None, 0.5),      # acceleration binds
    (1.0, 5.0, None, 0.5),       # velocity binds
    (2.0, 40.0, 2000.0, 0.5),    # jerk binds
    (1.0, 10.0, None, 0.2005),   # the stroke binds (0.5 mm room above)
    (30.0, 5.0, None, 0.5),      # a sweep down
])
def test_limits_and_stroke_hold_on_a_dense_grid(start_hz, end_hz, jerk, stroke_high):
    joint = dict(JOINT, max_position_m=stroke_high)
    profile = plan_sweep(0.2, start_frequency_hz=start_hz, end_frequency_hz=end_hz, duration_s=6.0,
                         max_jerk=jerk, **joint)
    t, (p, v, a, j) = _dense(profile)
    step = t[1] - t[0]
    _finite_difference_checks(t, (p, v, a, j), step)
    assert p.min() >= 0.0 and p.max() <= stroke_high
    assert np.max(np.abs(v)) <= 1.0
    assert np.max(np.abs(a)) <= 10.0
    if jerk is not None:
        assert np.max(np.abs(j)) <= jerk
    # the amplitude is not needlessly small: the binding quantity reaches at least a third of its bound
    # (the Leibniz bound adds the envelope's terms at their worst phase; they rarely align)
    used = max(np.max(np.abs(v)) / 1.0, np.max(np.abs(a)) / 10.0,
               (p.max() - 0.2) / (stroke_high - 0.2), np.max(np.abs(j)) / jerk if jerk else 0.0)
    assert used > 1.0 / 3.0


def test_starts_and_ends_at_rest_where_it_started():
    profile = plan_sweep(0.2, start_frequency_hz=2.0, end_frequency_hz=40.0, duration_s=5.0, **JOINT)
    sampled = profile.sample(DT)
    assert sampled.t[0] == 0.0 and sampled.t[-1] >= profile.duration_s
    assert np.allclose(sampled.t[1:] - sampled.t[:-1], DT)
    a_scale = np.max(np.abs(sampled.a))
    for k in (0, -1):
        assert sampled.p[k] == pytest.approx(0.2, abs=1e-12)
        assert abs(sampled.v[k]) < 1e-12 and abs(sampled.a[k]) < 1e-12 * max(a_scale, 1.0)
    # continuous at both ends: the first and last servo steps are small against the largest ones
    for name in ("p", "v", "a"):
        x = getattr(sampled, name) - (0.2 if name == "p" else 0.0)
        peak = np.max(np.abs(x))
        # at rest with w ~ 10 (t/T_e)^3: one servo period in, the motion is ~(dt/T_e)^3 of its peak
        assert abs(x[1]) < 1e-3 * peak and abs(x[-2]) < 1e-3 * peak, name
    # before and after: at rest at the centre
    assert profile.derivative(-0.5) == 0.2 and profile.derivative(profile.duration_s + 0.5, 1) == 0.0


def test_instantaneous_frequency_follows_the_linear_law_by_zero_crossings():
    start, end, total = 2.0, 40.0, 8.0
    profile = plan_sweep(0.2, start_frequency_hz=start, end_frequency_hz=end, duration_s=total, **JOINT)
    t = np.arange(0.0, total, 1e-5)
    x = profile.derivative(t) - 0.2
    inside = (t > profile.envelope_s) & (t < total - profile.envelope_s)
    sign = np.signbit(x)
    k = np.nonzero((sign[1:] != sign[:-1]) & inside[1:])[0]
    crossings = t[k] - x[k] * (t[k + 1] - t[k]) / (x[k + 1] - x[k])  # linear interpolation
    mid = 0.5 * (crossings[1:] + crossings[:-1])
    measured = 0.5 / np.diff(crossings)
    law = start + (end - start) * mid / total
    # a half period of a chirp measures the frequency at its middle up to (f'/f)²-order terms:
    # f' = 4.75 Hz/s against f >= 2 Hz gives (f'·T_half/f)² / 24 < 1e-3 relative
    assert np.max(np.abs(measured / law - 1.0)) < 2e-3
    # and the count of half periods is the integral of 2 f over the flat part
    expected = 2.0 * np.trapezoid(start + (end - start) * t[inside] / total, t[inside])
    assert abs(len(crossings) - expected) <= 2


@pytest.mark.parametrize("kwargs, names", [
    (dict(start_frequency_hz=2.0, end_frequency_hz=300.0, duration_s=5.0), "end_frequency_hz must be in (0, 250]"),
    (dict(start_frequency_hz=2.0, end_frequency_hz=40.0, duration_s=1.5), "duration_s must be >= 2 s"),
    (dict(start_frequency_hz=2.0, end_frequency_hz=40.0, duration_s=5.0, envelope_s=3.0), "duration_s must be >= 6 s"),
    (dict(start_frequency_hz=2.0, end_frequency_hz=40.0, duration_s=5.0, amplitude_m=0.01), "amplitude_m must be in"),
    (dict(start_frequency_hz=-1.0, end_frequency_hz=40.0, duration_s=5.0), "start_frequency_hz must be in (0, 250]"),
    (dict(start_frequency_hz=2.0, end_frequency_hz=40.0, duration_s=5.0, nyquist_fraction=1.5), "nyquist_fraction"),
])
def test_refusals_name_the_parameter_and_its_range(kwargs, names):
    with pytest.raises(ValueError) as err:
        plan_sweep(0.2, **JOINT, **kwargs)
    assert names in str(err.value)


def test_a_stroke_too_short_is_refused_naming_the_stroke():
    with pytest.raises(ValueError, match=r"the stroke allows an amplitude of .* below min_amplitude_m"):
        plan_sweep(0.4999995, **JOINT, start_frequency_hz=2.0, end_frequency_hz=40.0, duration_s=5.0)
    with pytest.raises(ValueError, match=r"position_m must be in \[0, 0.5\]"):
        plan_sweep(0.6, **JOINT, start_frequency_hz=2.0, end_frequency_hz=40.0, duration_s=5.0)


def test_amplitude_scales_as_the_acceleration_bound_says():
    # acceleration-bound: doubling the top frequency divides the amplitude by about four (ω² dominates)
    a = plan_sweep(0.2, **JOINT, start_frequency_hz=2.0, end_frequency_hz=20.0, duration_s=8.0).amplitude_m
    b = plan_sweep(0.2, **JOINT, start_frequency_hz=2.0, end_frequency_hz=40.0, duration_s=8.0).amplitude_m
    assert 3.5 < a / b < 4.5
    assert math.isclose(b, 10.0 / (2 * math.pi * 40.0) ** 2, rel_tol=0.15)


def test_the_motion_samples_the_sweep_and_holds_the_other_joints():
    profile = plan_sweep(0.2, start_frequency_hz=2.0, end_frequency_hz=40.0, duration_s=5.0, **JOINT)
    motion = sweep_motion(profile, np.array([0.1, 0.2, 0.3]), 1, [Limits(1.0, 10.0)] * 3)
    sampled, own = motion.sample(DT), profile.sample(DT)
    assert sampled.t.size == own.t.size
    assert np.array_equal(sampled.position[:, 1], own.p) and np.array_equal(sampled.acceleration[:, 1], own.a)
    assert np.all(sampled.position[:, 0] == 0.1) and np.all(sampled.position[:, 2] == 0.3)
    assert np.all(sampled.velocity[:, [0, 2]] == 0.0)
    with pytest.raises(ValueError, match=r"positions\[1\] must be the sweep's centre 0.2 m"):
        sweep_motion(profile, np.array([0.1, 0.25]), 1, [Limits(1.0, 10.0)] * 2)
    with pytest.raises(ValueError, match=r"joint must be an integer in \[0, 1\]"):
        sweep_motion(profile, np.array([0.1, 0.2]), 2, [Limits(1.0, 10.0)] * 2)
