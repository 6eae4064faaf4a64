"""The names of the planner's outputs (parameter ``outputs``) and their check."""

from __future__ import annotations

from collections.abc import Sequence

OUTPUTS = ("flexaxis", "forward_command", "joint_trajectory")
"""flexaxis/setpoint; <command_controller>/commands; <trajectory_controller>/joint_trajectory."""


def check_outputs(outputs: Sequence[str]) -> tuple[str, ...]:
    """The list of outputs, checked: known names, no repeats, at least one."""
    names = tuple(outputs)
    unknown = [n for n in names if n not in OUTPUTS]
    if not names or unknown or len(set(names)) != len(names):
        raise ValueError(f"outputs must be a non-empty list of distinct names from {list(OUTPUTS)}, got {list(names)}")
    return names
