"""A timed path as a base (issue 29, the offline core): JTC's interpolation from the held state, each joint
through its filter's FIR, the path deviation shaping costs, and the refusals that name the point at fault."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from flexaxis_planner.bases.timed_path import MAX_DURATION_S, MAX_POINTS, mean_delay_s, path_deviation, path_refusal, sample_path, shape_path, timed_path
from flexaxis_planner.envelope import Envelope
from flexaxis_planner.filters.shapers import make_shaper
from flexaxis_planner.outputs.jtc import jtc_interpolate

DT = 1e-3
REST = np.zeros((3, 1))


def minimum_jerk(t: np.ndarray, distance: float, duration: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq. (3)'s quintic: p, v, a of a rest-to-rest move."""
    s = np.clip(t / duration, 0.0, 1.0)
    p = distance * (10 * s**3 - 15 * s**4 + 6 * s**5)
    v = distance / duration * (30 * s**2 - 60 * s**3 + 30 * s**4)
    a = distance / duration**2 * (60 * s - 180 * s**2 + 120 * s**3)
    return p, v, a


def envelope(joints: int = 1, v_max: float = 2.0, a_max: float = 8.0) -> Envelope:
    names = [f"j{k}" for k in range(joints)]
    return Envelope.of(names, [-1.0] * joints, [1.0] * joints, [v_max] * joints, [a_max] * joints)


def via_path():
    """Two joints: out, across (a via point), back down, cubic (p and v at each point, rest at the ends)."""
    times = [0.4, 0.9, 1.4, 1.8]
    positions = [[0.0, 0.2], [0.3, 0.35], [0.6, 0.2], [0.6, 0.0]]
    velocities = [[0.3, 0.3], [0.6, 0.0], [0.3, -0.4], [0.0, 0.0]]
    return timed_path(times, positions, velocities, start=np.zeros((3, 2)))


def test_quintic_points_of_a_quintic_reproduce_it_from_the_held_state():
    times = np.array([0.25, 0.5, 0.75, 1.0])
    p, v, a = minimum_jerk(times, 0.5, 1.0)
    path = timed_path(times, p[:, None], v[:, None], a[:, None], start=REST)
    assert path.interpolation == "quintic"
    samples = sample_path(path, DT)
    t = np.arange(samples.shape[0]) * DT
    for field, exact in enumerate(minimum_jerk(t, 0.5, 1.0)):  # O(1) values through degree-5 sums: ~1e-15
        np.testing.assert_allclose(samples[:, field, 0], exact, rtol=0, atol=1e-12)


def test_the_knot_bases_are_jtcs_interpolation():
    path = via_path()
    t = np.arange(0, 2.0, 1e-3)
    p, v, a = jtc_interpolate(path.points, t, interpolation="cubic", before=(0.0, *path.start))
    samples = path.at(t)
    # the knots carry a Taylor state across 5 points of O(1) values: round-off ~1e-15
    for field, expected in enumerate((p, v, a)):
        np.testing.assert_allclose(samples[:, field], expected, rtol=0, atol=1e-12)


def test_zv_is_the_weighted_sum_of_the_path_and_the_path_half_a_damped_period_later():
    path = via_path()
    zv = make_shaper("zv", 9.8, 0.0132)
    shaped = shape_path(path, [zv, zv], DT)
    t = np.arange(shaped.shape[0]) * DT
    expected = sum(amp * path.at(t - at) for amp, at in zip(zv.amplitudes, zv.times))
    np.testing.assert_allclose(shaped, expected, rtol=0, atol=1e-12)
    assert mean_delay_s(zv) == pytest.approx(float(zv.amplitudes @ zv.times), rel=1e-12)
    deviation = path_deviation(path, shaped, [zv, zv], DT)
    direct = np.abs(expected[:, 0] - path.at(t - float(zv.amplitudes @ zv.times))[:, 0])
    np.testing.assert_allclose(deviation.per_joint_m, direct.max(axis=0), rtol=1e-12)
    assert deviation.added_s == pytest.approx(zv.duration_s)
    assert np.all(deviation.points_passed_m <= deviation.joint_space_m + 1e-9)  # via points within the deviation
    assert 0.0 < deviation.joint_space_m < 0.6 * zv.duration_s  # under the distance covered in the filter's time


@pytest.mark.parametrize("law", ["zv", "zvd", "ei"])
@pytest.mark.parametrize("true_hz", [9.8, 8.5])
def test_the_shaped_path_leaves_the_filter_ratio_of_the_unshaped_residual(law, true_hz):
    """Independent reference: the mode's residual after an acceleration a(t) that has ended is
    |∫ a(τ)·e^(−pτ) dτ| up to a common factor (p the mode's pole), integrated here by adaptive quadrature
    between the breakpoints of the shaped acceleration. A linear filter scales it by |F(p)|/F(0): at the
    tuned mode under 2 % for ZV and ZVD, and for EI its tolerance V = 5 % as a ratio at the same instant,
    V·e^(ζω·t_N)."""
    from scipy.integrate import quad

    design_hz, zeta = 9.8, 0.0132
    path = via_path()
    shaper = make_shaper(law, design_hz, zeta)
    omega = 2 * np.pi * true_hz
    pole = complex(-zeta * omega, omega * np.sqrt(1 - zeta**2))
    breaks = np.unique(np.concatenate([[0.0], path.points.times]))
    shifted = np.unique(np.concatenate([breaks + at for at in shaper.times]))

    def residual(acceleration, edges) -> float:
        total = 0j
        for lo, hi in zip(edges[:-1], edges[1:]):  # smooth pieces (quad's nodes are inside each)
            for part, take in ((1, np.real), (1j, np.imag)):
                value, _ = quad(lambda t: take(acceleration(t) * np.exp(-pole * t)), lo, hi,
                                epsabs=1e-13, epsrel=1e-11, limit=200)
                total += part * value
        return abs(total)

    expected = float(shaper.residual_ratio(true_hz, zeta))
    for j in range(2):
        base, shaped = path.bases[j], shaper.prepare(path.bases[j])
        ratio = residual(lambda t: shaped.derivative(t, 2), shifted) / residual(lambda t: base.derivative(t, 2), breaks)
        # quadrature of O(1) smooth pieces to 1e-11 relative, 1e-13 absolute, against residuals of ~1e-2
        assert ratio == pytest.approx(expected, rel=1e-6, abs=1e-9), (law, j)
        if true_hz == design_hz:
            assert ratio <= (0.02 if law != "ei" else 0.05 * np.exp(zeta * omega * shaper.duration_s) * (1 + 1e-9))


def test_a_positive_filter_keeps_the_path_within_its_peaks():
    path = via_path()
    base = shape_path(path, [None, None], DT)
    for law in ("zv", "zvd", "ei", "si"):
        shaper = make_shaper(law, 9.8, 0.0132)
        shaped = shape_path(path, [shaper, shaper], DT)
        for field in (1, 2):
            assert np.all(np.abs(shaped[:, field]).max(axis=0) <= np.abs(base[:, field]).max(axis=0) + 1e-12), law
        assert envelope(2).violation(shaped, DT) is None


def test_bad_points_get_one_reason_naming_the_rule():
    start = REST
    cases = [
        (([0.5, 0.4], [[0.1], [0.2]]), "point 1 at 0.4 s follows 0.5 s"),
        (([0.5, np.nan], [[0.1], [0.2]]), "finite and >= 0 s"),
        (([0.5, 1.0], [[0.1], [np.nan]]), "positions of point 1 must be finite"),
        (([0.5, 1.0], [[0.1, 0.0], [0.2, 0.0]]), "positions must have 2 point(s) of 1 joint(s)"),
        (([0.5], [[0.1]]), f"2 to {MAX_POINTS} points"),
        (([0.5, 1e9], [[0.1], [0.2]]), f"at most {MAX_DURATION_S:g} s"),
        (([0.0, 1.0], [[0.1], [0.2]]), "the first point is at 0 s but 0.1 m from where the axis is"),
    ]
    for (times, positions), text in cases:
        with pytest.raises(ValueError, match=text.replace("(", r"\(").replace(")", r"\)")):
            timed_path(times, positions, start=start)
    with pytest.raises(ValueError, match="the last point must be at rest"):
        timed_path([0.5, 1.0], [[0.1], [0.2]], [[0.1], [0.3]], start=start)
    with pytest.raises(ValueError, match="accelerations without velocities"):
        timed_path([0.5, 1.0], [[0.1], [0.2]], None, [[0.0], [0.0]], start=start)


def test_a_path_past_the_limits_or_with_linear_corners_is_refused_at_its_first_point_at_fault():
    assert path_refusal(via_path(), sample_path(via_path(), DT), envelope(2), DT) is None
    fast = timed_path([0.4, 0.5, 1.5], [[0.0], [0.5], [0.5]], [[0.0], [0.0], [0.0]], start=REST)
    reason = path_refusal(fast, sample_path(fast, DT), envelope(), DT)
    assert reason is not None and reason.startswith("point 1 at 0.5 s:"), reason
    linear = timed_path([0.5, 1.0, 1.5], [[0.1], [0.2], [0.2]], start=REST)
    reason = path_refusal(linear, sample_path(linear, DT), envelope(), DT)
    assert reason is not None and reason.startswith("point 0 at 0.5 s:") and "linear interpolation" in reason, reason
