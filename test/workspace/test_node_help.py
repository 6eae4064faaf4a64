"""Each node's ``--help`` lists its parameters with defaults and ranges, from the descriptors it declares.

The node declares ``Param.descriptor()`` of every entry of its table (``ParameterSet.declare``); the help
must name each parameter with its default and carry that descriptor's description, whose text holds the
allowed range and choices. For closed ranges the descriptor's numeric range (what ``ros2 param
describe`` shows) must be the one the help prints.
"""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

from flexaxis_planner.ros.planner_params import PLANNER_PARAMS
from flexaxis_sim.nodes.axis_params import AXIS_PARAMS
from flexaxis_sim.nodes.monitor_params import MONITOR_PARAMS

NODES = {
    "flexaxis_planner.ros.node": PLANNER_PARAMS,
    "flexaxis_sim.nodes.axis_node": AXIS_PARAMS,
    "flexaxis_sim.nodes.monitor_node": MONITOR_PARAMS,
}


@pytest.mark.parametrize("module", NODES)
def test_help_lists_every_parameter_with_default_and_range(module):
    result = subprocess.run([sys.executable, "-m", module, "--help"], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    text = result.stdout
    assert "usage:" in text and "--ros-args" in text
    listed = re.findall(r"^  (\w+) \((\w+), default (.*?)(, read-only)?\)$", text, re.MULTILINE)
    assert [name for name, *_ in listed] == [p.name for p in NODES[module]]
    folded = " ".join(text.split())
    for spec, (name, kind, default, read_only) in zip(NODES[module], listed, strict=True):
        desc = spec.descriptor()
        value = spec.default
        expected = repr(value) if isinstance(value, str) else str(list(value) if isinstance(value, tuple) else value)
        assert default == expected, name
        assert bool(read_only) == desc.read_only, name
        assert " ".join(desc.description.split()) in folded, name
        for rng in (*desc.floating_point_range, *desc.integer_range):
            assert f"Allowed: [{rng.from_value:g}, {rng.to_value:g}]" in folded, name
