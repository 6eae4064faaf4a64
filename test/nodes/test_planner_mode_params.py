"""The planner node's mode parameters: one value or one per joint, per-joint modes and tables, refusals, retune."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexaxis_msgs_py.runtime.parameters import parameters_help
from flexaxis_planner.ros.planner_params import MODE_PARAMS_HELP, PLANNER_PARAMS, build_streamer, retune_changes

XYZ = {"joints": ["x", "y", "z"], "frequency_hz": [9.8, 14.0, 23.0], "modes.z.frequency_hz": [23.0, 41.0],
       "modes.z.damping_ratio": [0.01, 0.02], "mode_table.x.position": [0.0, 0.5, 1.0],
       "mode_table.x.frequency_hz": [11.0, 9.8, 8.4], "law": "zv"}


@pytest.fixture
def planner(ros_context):
    from rclpy.parameter import Parameter

    from flexaxis_planner.ros.node import PlannerNode

    made = []

    def make(overrides):
        node = PlannerNode(context=ros_context,
                           parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])
        made.append(node)
        return node

    yield make
    for node in made:
        node.close()
        node.destroy_node()


def designed(node) -> None:
    """Realtime pacing designs a change in the worker and applies it on a tick: wait for it, take it."""
    if node._design is not None:
        node._design.future.result(timeout=60.0)
        node._take_design()
    assert node._design is None


def test_frequency_takes_one_value_or_one_per_joint(planner):
    one = planner({"joints": ["x", "y"], "frequency_hz": 9.8})
    assert one.config["frequency_hz"] == 9.8
    info = one.streamer.set_goal([0.2, 0.1])
    assert info.metadata["modes"] == [(9.8, 0.0132)] and "joint_modes" not in info.metadata
    node = planner(XYZ)
    info = node.streamer.set_goal([0.9, 0.1, 0.05])
    x_mode = (float(np.interp(0.9, [0.0, 0.5, 1.0], [11.0, 9.8, 8.4])), 0.0132)
    assert info.metadata["joint_modes"] == [[x_mode], [(14.0, 0.0132)], [(23.0, 0.01), (41.0, 0.02)]]


@pytest.mark.parametrize(("name", "value", "reason"), [
    ("mode_table.x.position", [0.0, 0.7, 0.6], "mode_table.x.position must be strictly increasing"),
    ("mode_table.x.position", [0.0, math.nan, 1.0], "mode_table.x.position must be finite"),
    ("mode_table.x.frequency_hz", [11.0, 0.0, 8.4], "mode_table.x.frequency_hz"),
    ("frequency_hz", [9.8, 14.0], "frequency_hz must hold 1 or 3 values"),
    ("frequency_hz", -2.0, "frequency_hz must be in (0, 10000]"),
    ("modes.y.frequency_hz", [14.0, -1.0], "modes.y.frequency_hz"),
    ("modes.z.damping_ratio", [0.01, 0.02, 0.03], "modes.z.damping_ratio must hold 1 or 2 values"),
    ("tolerance", [0.05, 0.1], "tolerance must hold 1 or 3 values"),
])
def test_bad_mode_parameters_are_refused_by_name_and_the_old_value_kept(planner, name, value, reason):
    from rclpy.parameter import Parameter

    node = planner(XYZ)
    before = node.get_parameter(name).value
    (result,) = node.set_parameters([Parameter(name, value=value)])
    assert not result.successful and reason in result.reason
    after = node.get_parameter(name).value
    assert (after is None and before is None) or list(np.atleast_1d(after)) == list(np.atleast_1d(before))
    assert node.params.rejections[-1] == result.reason


def test_a_good_change_applies_to_the_next_move(planner):
    from rclpy.parameter import Parameter

    node = planner(XYZ)
    (result,) = node.set_parameters([Parameter("modes.y.frequency_hz", value=[15.5])])
    assert result.successful
    designed(node)
    info = node.streamer.set_goal([0.5, 0.1, 0.05])
    assert info.metadata["joint_modes"][1] == [(15.5, 0.0132)]


def test_set_joint_mode_is_the_validated_retune_path(planner):
    node = planner(XYZ)
    assert node.set_joint_mode("y", 13.0, 0.03) is None
    assert list(node.get_parameter("modes.y.frequency_hz").value) == [13.0]
    assert node.set_joint_mode("z", 25.0, 0.015) is None  # the first mode only: the second stays
    assert list(node.get_parameter("modes.z.frequency_hz").value) == [25.0, 41.0]
    assert node.set_joint_mode("x", 8.0, 0.02, position_m=0.9) is None  # the table entry nearest 0.9 m
    assert list(node.get_parameter("mode_table.x.frequency_hz").value) == [11.0, 9.8, 8.0]
    reason = node.set_joint_mode("y", -1.0, 0.03)
    assert "modes.y.frequency_hz" in reason and list(node.get_parameter("modes.y.frequency_hz").value) == [13.0]
    assert "position_m is required" in node.set_joint_mode("x", 8.0, 0.02)
    designed(node)
    info = node.streamer.set_goal([1.0, 0.1, 0.05])
    assert info.metadata["joint_modes"] == [[(8.0, 0.02)], [(13.0, 0.03)], [(25.0, 0.015), (41.0, 0.02)]]


def test_retune_changes_without_a_node():
    config = {spec.name: spec.default for spec in PLANNER_PARAMS} | XYZ
    build_streamer(config)
    assert retune_changes(config, "y", 12.0, 0.01) == {"modes.y.frequency_hz": [12.0], "modes.y.damping_ratio": [0.01]}
    with pytest.raises(ValueError, match="joint must be one of"):
        retune_changes(config, "w", 12.0, 0.01)


def test_help_lists_the_per_joint_mode_parameters():
    text = parameters_help(PLANNER_PARAMS + MODE_PARAMS_HELP)
    for name in ("modes.<joint>.frequency_hz", "mode_table.<joint>.position", "mode_table.<joint>.damping_ratio"):
        assert name in text
    assert "one per joint" in text


def test_the_launcher_passes_per_joint_lists_and_dotted_mode_names_through(tmp_path):
    import yaml

    from flexaxis_sim.graph.launcher import merged_params_file, split_overrides

    common, _ = split_overrides(["-p", "joints:=['x','y','z']", "-p", "frequency_hz:=[9.8,14.0,23.0]",
                                 "-p", "modes.z.frequency_hz:=[23.0,41.0]", "-p", "mode_table.x.position:=[0.0,1.0]"])
    text = merged_params_file(None, common, {}).read_text()
    assert "'y'" in text  # written as given: rcl would read a bare y as a boolean
    values = yaml.safe_load(text)["/**"]["ros__parameters"]
    assert values == {"joints": ["x", "y", "z"], "frequency_hz": [9.8, 14.0, 23.0],
                      "modes.z.frequency_hz": [23.0, 41.0], "mode_table.x.position": [0.0, 1.0]}
