"""Parameter combinations inside every declared range that the core cannot use are refused at set
time with a reason, never raised later in a callback (axis: loop stability and servo period against
the mode; planner: a law the core cannot design)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flexaxis_msgs_py.runtime.parameters import MAX_REASON, Param, ParameterSet
from flexaxis_planner.ros.planner_params import PLANNER_PARAMS, build_streamer
from flexaxis_sim.nodes.axis_params import AXIS_PARAMS, build_axis_model, check_axis_config

AXIS_DEFAULTS = {p.name: p.default for p in AXIS_PARAMS}
PLANNER_DEFAULTS = {p.name: p.default for p in PLANNER_PARAMS}


def axis_reason(**changes):
    params = ParameterSet(AXIS_PARAMS, check=check_axis_config)
    return params.reason(changes, {**AXIS_DEFAULTS, **changes})


def test_defaults_pass():
    assert axis_reason() is None


@pytest.mark.parametrize("changes, text", [
    ({"kv": 1e4}, "the closed loop of joint 'x' is unstable with model two_mass, kv 10000"),
    ({"stiffness_scale": [100.0]}, "servo_rate_hz 1000 is too slow for joint 'x': its mode at 131.6 Hz needs at least"),
    ({"model": "reduced", "frequency_hz": 600.0}, "its mode at 600 Hz needs at least 6000 Hz"),
])
def test_combinations_that_used_to_crash_the_axis(changes, text):
    reason = axis_reason(**changes)
    assert reason is not None and text in reason, reason


@pytest.mark.parametrize("frequency", [1.0, 9.8, 97.3])
def test_an_undamped_reduced_mode_is_accepted_and_runs(frequency):
    """damping_ratio 0 is in its declared range [0, 1): the undamped mode's poles sit on the imaginary axis, within
    their computation's round-off of it, not to its right; the stepper keeps its amplitude (no growth)."""
    changes = {"model": "reduced", "damping_ratio": [0.0], "frequency_hz": [frequency]}
    assert axis_reason(**changes) is None
    config = {**AXIS_DEFAULTS, **changes}
    stepper = build_axis_model(config, config["joints"])[0].stepper(1e-3, initial_position=0.0)
    out = [float(np.ravel(stepper.step(1e-3))[0]) for _ in range(3000)]
    assert max(map(abs, out[1000:])) <= 1.01 * max(map(abs, out[:1000])) + 1e-12  # 1 %: the ZOH grid's peaks


@settings(max_examples=60, deadline=None)
@given(model=st.sampled_from(["two_mass", "reduced"]), kv=st.floats(1e-2, 1e4), kfv=st.floats(0.0, 2.0),
       scale=st.floats(1e-3, 100.0), frequency=st.floats(0.1, 1e4), rate=st.sampled_from([250.0, 1000.0, 4000.0]))
def test_an_accepted_combination_builds_and_steps(model, kv, kfv, scale, frequency, rate):
    """Whatever the check accepts, the node can build and run: steppers at the servo period stay finite."""
    config = {**AXIS_DEFAULTS, "model": model, "kv": kv, "kfv": kfv, "stiffness_scale": [scale],
              "frequency_hz": frequency, "servo_rate_hz": rate}
    try:
        check_axis_config(config)
    except ValueError:
        return
    stepper = build_axis_model(config, config["joints"])[0].stepper(1.0 / rate, initial_position=0.0)
    for k in range(200):
        out = stepper.step(1e-3 * min(k, 50))
        assert all(math.isfinite(v) for v in np.ravel(out))


def test_a_core_failure_becomes_a_reason():
    def check(_config):
        raise IndexError("index 0 is out of bounds")

    params = ParameterSet([Param("a", 1.0, "a")], check=check)
    assert params.reason({"a": 2.0}, {"a": 2.0}) == (
        "this combination of parameters cannot be used (IndexError: index 0 is out of bounds)")


def test_reasons_never_repeat_a_whole_input():
    params = ParameterSet([Param("law", "jerk", "law", choices=("jerk", "zv"))])
    reason = params.reason({"law": "y" * 1_000_000}, {"law": "y" * 1_000_000})
    assert reason.startswith("law must be one of ['jerk', 'zv']") and len(reason) < MAX_REASON + 40
    assert len(params.reason({"z" * 10_000: 1}, {})) < 200


def test_planner_law_the_core_cannot_design_is_refused():
    """law ei with tolerance 1e-9 (inside its declared range) used to raise IndexError in the callback."""
    params = ParameterSet(PLANNER_PARAMS, check=build_streamer)
    candidate = {**PLANNER_DEFAULTS, "law": "ei", "tolerance": 1e-9}
    reason = params.reason({"tolerance": 1e-9}, candidate)
    assert reason is not None and ("tolerance" in reason or "cannot be used" in reason), reason


def test_an_ei_tolerance_too_small_to_design_is_refused_with_its_reason():
    from flexaxis_planner.ros.planner_params import PLANNER_PARAMS, build_streamer

    params = ParameterSet(PLANNER_PARAMS, check=lambda c: build_streamer(c))
    config = {p.name: p.default for p in PLANNER_PARAMS} | {"law": "ei"}
    reason = params.reason({"tolerance": 1e-9}, config | {"tolerance": 1e-9})
    # before: "IndexError: index 0 is out of bounds" through the generic catch
    assert reason is not None and "tolerance" in reason and "must be in [1e-07, 1)" in reason and "IndexError" not in reason
    assert params.reason({"tolerance": 1e-6}, config | {"tolerance": 1e-6}) is None
