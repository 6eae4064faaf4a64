"""A timed path as a base (issue 29, the offline core): JTC's interpolation from the held state, each joint
through its filter's FIR, the path deviation shaping costs, and the refusals that name the point at fault."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from flexaxis_planner.bases.timed_path import path_deviation, path_refusal, sample_path, shape_path, timed_path
from flexaxis_planner.envelope import Envelope
from flexaxis_planner.filters.shapers import make_shaper
from flexaxis_planner.filters.stream import filter_taps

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


def test_a_grid_aligned_zv_is_the_mean_of_the_path_and_the_path_half_a_period_later():
    path = via_path()
    zv = make_shaper("zv", 10.0, 0.0)  # impulses at 0 and 50 ms: on the 1 ms grid, amplitudes 1/2
    taps = filter_taps(zv, DT)
    samples = sample_path(path, DT)
    shaped = shape_path(samples, [taps, taps], path.start)
    t = np.arange(shaped.shape[0]) * DT
    expected = 0.5 * path.at(t) + 0.5 * path.at(t - 0.05)
    np.testing.assert_allclose(shaped, expected, rtol=0, atol=1e-12)
    deviation = path_deviation(path, shaped, [taps, taps], DT)
    direct = np.abs(0.5 * path.at(t)[:, 0] + 0.5 * path.at(t - 0.05)[:, 0] - path.at(t - 0.025)[:, 0])
    np.testing.assert_allclose(deviation.per_joint_m, direct.max(axis=0), rtol=1e-12)
    assert deviation.added_s == pytest.approx(0.05)
    assert np.all(deviation.points_passed_m <= deviation.joint_space_m + 1e-9)  # via points within the deviation
    assert 0.0 < deviation.joint_space_m < 0.6 * 0.05  # under the distance the path covers in the filter's time


@pytest.mark.parametrize(("law", "bound"), [("zv", 0.02), ("zvd", 0.02), ("ei", None)])
def test_the_shaped_path_leaves_the_filters_share_of_the_unshaped_residual(law, bound):
    """Independent reference: the mode driven by each commanded acceleration (scipy's lsim, exact for an input
    linear between samples), the residual amplitude from the state after both have ended. A linear filter
    scales the residual by |Σ taps[n]·e^(−p·n·dt)| at the mode's pole p: at most 2 % for ZV and ZVD; for EI
    its design tolerance V = 5 %, which compares with the unshaped residual at the same instant as
    V·e^(ζω·t_N) (t_N the shaper's duration), and 1 % for the taps' linear fractional delays."""
    frequency, zeta = 9.8, 0.0132
    path = via_path()
    shaper = make_shaper(law, frequency, zeta)
    taps = filter_taps(shaper, DT)
    omega = 2 * np.pi * frequency
    if bound is None:
        bound = 0.05 * np.exp(zeta * omega * shaper.duration_s) * 1.01
    base = sample_path(path, DT)
    shaped = shape_path(base, [taps, taps], path.start)
    mode = signal.lti([[0, 1], [-omega**2, -2 * zeta * omega]], [[0], [-1]], [[1, 0]], [[0]])
    wd = omega * np.sqrt(1 - zeta**2)
    pole = -zeta * omega + 1j * wd
    fir_ratio = abs(np.sum(taps * np.exp(-pole * np.arange(taps.size) * DT)))

    def residual(acceleration: np.ndarray) -> float:
        # one sample of the rest before the path: the input ramps from it over the first period, as the FIR's
        # delay line (which holds the start state) assumes for every delayed copy
        padded = np.concatenate([[0.0], acceleration, np.zeros(shaped.shape[0] - acceleration.size + 10)])
        _, _, state = signal.lsim(mode, padded, np.arange(padded.size) * DT)
        q, dq = state[-1]
        return float(np.hypot(q, (dq + zeta * omega * q) / wd))

    for j in range(2):
        ratio = residual(shaped[:, 2, j]) / residual(base[:, 2, j])
        # the two residuals are ~1e-3 and ~1e-5 of states lsim integrates to ~1e-12: 1e-5 relative is wide
        assert ratio == pytest.approx(fir_ratio, rel=1e-5), (law, j)
        assert ratio <= bound, (law, j, ratio)


def test_a_positive_filter_keeps_the_path_within_its_peaks():
    path = via_path()
    base = sample_path(path, DT)
    for law in ("zv", "zvd", "ei", "si"):
        taps = filter_taps(make_shaper(law, 9.8, 0.0132), DT)
        shaped = shape_path(base, [taps, taps], path.start)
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
        (([0.5], [[0.1]]), "2 to 100000 points"),
        (([0.5, 1e9], [[0.1], [0.2]]), "at most 3600 s"),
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
