"""Base profiles against Ruckig (an independent time-optimal planner) and the paper's formulas."""

from __future__ import annotations

import math

import numpy as np
import pytest
import ruckig
from hypothesis import given, settings
from hypothesis import strategies as st
from planner_reference import law_residual

from flexaxis_planner.bases.bangbang import size_bangbang, stretch_bangbang
from flexaxis_planner.bases.jerk_limited import ruckig_move, trajectory_state
from flexaxis_planner.laws import plan
from flexaxis_planner.machine import Limits, Mode


def _ruckig(distance, v, a, j, start=(0.0, 0.0, 0.0)):
    otg, inp, traj = ruckig.Ruckig(1), ruckig.InputParameter(1), ruckig.Trajectory(1)
    inp.current_position, inp.current_velocity, inp.current_acceleration = [start[0]], [start[1]], [start[2]]
    inp.target_position, inp.target_velocity, inp.target_acceleration = [start[0] + distance], [0.0], [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v], [a], [j]
    assert otg.calculate(inp, traj) in (ruckig.Result.Working, ruckig.Result.Finished)
    return traj


def _ruckig_samples(traj, t):
    rows = [traj.at_time(float(x)) for x in t]
    return tuple(np.array([r[i][0] for r in rows]) for i in range(3))


@settings(max_examples=40, deadline=None)
@given(d=st.floats(1e-4, 5.0), v=st.floats(0.05, 5.0), a=st.floats(0.1, 50.0))
def test_bangbang_is_time_optimal_like_ruckig_second_order(d, v, a):
    base = size_bangbang(d, v, a)
    traj = _ruckig(d, v, a, math.inf)
    assert base.duration_s == pytest.approx(traj.duration, rel=1e-9, abs=1e-12)
    assert base.distance == pytest.approx(d, rel=1e-12)


def test_bangbang_samples_equal_ruckig():
    tr = plan("bangbang", 0.1, 1.0, Limits(2.0, 4.0), dt=1e-3)
    p, v, a = _ruckig_samples(_ruckig(0.9, 2.0, 4.0, math.inf, (0.1, 0, 0)), tr.t[:-1])
    np.testing.assert_allclose(tr.position[:-1], p, atol=1e-12)
    np.testing.assert_allclose(tr.velocity[:-1], v, atol=1e-12)


@pytest.mark.parametrize("distance, v_max", [(0.9, 2.0), (0.9, 1.2), (0.5, 3.0), (2.0, 1.0)])
def test_jerk_law_equals_ruckig_when_the_acceleration_plateau_exists(distance, v_max):
    """Long moves: the box-shaped base is Ruckig's 7-segment profile with j = a_max/T_j, sample for sample."""
    mode = Mode(9.8, 0.0)
    tr = plan("jerk", 0.0, distance, Limits(v_max, 4.0), mode, dt=1e-3)
    traj = _ruckig(distance, v_max, 4.0, 4.0 * 9.8)
    assert tr.duration_s == pytest.approx(traj.duration, rel=1e-9)
    p, v, a = _ruckig_samples(traj, tr.t[:-1])
    np.testing.assert_allclose(tr.position[:-1], p, atol=1e-9)
    np.testing.assert_allclose(tr.velocity[:-1], v, atol=1e-9)
    np.testing.assert_allclose(tr.acceleration[:-1], a, atol=1e-9)


@pytest.mark.parametrize("distance", [0.01, 0.03, 0.06])
def test_short_moves_keep_jerk_phases_at_tj_and_still_cancel(distance):
    """No acceleration plateau: the jerk law lowers the acceleration but keeps T_j, so it still cancels;
    Ruckig's time-optimal profile for the same jerk shortens the phases and leaves vibration."""
    f = 9.8
    dt = 1e-4
    tr = plan("jerk", 0.0, distance, Limits(2.0, 4.0), Mode(f, 0.0), dt=dt)
    tj = 1.0 / f
    moving = np.abs(tr.jerk) > 1e-9
    edges = np.flatnonzero(np.diff(moving.astype(int)))
    runs = np.diff(edges)[::2] * dt
    np.testing.assert_allclose(runs, tj, atol=2 * dt)
    assert np.max(np.abs(tr.acceleration)) < 4.0
    ours = law_residual(tr.position, dt, tr.duration_s, f)
    traj = _ruckig(distance, 2.0, 4.0, 4.0 * f)
    grid = np.arange(int(math.ceil(traj.duration / dt)) + 1) * dt
    naive = _ruckig_samples(traj, grid)[0]
    naive_res = law_residual(naive, dt, traj.duration, f)
    assert ours < 1e-4 * naive_res
    assert naive_res > 1e-3 * distance


@settings(max_examples=30, deadline=None)
@given(p=st.floats(-1, 1), v=st.floats(-1.9, 1.9), a=st.floats(-3.9, 3.9), target=st.floats(-1, 1),
       second_order=st.booleans())
def test_ruckig_knots_follow_ruckig_at_time(p, v, a, target, second_order):
    lim = Limits(2.0, 4.0, 30.0)
    move = ruckig_move([p, 0.0], [v, 0.0], [a, 0.0], [target, 0.3], [lim, lim], second_order=second_order)
    t = np.linspace(0.0, move.duration_s, 257)[1:-1]
    for k in range(t.size):
        rp, rv, ra = trajectory_state(move, t[k])
        for dof, prof in enumerate(move.profiles):
            assert prof.derivative(t[k], 0) == pytest.approx(rp[dof], abs=1e-9)
            assert prof.derivative(t[k], 1) == pytest.approx(rv[dof], abs=1e-9)
            if not second_order:
                assert prof.derivative(t[k], 2) == pytest.approx(ra[dof], abs=1e-8)
    for prof, goal in zip(move.profiles, (target, 0.3)):
        end = prof.state(move.duration_s + 0.5)
        assert end[0] == pytest.approx(goal, abs=1e-12)
        assert max(abs(x) for x in end[1:]) < 1e-12


@settings(max_examples=40, deadline=None)
@given(d=st.floats(1e-3, 3.0), v=st.floats(0.1, 3.0), a=st.floats(0.5, 20.0), w=st.sampled_from([0.0, 0.05, 0.1]),
       stretch=st.floats(1.0, 3.0))
def test_stretched_base_has_exact_duration_and_distance_within_limits(d, v, a, w, stretch):
    minimum = size_bangbang(d, v, a, w)
    total = minimum.duration_s * stretch
    b = stretch_bangbang(d, v, a, total, w)
    assert b.duration_s == pytest.approx(total, rel=1e-9)
    assert b.distance == pytest.approx(d, rel=1e-9)
    assert b.acceleration <= a * (1 + 1e-12)
    assert b.peak_velocity <= v * (1 + 1e-9)
    assert b.plateau_s >= w * (1 - 1e-12) and b.coast_s >= w * (1 - 1e-9)


@pytest.mark.parametrize("law", ["sine", "square_sine", "minjerk"])
@pytest.mark.parametrize("limits", [Limits(2.0, 4.0), Limits(0.3, 4.0), Limits(2.0, 4.0, 20.0)])
def test_smooth_laws_take_the_shortest_duration(law, limits):
    tr = plan(law, 0.0, 0.9, limits, dt=1e-5)
    peaks = [np.max(np.abs(tr.velocity)) / limits.max_velocity, np.max(np.abs(tr.acceleration)) / limits.max_acceleration]
    if limits.max_jerk is not None:
        peaks.append(np.max(np.abs(tr.jerk)) / limits.max_jerk)
    assert max(peaks) == pytest.approx(1.0, abs=1e-6)
    assert max(peaks) <= 1.0 + 1e-9


def test_minjerk_is_eq3():
    tr = plan("minjerk", 0.0, 0.9, Limits(2.0, 4.0), dt=1e-3)
    tf, x = tr.duration_s, 0.9
    t = tr.t[:-1]
    eq3 = 30 * t**3 * x / tf**5 * (t**2 / 5 - tf * t / 2 + tf**2 / 3)
    np.testing.assert_allclose(tr.position[:-1], eq3, atol=1e-14)
