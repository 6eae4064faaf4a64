"""`flexaxis launch --params` on bad files, and the merged parameter file (issue 16, item 10)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from flexaxis_sim.graph.launcher import Graph, read_params_file

BAD = {
    "python_tag": ("a: !!python/object:os.system x\n", "not a safe YAML parameter file at line 1"),
    "list": ("- 1\n- 2\n", "must map node names to parameters, got a YAML list"),
    "unclosed": ("planner: [1\n", "not a safe YAML parameter file at line 2"),
    "section": ("planner: 3\n", "section 'planner' must be a mapping"),
    "aliases": ("a: &a [x, x]\n" + "".join(f"{c}: &{c} [*{p}, *{p}]\n" for p, c in zip("abcdefghij", "bcdefghijk")) * 8,
                "aliases"),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_a_bad_params_file_is_a_clear_error(name, tmp_path):
    text, expected = BAD[name]
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    with pytest.raises(ValueError, match=expected):  # before: ConstructorError, AttributeError tracebacks
        read_params_file(path)


def test_the_cli_prints_no_traceback(tmp_path):
    path = tmp_path / "list.yaml"
    path.write_text(BAD["list"][0])
    run = subprocess.run([sys.executable, "-m", "flexaxis_planner.cli", "launch", "--params", str(path)],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and "Traceback" not in run.stderr and "got a YAML list" in run.stderr


def test_the_merged_params_file_is_removed_on_stop(tmp_path):
    graph = Graph(params_file=None, nodes=()).start()
    merged = graph.merged_params
    assert merged.is_file()
    graph.stop()
    assert not merged.exists()  # before: one flexaxis_params_*.yaml left behind per launch


# Issue 25, item 1: rcl types `-p NAME:=VALUE` with its own YAML rules (libyaml and strtod, not PyYAML's
# YAML 1.1 resolver: `1.0e6` is a float to rcl, a string to PyYAML). Each override below is read by
# rcl twice: as a node started with `--ros-args -p` (what `ros2 run` does) and through the launcher's
# command line; both must give the same type and value, or both refuse it.
OVERRIDES = [
    "probe:=3", "probe:=-3", "probe:=+3", "probe:=0", "probe:=1.0", "probe:=1.", "probe:=.5", "probe:=-2.5",
    "probe:=1e3", "probe:=1.0e6", "probe:=1.0e+6", "probe:=1.0E-6", "probe:=-2.5e-3", "probe:=.inf", "probe:=-.inf",
    "probe:=[1.0e6]", "probe:=[1, 2]", "probe:=[1.0, 2.5e3]", "probe:=[1.0e6, 2.0e+6]", "probe:=[true, false]",
    "probe:=['x','y','z']", "probe:=[x, y, z]", "probe:=[y, n]",
    "probe:=true", "probe:=True", "probe:=false", "probe:=y", "probe:=no", "probe:=on", "probe:=off",
    "probe:=zvd", "probe:='1.0'", 'probe:="true"', "probe:=a b", "probe:=/tmp/runs", "probe:=1.0.0", "probe:=1e",
    "probe:=[1, 2.0]", "max_jerk:=[1.0e6]", "max_jerk:=[1000000]", "law:=zvd", "kv:=1e1", "joints:=[x, y]",
]


def _typed_overrides(ros_args: list[str], name: str) -> tuple[str, str] | str:
    """(type, value) rcl gives parameter ``name`` of a node called planner with these ROS arguments,
    or 'refused' if rcl does not take the arguments."""
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node

    context = Context()
    try:
        rclpy.init(args=["probe", "--ros-args", *ros_args], context=context)
    except Exception:  # rcl refuses the arguments (e.g. a list of mixed types)
        return "refused"
    try:
        node = Node("planner", context=context, automatically_declare_parameters_from_overrides=True)
        try:
            param = node.get_parameter(name)
            value = param.value
            return param.type_.name, repr(list(value) if not isinstance(value, (str, bytes, bool, int, float)) else value)
        finally:
            node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


@pytest.mark.parametrize("override", OVERRIDES)
def test_the_launcher_types_every_override_as_rcl_does(override):
    from flexaxis_sim.graph.launcher import default_params_file

    name = override.split(":=", 1)[0]
    direct = _typed_overrides(["-p", override], name)
    graph = Graph(params_file=default_params_file(), ros_args=["-p", override], nodes=()).start()
    try:
        command = graph.command("planner", graph.merged_params)
        launched = _typed_overrides(command[command.index("--ros-args") + 1:], name)
    finally:
        graph.stop()
    assert launched == direct  # before: [1.0e6] a STRING_ARRAY ['1.0e6'] through the launcher, 1e3 a string


def test_a_params_file_reads_the_same_through_the_launcher(tmp_path):
    """The base file is written back as it was written: rcl reads every value of it as it reads the file."""
    from flexaxis_sim.graph.launcher import merged_params_file

    values = {"max_jerk": "[1.0e6]", "kv": "1e1", "case": "'1.0'", "joints": "[y, n]", "law": "zvd", "flag": "on",
              "servo_rate_hz": "1000.0"}
    base = tmp_path / "params.yaml"
    base.write_text("planner:\n  ros__parameters:\n" + "".join(f"    {k}: {v}\n" for k, v in values.items()))
    merged = merged_params_file(base, {"settle_s": "0.5"}, {})
    try:
        for name in values:  # before: max_jerk ['1.0e6'] and kv '1e1' strings (PyYAML's reading, quoted back)
            assert _typed_overrides(["--params-file", str(merged)], name) == \
                _typed_overrides(["--params-file", str(base)], name), name
    finally:
        merged.unlink()


PLANNER = [sys.executable, "-m", "flexaxis_planner.ros.node"]


@pytest.mark.parametrize("source", ["override", "file"])
def test_a_parameter_of_the_wrong_type_is_one_line_and_status_2(source, tmp_path):
    if source == "override":
        args = ["--ros-args", "-p", "max_jerk:=[1000000]"]  # integers for a list of floats
    else:
        path = tmp_path / "params.yaml"
        path.write_text("planner:\n  ros__parameters:\n    max_jerk: [1000000]\n")
        args = ["--ros-args", "--params-file", str(path)]
    run = subprocess.run([*PLANNER, *args], capture_output=True, text=True, timeout=60)
    assert run.returncode == 2, run.stderr  # before: status 1 and InvalidParameterTypeException's traceback
    assert "Traceback" not in run.stderr
    lines = [line for line in run.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "max_jerk takes a list of floating-point numbers" in lines[0], run.stderr
    assert "integer_array [1000000]" in lines[0], lines[0]


def test_a_set_of_the_wrong_type_at_run_time_is_refused_and_named():
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    from flexaxis_msgs_py.runtime.parameters import Param, ParameterSet

    context = Context()
    rclpy.init(args=[], context=context)
    try:
        node = Node("typed", context=context)
        params = ParameterSet([Param("max_jerk", [100.0], "Jerk limit, m/s^3.", low=0.0, per_joint=True),
                               Param("law", "jerk", "Law.", choices=("jerk", "zvd"))])
        refused: list[str] = []
        params.on_rejected = refused.append
        params.declare(node)
        (result,) = node.set_parameters([Parameter("max_jerk", value=[100])])  # what `ros2 param set` sends
        assert not result.successful and list(node.get_parameter("max_jerk").value) == [100.0]
        (result,) = node.set_parameters([Parameter("law", value=3)])
        assert not result.successful
        assert refused == ["max_jerk takes a list of floating-point numbers, e.g. [3.0] not [3] (double_array); "
                           "got integer_array [100]",
                           "law takes a string (string); got integer 3"]  # before: nothing reported
        (result,) = node.set_parameters([Parameter("law", value="zvd")])
        assert result.successful  # and the node still takes a right one
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
