"""joint_trajectory_controller's segment interpolation, against scipy's piecewise Hermite
polynomials (an independent construction of the same interpolants) and against polynomials it
must reproduce exactly."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import BPoly

from flexaxis_planner import Limits, Mode
from flexaxis_planner.laws import build_motion
from flexaxis_planner.outputs.jtc import TrajectoryPoints, jtc_interpolate, trajectory_points

RNG = np.random.default_rng(7)


def random_points(count: int, joints: int) -> TrajectoryPoints:
    times = np.cumsum(RNG.uniform(0.003, 0.05, count))
    return TrajectoryPoints(times, RNG.normal(size=(count, joints)), RNG.normal(size=(count, joints)),
                            RNG.normal(size=(count, joints)) * 30.0)


@pytest.mark.parametrize("interpolation, fields", [("quintic", 3), ("cubic", 2), ("linear", 1)])
def test_against_scipy_hermite_polynomials(interpolation, fields):
    points = random_points(12, 2)
    t = np.linspace(points.times[0], points.times[-1], 3001)[:-1]  # at the last point JTC holds it (v = 0 if not given)
    p, v, a = jtc_interpolate(points, t, interpolation=interpolation)
    for j in range(2):
        data = [points.positions[:, j], points.velocities[:, j], points.accelerations[:, j]][:fields]
        reference = BPoly.from_derivatives(points.times, np.stack(data, axis=1))
        scale = np.max(np.abs(reference(t)))
        np.testing.assert_allclose(p[:, j], reference(t), atol=1e-9 * scale)
        np.testing.assert_allclose(v[:, j], reference.derivative(1)(t), atol=1e-7 * np.max(np.abs(v[:, j])))
        if fields == 3:
            np.testing.assert_allclose(a[:, j], reference.derivative(2)(t), atol=1e-6 * np.max(np.abs(a[:, j])))
        if fields == 1:
            assert np.all(a[:, j] == 0.0)


@settings(max_examples=40, deadline=None)
@given(coefficients=st.lists(st.floats(-5, 5), min_size=6, max_size=6), degree=st.sampled_from([1, 3, 5]))
def test_reproduces_polynomials_of_its_degree(coefficients, degree):
    poly = np.polynomial.Polynomial(coefficients[: degree + 1])
    times = np.array([0.0, 0.01, 0.035, 0.04, 0.1])
    column = lambda f: f(times)[:, None]  # noqa: E731
    points = TrajectoryPoints(times, column(poly), column(poly.deriv(1)), column(poly.deriv(2)))
    kind = {1: "linear", 3: "cubic", 5: "quintic"}[degree]
    t = np.linspace(0.0, 0.1, 401)[:-1]
    p, v, _ = jtc_interpolate(points, t, interpolation=kind)
    np.testing.assert_allclose(p[:, 0], poly(t), atol=1e-9 * (1 + np.max(np.abs(poly(t)))))
    np.testing.assert_allclose(v[:, 0], poly.deriv(1)(t), atol=1e-7 * (1 + np.max(np.abs(poly.deriv(1)(t)))))


def test_before_the_first_point_and_after_the_last():
    points = TrajectoryPoints(np.array([0.1, 0.2]), np.array([[1.0], [2.0]]), np.zeros((2, 1)), np.zeros((2, 1)))
    p, v, a = jtc_interpolate(points, np.array([0.0, 0.05, 0.1, 0.3]), before=(0.0, np.array([0.0]), np.zeros(1),
                                                                               np.zeros(1)))
    assert p[0, 0] == 0.0 and p[1, 0] == pytest.approx(0.5) and p[2, 0] == 1.0 and p[3, 0] == 2.0
    assert v[3, 0] == 0.0 and a[3, 0] == 0.0
    held, _, _ = jtc_interpolate(points, np.array([0.0]))
    assert held[0, 0] == 1.0
    with pytest.raises(ValueError, match="before's time must be earlier than the first point"):
        jtc_interpolate(points, np.array([0.0]), before=(0.1, np.zeros(1), np.zeros(1), np.zeros(1)))


@pytest.mark.parametrize("law", ["zvd", "jerk", "bangbang"])
@pytest.mark.parametrize("rate_hz", [50.0, 100.0, 250.0, 500.0])
def test_points_of_a_move(law, rate_hz):
    motion = build_motion(law, np.array([0.0]), np.array([0.9]), [Limits(2.0, 4.0)], [Mode(9.8, 0.0132)], {})
    points = trajectory_points(motion, rate_hz)
    assert points.times[0] == 0.0 and points.times[-1] == motion.duration_s
    assert np.all(np.diff(points.times)[:-1] == pytest.approx(1.0 / rate_hz))
    assert 0.0 < points.times[-1] - points.times[-2] <= 1.0 / rate_hz + 1e-12
    np.testing.assert_allclose(points.positions[-1], [0.9], atol=1e-12)
    np.testing.assert_allclose(points.velocities[-1], [0.0], atol=1e-9)
    p, _, _ = jtc_interpolate(points, points.times)
    np.testing.assert_allclose(p, points.positions, atol=1e-12)


def test_bad_points():
    with pytest.raises(ValueError, match="strictly increasing"):
        TrajectoryPoints(np.array([0.0, 0.0]), np.zeros((2, 1)), np.zeros((2, 1)), np.zeros((2, 1)))
    with pytest.raises(ValueError, match="positions must be finite"):
        TrajectoryPoints(np.array([0.0]), np.array([[np.nan]]), np.zeros((1, 1)), np.zeros((1, 1)))
    with pytest.raises(ValueError, match="interpolation must be one of quintic, cubic, linear"):
        jtc_interpolate(random_points(2, 1), np.array([0.0]), interpolation="spline")
