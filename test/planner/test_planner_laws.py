"""plan(): sample grid, exact end, derivatives, limits, cancellation by simulation, multi-joint, multi-mode."""

from __future__ import annotations

import numpy as np
import pytest
from planner_reference import law_residual
from scipy.integrate import cumulative_trapezoid

from flexaxis_planner.filters import residual_ratio
from flexaxis_planner.filters.shapers import make_shaper
from flexaxis_planner.laws import LAW_NAMES, SHAPER_LAWS, as_modes, build_motion, plan, validate_move
from flexaxis_planner.machine import Limits, Mode

LIM = Limits(2.0, 4.0)
MODE = Mode(9.8, 0.0132)


@pytest.mark.parametrize("law", LAW_NAMES)
def test_grid_and_exact_end(law):
    dt = 1e-3
    tr = plan(law, 0.05, 0.95, LIM, MODE, dt)
    k = np.arange(tr.t.size)
    assert np.array_equal(tr.t, k * dt)
    assert tr.t[-2] < tr.duration_s <= tr.t[-1] + 1e-9 * dt
    assert tr.position[-1] == 0.95 and tr.velocity[-1] == 0.0 and tr.acceleration[-1] == 0.0 and tr.jerk[-1] == 0.0
    assert tr.position[0] == pytest.approx(0.05, abs=1e-15)
    assert abs(tr.position[-2] - 0.95) < 4.0 * dt**2 + 1e-12
    for arr in (tr.position, tr.velocity, tr.acceleration, tr.jerk):
        assert arr.shape == tr.t.shape and np.all(np.isfinite(arr)) and not arr.flags.writeable
    assert tr.law == law and tr.dt == dt


@pytest.mark.parametrize("law", LAW_NAMES)
def test_derivatives_integrate_back(law):
    """The analytic derivatives integrate to the sampled signals (trapezoid, O(dt²))."""
    dt = 1e-4
    lim = Limits(2.0, 4.0, 60.0) if law in ("sine", "square_sine", "minjerk") or law in SHAPER_LAWS else LIM
    tr = plan(law, 0.0, 0.9, lim, MODE, dt)
    p = tr.position[0] + cumulative_trapezoid(tr.velocity, tr.t, initial=0.0)
    np.testing.assert_allclose(p, tr.position, atol=1e-7)
    # trapezoid error ≤ dt/2 · total variation of the integrand (steps between samples included)
    v = cumulative_trapezoid(tr.acceleration, tr.t, initial=0.0)
    np.testing.assert_allclose(v, tr.velocity, atol=0.5 * dt * np.sum(np.abs(np.diff(tr.acceleration))) + 1e-12)
    if "jerk" in tr.metadata["promises"] or law in ("sine", "square_sine", "minjerk"):
        a = cumulative_trapezoid(tr.jerk, tr.t, initial=0.0)
        np.testing.assert_allclose(a, tr.acceleration, atol=0.5 * dt * np.sum(np.abs(np.diff(tr.jerk))) + 1e-12)


@pytest.mark.parametrize("law", [n for n in SHAPER_LAWS])
def test_shaped_residual_over_bangbang_is_the_filter_ratio(law):
    """Simulated on the mode: residual(shaped law) / residual(bang-bang base) = V of the shaper (ARCHITECTURE.md, "Measuring residual vibration")."""
    dt = 1e-4
    f_true, z = 9.8 * 1.07, 0.0132
    shaped = plan(law, 0.0, 0.9, LIM, MODE, dt)
    base = plan("bangbang", 0.0, 0.9, LIM, None, dt)
    r_shaped = law_residual(shaped.position, dt, shaped.duration_s, f_true, z, reference_time=0.0)
    r_base = law_residual(base.position, dt, base.duration_s, f_true, z, reference_time=0.0)
    shaper = make_shaper(law, 9.8, 0.0132, **({"tolerance": 0.05} if "ei" in law or law == "si" else {}))
    assert r_shaped / r_base == pytest.approx(residual_ratio(shaper, f_true, z), rel=2e-3, abs=2e-5)


@pytest.mark.parametrize("law", list(SHAPER_LAWS) + ["damped_jerk"])
def test_law_cancels_the_design_mode(law):
    """At the design mode: zero for the zero-vibration laws, at most the tolerance for EI, 3-hump EI and SI.

    The tolerance holds in the literature's V: each move's residual at its own end, over the unshaped one's.
    """
    dt = 1e-4
    tr = plan(law, 0.0, 0.9, LIM, MODE, dt)
    base = plan("bangbang", 0.0, 0.9, LIM, None, dt)
    ratio = (law_residual(tr.position, dt, tr.duration_s, 9.8, 0.0132, reference_time=0.0)
             / law_residual(base.position, dt, base.duration_s, 9.8, 0.0132, reference_time=0.0))
    own_end = (law_residual(tr.position, dt, tr.duration_s, 9.8, 0.0132)
               / law_residual(base.position, dt, base.duration_s, 9.8, 0.0132))
    if law in ("ei", "3hump_ei", "si"):
        assert 0.03 < own_end <= 0.05 * (1 + 2e-3)
    else:
        assert ratio < 2e-5


@pytest.mark.parametrize("k", [1, 2, 3])
def test_jerk_law_eq6_corrected_and_cancels(k):
    """J = A_m/T_j = A_m·f/k (eq. (6) corrected); T_j = k/f cancels the undamped mode."""
    dt = 1e-4
    mode = Mode(9.8, 0.0)
    tr = plan("jerk", 0.0, 0.9, Limits(2.0, 4.0), mode, dt, jerk_multiple=k)
    assert tr.metadata["jerk_time_s"] == pytest.approx(k / 9.8)
    assert np.max(np.abs(tr.jerk)) == pytest.approx(4.0 * 9.8 / k, rel=1e-9)
    assert law_residual(tr.position, dt, tr.duration_s, 9.8) < 1e-7


def test_jerk_limit_lowers_the_acceleration_not_the_jerk_time():
    tr = plan("jerk", 0.0, 0.9, Limits(2.0, 4.0, 20.0), Mode(9.8), 1e-4)
    assert np.max(np.abs(tr.jerk)) == pytest.approx(20.0, rel=1e-9)
    assert np.max(np.abs(tr.acceleration)) == pytest.approx(20.0 / 9.8, rel=1e-9)
    assert law_residual(tr.position, 1e-4, tr.duration_s, 9.8) < 1e-7
    explicit = plan("jerk", 0.0, 0.9, LIM, Mode(9.8), 1e-3, jerk_time_s=0.2)
    assert explicit.metadata["jerk_time_s"] == 0.2
    assert np.max(np.abs(explicit.jerk)) == pytest.approx(4.0 / 0.2, rel=1e-9)


@pytest.mark.parametrize("law", ["zvd", "ei", "si", "mzv"])
def test_jerk_limited_base_for_shapers(law):
    lim = Limits(2.0, 4.0, 30.0)
    tr = plan(law, 0.0, 0.9, lim, MODE, 1e-4)
    assert tr.metadata["base"] == "jerk_limited"
    assert "jerk" in tr.metadata["promises"]
    assert np.max(np.abs(tr.jerk)) <= 30.0 * (1 + 1e-9)
    assert np.max(np.abs(tr.jerk)) > 20.0
    base = plan("bangbang", 0.0, 0.9, lim, None, 1e-4)
    ratio = law_residual(tr.position, 1e-4, tr.duration_s, 9.8, 0.0132) / law_residual(base.position, 1e-4, base.duration_s, 9.8, 0.0132)
    assert ratio < 0.06


def test_um_zv_is_marked_and_promises_nothing():
    tr = plan("um_zv", 0.0, 0.9, LIM, MODE)
    assert tr.metadata["needs_headroom"] is True
    assert tr.metadata["promises"] == ()
    assert plan("zv", 0.0, 0.9, LIM, MODE).metadata["needs_headroom"] is False


@pytest.mark.parametrize("law", ["jerk", "zvd", "sine", "bangbang", "damped_jerk", "ei"])
def test_multi_joint_synchronised_with_per_joint_limits(law):
    lim = Limits([2.0, 1.0, 2.0], [4.0, 3.0, 1.0])
    start, target = [0.0, 0.5, -0.2], [0.9, 0.2, -0.2]
    tr = plan(law, start, target, lim, MODE, 1e-3)
    assert tr.position.shape == (tr.t.size, 3) and tr.joints_count == 3
    np.testing.assert_array_equal(tr.position[-1], target)
    np.testing.assert_array_equal(tr.position[:, 2], -0.2)
    assert np.all(np.abs(tr.velocity) <= np.array([2.0, 1.0, 2.0]) * (1 + 1e-9))
    assert np.all(np.abs(tr.acceleration) <= np.array([4.0, 3.0, 1.0]) * (1 + 1e-9))
    # both moving joints are still moving up to the end: synchronised, neither finishes early
    late = tr.t > tr.duration_s - 0.1
    assert np.all(np.max(np.abs(tr.velocity[late, :2]), axis=0) > 0)
    singles = [plan(law, s, g, Limits(v, a), MODE, 1e-3).duration_s for s, g, v, a in
               zip(start[:2], target[:2], [2.0, 1.0], [4.0, 3.0])]
    assert tr.duration_s == pytest.approx(max(singles), rel=1e-12)


def test_scalar_and_one_joint_array_shapes():
    a = plan("zv", 0.0, 0.5, LIM, MODE)
    b = plan("zv", [0.0], [0.5], LIM, MODE)
    assert a.position.ndim == 1 and b.position.shape == (a.t.size, 1)
    np.testing.assert_array_equal(a.position, b.position[:, 0])


@pytest.mark.parametrize("law", LAW_NAMES)
def test_reverse_move_mirrors(law):
    fwd = plan(law, 0.0, 0.4, LIM, MODE)
    back = plan(law, 0.4, 0.0, LIM, MODE)
    np.testing.assert_allclose(back.position, 0.4 - fwd.position, atol=1e-14)
    np.testing.assert_allclose(back.velocity, -fwd.velocity, atol=1e-13)


def test_null_move_is_one_sample_at_rest():
    tr = plan("jerk", 0.3, 0.3, LIM, MODE)
    assert tr.t.size == 1 and tr.duration_s == 0.0 and tr.position[0] == 0.3


@pytest.mark.parametrize("law", ["zv", "zvd", "jerk"])
def test_two_modes_cascade_cancels_both(law):
    modes = [Mode(9.8, 0.0), Mode(23.0, 0.0)]
    dt = 1e-4
    tr = plan(law, 0.0, 0.9, LIM, modes, dt)
    base = plan("bangbang", 0.0, 0.9, LIM, None, dt)
    for m in modes:
        r = law_residual(tr.position, dt, tr.duration_s, m.frequency_hz)
        r0 = law_residual(base.position, dt, base.duration_s, m.frequency_hz)
        assert r < 1e-4 * r0
    if law == "jerk":
        assert tr.metadata["jerk_time_s"] == pytest.approx([1 / 9.8, 1 / 23.0])
        assert np.max(np.abs(tr.jerk)) <= tr.metadata["design_jerk"][0] * (1 + 1e-9)


def _motion(law, start, target, limits=LIM, mode=MODE, sample_period_s=None, **options):
    s, g, per_joint, _ = validate_move(start, target, limits)
    return build_motion(law, s, g, per_joint, as_modes(mode), options, sample_period_s=sample_period_s)


@pytest.mark.parametrize("law", LAW_NAMES)
def test_motion_sample_is_plan_and_at_time_its_continuous_form(law):
    dt = 1e-3
    motion = _motion(law, [0.0, 0.2], [0.9, -0.1], sample_period_s=dt)  # plan samples at dt
    tr = motion.sample(dt)
    ref = plan(law, [0.0, 0.2], [0.9, -0.1], LIM, MODE, dt)
    for ours, theirs in zip((tr.position, tr.velocity, tr.acceleration, tr.jerk),
                            (ref.position, ref.velocity, ref.acceleration, ref.jerk)):
        assert np.array_equal(ours, theirs)
    p, v, a, j = motion.at_time(tr.t[:-1])
    assert np.array_equal(p, tr.position[:-1]) and np.array_equal(v, tr.velocity[:-1])
    assert np.array_equal(a, tr.acceleration[:-1]) and np.array_equal(j, tr.jerk[:-1])
    assert np.allclose(motion.derivatives(tr.t[:-1], 2)[1], motion.derivative(tr.t[:-1], 1), rtol=0, atol=1e-12)
    end = motion.at_time(motion.duration_s + 0.5)
    assert np.array_equal(end[0], [0.9, -0.1]) and not np.any(end[1]) and end[0].shape == (2,)
    with pytest.raises(ValueError, match="one-joint"):
        motion.sample(dt, scalar=True)


@pytest.mark.parametrize("law", ["jerk", "damped_jerk", "zv", "ei"])
def test_base_motion_is_the_move_without_its_filter(law):
    motion = _motion(law, 0.0, 0.9)
    base = motion.base_motion()
    assert base.filter is None and base.duration_s == motion.base_duration_s
    assert motion.duration_s == pytest.approx(base.duration_s + motion.filter.duration_s, abs=1e-12)
    tr = base.sample(1e-3, scalar=True)
    bb = motion.bangbangs[0]
    assert tr.duration_s == bb.duration_s and tr.position[-1] == 0.9
    assert np.max(np.abs(tr.acceleration)) == pytest.approx(bb.acceleration, rel=1e-12)
    if law in ("jerk", "damped_jerk"):  # the jerk laws' base keeps T1, T2 >= T_j
        assert min(bb.plateau_s, bb.coast_s) >= motion.filter.duration_s * (1 - 1e-12)
    unfiltered = _motion("bangbang", 0.0, 0.9)
    assert unfiltered.base_motion() is unfiltered
    assert _motion("zv", 0.0, 0.9, Limits(2.0, 4.0, 60.0)).bangbangs is None  # a Ruckig base
