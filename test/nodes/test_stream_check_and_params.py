"""Pure helpers of the nodes: stream gap detection, parameter specs, launcher overrides."""

from __future__ import annotations

import math

import pytest
import yaml

from flexaxis_msgs_py.runtime.parameters import Param, per_joint
from flexaxis_sim.graph.launcher import merged_params_file, split_overrides
from flexaxis_sim.measure.stream_check import Arrival, StreamCheck


def test_stream_check_counts_gaps_duplicates_and_out_of_order():
    check = StreamCheck(period_ns=10)
    arrivals = [check.observe(s) for s in (100, 110, 140, 140, 130, 150)]
    assert arrivals == [
        Arrival.FIRST, Arrival.IN_ORDER, Arrival.GAP, Arrival.DUPLICATE, Arrival.OUT_OF_ORDER, Arrival.IN_ORDER,
    ]
    assert check.as_values() == {"received": 4, "lost": 2, "duplicates": 1, "out_of_order": 1, "skipped": 0}
    check.restart(5150)  # a confirmed new start 500 periods on: skipped, not lost
    assert (check.received, check.lost, check.skipped, check.last_ns) == (5, 2, 499, 5150)
    check.restart(20)  # a new start on an earlier clock skips nothing
    assert (check.received, check.skipped, check.last_ns) == (6, 499, 20)
    with pytest.raises(ValueError, match="period_ns"):
        StreamCheck(period_ns=0)


@pytest.mark.parametrize(
    ("spec", "value", "reason"),
    [
        (Param("f", 1.0, "", low=0.0, low_open=True, high=10.0), 0.0, "f must be in (0, 10], got 0.0"),
        (Param("f", 1.0, "", low=0.0, low_open=True, high=10.0), math.inf, "f must be finite"),
        (Param("z", 0.1, "", low=0.0, high=1.0, high_open=True), 1.0, "z must be in [0, 1), got 1.0"),
        (Param("v", [1.0], "", low=0.0, low_open=True, high=5.0, per_joint=True), [1.0, -2.0], "v must be in (0, 5]"),
        (Param("v", [1.0], "", per_joint=True), [], "v must hold at least one value"),
        (Param("law", "zv", "", choices=("zv", "zvd")), "zx", "law must be one of ['zv', 'zvd'], got 'zx'"),
    ],
)
def test_param_check_names_parameter_and_range(spec, value, reason):
    assert reason in spec.check(value)


def test_param_check_accepts_values_in_range_and_arrays_as_rclpy_gives_them():
    import array

    spec = Param("v", [1.0], "", low=0.0, low_open=True, high=5.0, per_joint=True)
    assert spec.check(array.array("d", [1.0, 5.0])) is None
    assert "must be in" in spec.check(array.array("d", [1.0, 6.0]))
    assert per_joint([2.0], ["x", "y"], "v") == [2.0, 2.0]
    with pytest.raises(ValueError, match="v must hold 1 or 2 values"):
        per_joint([1.0, 2.0, 3.0], ["x", "y"], "v")


def test_overrides_are_merged_into_the_params_file(tmp_path):
    base = tmp_path / "base.yaml"
    base.write_text(yaml.safe_dump({"/**": {"ros__parameters": {"pacing": "realtime"}},
                                    "planner": {"ros__parameters": {"law": "jerk", "pacing": "realtime"}}}))
    common, rest = split_overrides(["-p", "pacing:=lockstep", "-r", "__ns:=/g", "-p", "kv:=12.5"])
    assert common == {"pacing": "lockstep", "kv": "12.5"} and rest == ["-r", "__ns:=/g"]  # the text rcl types
    merged = yaml.safe_load(merged_params_file(base, common, {"planner": {"law": "zvd"}}).read_text())
    assert merged["/**"]["ros__parameters"] == {"pacing": "lockstep", "kv": 12.5}
    assert merged["planner"]["ros__parameters"] == {"law": "zvd"}
