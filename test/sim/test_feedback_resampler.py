"""A robot's JointState onto the setpoint grid: joints by name, linear between samples, gaps left missing."""

from __future__ import annotations

import numpy as np
import pytest

from flexaxis_msgs_py.convert import EncoderSample
from flexaxis_sim.measure.feedback import FeedbackResampler

PERIOD = 1_000_000


def test_samples_in_another_order_and_off_grid_land_on_the_grid_by_name():
    resampler = FeedbackResampler(PERIOD)
    resampler.set_grid(5_000_250_000, ("x", "y"))  # grid phase 250 µs
    assert resampler.add(EncoderSample(10, ("y", "x"), np.array([0.0, 0.0]))) == []  # 10 ns is not on the grid
    # y = 2 t, x = -t (t in s) sampled at irregular instants, joints listed y first
    stamps = [1_000_000_400, 1_000_900_000, 1_003_100_000]
    out = []
    for s in stamps:
        t = s * 1e-9
        out += resampler.add(EncoderSample(s, ("y", "z", "x"), np.array([2 * t, 7.0, -t])))
    # grid times inside each span between two samples (none before the first: it follows a wide gap)
    assert [o.stamp_ns for o in out] == [1_000_250_000, 1_001_250_000, 1_002_250_000]
    for o in out:
        t = o.stamp_ns * 1e-9
        assert o.joint_names == ("x", "y")
        np.testing.assert_allclose(o.position, [-t, 2 * t], rtol=0, atol=1e-12)


def test_a_gap_wider_than_the_limit_is_not_filled_and_a_missing_joint_is_named():
    resampler = FeedbackResampler(PERIOD, max_gap_periods=5)
    resampler.set_grid(0, ("x",))
    resampler.add(EncoderSample(10 * PERIOD, ("x",), np.array([0.0])))
    out = resampler.add(EncoderSample(30 * PERIOD, ("x",), np.array([1.0])))
    assert [o.stamp_ns for o in out] == [30 * PERIOD]  # only the sample itself, on the grid
    with pytest.raises(ValueError, match=r"lacks joint\(s\) \['x'\]"):
        resampler.add(EncoderSample(31 * PERIOD, ("q",), np.array([1.0])))
