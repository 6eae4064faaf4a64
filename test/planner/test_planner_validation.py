"""Bad input raises ValueError naming the parameter and its allowed range."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexaxis_msgs_py import checks as v
from flexaxis_planner.filters import residual_ratio
from flexaxis_planner.filters.shapers import make_shaper
from flexaxis_planner.laws import LAW_NAMES, plan
from flexaxis_planner.machine import Limits, Mode
from flexaxis_planner.streamer import SetpointStreamer

LIM = Limits(2.0, 4.0)
MODE = Mode(9.8, 0.0132)
BAD_NUMBERS = [math.nan, math.inf, -math.inf, "1.0", None, True]


@pytest.mark.parametrize("value", BAD_NUMBERS)
def test_require_finite_rejects_non_numbers(value):
    with pytest.raises(ValueError, match="speed"):
        v.require_finite("speed", value)


def test_require_functions_accept_and_normalise():
    assert v.require_finite("x", np.float32(1.5)) == 1.5
    assert v.require_positive("x", 3) == 3.0
    assert v.require_positive("x", math.inf, allow_inf=True) == math.inf
    assert v.require_nonnegative("x", 0.0) == 0.0
    assert v.require_damping("z", 0.0) == 0.0
    assert v.require_tolerance("tol", 0.05) == 0.05
    assert v.require_int("k", np.int64(3), minimum=1) == 3
    assert v.require_choice("law", "zv", ("zv", "zvd")) == "zv"
    assert v.require_band("band", (1.0, 2.0), contains=1.5) == (1.0, 2.0)
    arr = v.require_vector("start", [1, 2])
    assert arr.dtype == float and not arr.flags.writeable


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: v.require_positive("max_velocity", 0.0), r"max_velocity must be finite and > 0, got 0.0"),
        (lambda: v.require_positive("max_velocity", -1.0), r"max_velocity must be finite and > 0"),
        (lambda: v.require_damping("damping_ratio", 1.2), r"damping_ratio must be in \[0, 1\), got 1.2"),
        (lambda: v.require_damping("damping_ratio", 1.0), r"damping_ratio must be in \[0, 1\)"),
        (lambda: v.require_damping("damping_ratio", -0.1), r"damping_ratio must be in \[0, 1\)"),
        (lambda: v.require_tolerance("tolerance", 0.0), r"tolerance must be in \(0, 1\)"),
        (lambda: v.require_tolerance("tolerance", 1.0), r"tolerance must be in \(0, 1\)"),
        (lambda: v.require_int("jerk_multiple", 0, minimum=1), r"jerk_multiple must be an integer in \[1, inf\]"),
        (lambda: v.require_int("jerk_multiple", 1.0), r"jerk_multiple must be an integer"),
        (lambda: v.require_choice("law", "zz", ("zv",)), r"law must be one of zv; got 'zz'"),
        (lambda: v.require_band("band_hz", (12.0, 15.0), contains=9.8), r"band_hz must contain the nominal"),
        (lambda: v.require_band("band_hz", (12.0, 11.0)), r"band_hz must satisfy low < high"),
        (lambda: v.require_band("band_hz", (1.0,)), r"band_hz must be a pair"),
        (lambda: v.require_vector("start", [1.0, math.nan]), r"start must be finite"),
        (lambda: v.require_vector("start", [[1.0]]), r"start must be a scalar or a non-empty 1-D"),
        (lambda: v.require_known_options("law 'zv'", {"foo": 1}, ()), r"unknown option\(s\) foo for law 'zv'"),
    ],
)
def test_require_messages_name_parameter_and_range(call, message):
    with pytest.raises(ValueError, match=message):
        call()


@pytest.mark.parametrize("field", ["max_velocity", "max_acceleration", "max_jerk"])
@pytest.mark.parametrize("bad", [0.0, -2.0, math.nan, -math.inf])
def test_limits_reject_zero_negative_and_non_finite(field, bad):
    kwargs = {"max_velocity": 2.0, "max_acceleration": 4.0, "max_jerk": 50.0, field: bad}
    with pytest.raises(ValueError, match=field):
        Limits(**kwargs)


def test_limits_infinite_jerk_means_none_and_arrays_are_per_joint():
    assert Limits(1.0, 2.0, math.inf).max_jerk is None
    with pytest.raises(ValueError, match="max_velocity"):
        Limits(math.inf, 2.0)
    lim = Limits([1.0, 2.0], 3.0)
    assert lim.joints_count == 2
    assert [j.max_velocity for j in lim.per_joint(2)] == [1.0, 2.0]
    with pytest.raises(ValueError, match="common length"):
        Limits([1.0, 2.0], [3.0, 4.0, 5.0])
    with pytest.raises(ValueError, match="max_acceleration"):
        Limits(1.0, [3.0, -1.0])


@pytest.mark.parametrize("freq", [0.0, -9.8, math.nan, math.inf])
def test_mode_rejects_bad_frequency(freq):
    with pytest.raises(ValueError, match=r"frequency_hz must be finite and > 0"):
        Mode(freq, 0.0)


@pytest.mark.parametrize("zeta", [-0.01, 1.0, 1.5, math.nan])
def test_mode_rejects_bad_damping(zeta):
    with pytest.raises(ValueError, match=r"damping_ratio must be in \[0, 1\)"):
        Mode(9.8, zeta)


def test_make_shaper_bad_input():
    with pytest.raises(ValueError, match=r"shaper must be one of zv, zvd"):
        make_shaper("zz", 9.8)
    with pytest.raises(ValueError, match=r"frequency_hz must be finite and > 0"):
        make_shaper("zv", 0.0)
    with pytest.raises(ValueError, match=r"damping_ratio must be in \[0, 1\)"):
        make_shaper("zvd", 9.8, 1.0)
    with pytest.raises(ValueError, match=r"tolerance must be in \(0, 1\)"):
        make_shaper("ei", 9.8, tolerance=1.5)
    with pytest.raises(ValueError, match=r"unknown option\(s\) tolerance for shaper 'zv'"):
        make_shaper("zv", 9.8, tolerance=0.1)
    with pytest.raises(ValueError, match=r"band_hz must contain the nominal frequency"):
        make_shaper("si", 9.8, band_hz=(10.0, 12.0))
    with pytest.raises(ValueError, match=r"frequency_hz must be finite and > 0"):
        residual_ratio(make_shaper("zv", 9.8), -1.0)
    with pytest.raises(ValueError, match=r"damping_ratio must be in \[0, 1\)"):
        residual_ratio(make_shaper("zv", 9.8), 9.8, 2.0)


def test_plan_bad_input():
    with pytest.raises(ValueError, match=r"law must be one of bangbang, jerk"):
        plan("trapezoid", 0.0, 1.0, LIM, MODE)
    with pytest.raises(ValueError, match=r"mode is required for law 'zv'"):
        plan("zv", 0.0, 1.0, LIM)
    with pytest.raises(ValueError, match=r"dt must be finite and > 0"):
        plan("zv", 0.0, 1.0, LIM, MODE, dt=0.0)
    with pytest.raises(ValueError, match=r"target must be finite"):
        plan("jerk", 0.0, math.nan, LIM, MODE)
    with pytest.raises(ValueError, match=r"start must be finite"):
        plan("jerk", math.inf, 0.0, LIM, MODE)
    with pytest.raises(ValueError, match=r"same length"):
        plan("jerk", [0.0, 0.0], [1.0], LIM, MODE)
    with pytest.raises(ValueError, match=r"limits describe 3 joints but the move has 2"):
        plan("jerk", [0.0, 0.0], [1.0, 1.0], Limits([1.0, 1.0, 1.0], 4.0), MODE)
    with pytest.raises(ValueError, match=r"unknown option\(s\) jerk_multiple for law 'zvd'"):
        plan("zvd", 0.0, 1.0, LIM, MODE, jerk_multiple=2)
    with pytest.raises(ValueError, match=r"jerk_multiple must be an integer in \[1, inf\]"):
        plan("jerk", 0.0, 1.0, LIM, MODE, jerk_multiple=0)
    with pytest.raises(ValueError, match=r"jerk_time_s must be finite and > 0"):
        plan("jerk", 0.0, 1.0, LIM, MODE, jerk_time_s=-0.1)
    with pytest.raises(ValueError, match=r"tolerance must be in \(0, 1\)"):
        plan("ei", 0.0, 1.0, LIM, MODE, tolerance=0.0)
    with pytest.raises(ValueError, match=r"band_hz must contain the nominal frequency"):
        plan("si", 0.0, 1.0, LIM, MODE, band_hz=(1.0, 2.0))
    with pytest.raises(ValueError, match=r"mode must be a Mode"):
        plan("zv", 0.0, 1.0, LIM, [9.8])
    with pytest.raises(ValueError, match=r"limits must be a Limits"):
        plan("zv", 0.0, 1.0, (2.0, 4.0), MODE)
    with pytest.raises(ValueError, match=r"at most one damped box"):
        plan("damped_jerk", 0.0, 1.0, LIM, [Mode(9.8, 0.02), Mode(25.0, 0.05)])


def test_streamer_bad_input():
    with pytest.raises(ValueError, match=r"law must be one of"):
        SetpointStreamer("nope", 0.0, LIM, MODE)
    with pytest.raises(ValueError, match=r"mode is required for law 'jerk'"):
        SetpointStreamer("jerk", 0.0, LIM)
    with pytest.raises(ValueError, match=r"joints_count must be an integer in \[1, inf\]"):
        SetpointStreamer("jerk", 0, LIM, MODE)
    s = SetpointStreamer("jerk", [0.0, 0.0], LIM, MODE)
    with pytest.raises(ValueError, match=r"target must have 2 element"):
        s.set_goal([1.0])
    with pytest.raises(ValueError, match=r"target must be finite"):
        s.set_goal([1.0, math.nan])


def test_every_law_name_is_accepted():
    for law in LAW_NAMES:
        tr = plan(law, 0.0, 0.1, LIM, MODE)
        assert tr.law == law
