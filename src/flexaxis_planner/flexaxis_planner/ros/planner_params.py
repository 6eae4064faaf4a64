"""Parameters of the planner node, and the streamer they build."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from flexaxis_msgs_py.pacing import PACINGS
from flexaxis_msgs_py.runtime.parameters import Config, Param, per_joint
from flexaxis_msgs_py.runtime.realtime import REALTIME_PARAMS
from flexaxis_planner.laws import LAW_NAMES
from flexaxis_planner.laws import law_options as options_of_law
from flexaxis_planner.machine import Limits, Mode
from flexaxis_planner.outputs.names import check_outputs
from flexaxis_planner.streamer import SetpointStreamer

PLANNER_PARAMS = (
    Param("law", "jerk", "Motion law of the next move.", choices=LAW_NAMES),
    Param("frequency_hz", 9.8, "Mode frequency the law is tuned to, Hz.", low=0.0, low_open=True, high=1e4),
    Param("damping_ratio", 0.0132, "Mode damping ratio the law is tuned to.", low=0.0, high=1.0, high_open=True),
    Param("jerk_multiple", 1, "Jerk time T_j = k / frequency_hz for the jerk laws.", low=1, high=100),
    Param("tolerance", 0.05, "Vibration tolerance of the EI and SI shapers.", low=0.0, high=1.0, low_open=True, high_open=True),
    Param("insensitivity", 0.3, "SI band half-width, as a fraction of frequency_hz.", low=0.0, high=0.9, low_open=True),
    Param("joints", ["x"], "Joint names, in the order of every setpoint.", read_only=True),
    Param("max_velocity", [2.0], "Velocity limit, m/s.", low=0.0, low_open=True, high=1e3, per_joint=True),
    Param("max_acceleration", [4.0], "Acceleration limit, m/s^2.", low=0.0, low_open=True, high=1e5, per_joint=True),
    Param("max_jerk", [100.0], "Jerk limit, m/s^3, held by every law; 0 for no jerk limit (every joint).", low=0.0, high=1e8, per_joint=True),
    Param("min_position", [0.0], "Lower end of the stroke, m.", low=-1e3, high=1e3, per_joint=True),
    Param("max_position", [1.0], "Upper end of the stroke, m.", low=-1e3, high=1e3, per_joint=True),
    Param("initial_position", [0.0], "Position held at start, m.", low=-1e3, high=1e3, per_joint=True, read_only=True),
    Param("servo_rate_hz", 1000.0, "Servo rate, Hz.", low=0.0, low_open=True, high=1e5, read_only=True),
    Param("pacing", "realtime", "realtime: wall-clock ticks; lockstep: the next setpoint goes out when the encoder answers.", choices=PACINGS, read_only=True),
    Param("lockstep_window", 32, "Lockstep: setpoints sent ahead of the encoder's answers.", low=1, high=1000, read_only=True),
    Param("lockstep_hold_s", 2.0, "Lockstep: free-running time after the reference stops, s.", low=0.0, high=600.0),
    Param("case", "", "Label of the moves that follow (e.g. a test case), copied into the move events."),
    Param("outputs", ["flexaxis"], "Where setpoints go: flexaxis (flexaxis/setpoint), forward_command (<command_controller>/commands), joint_trajectory (<trajectory_controller>/joint_trajectory).", read_only=True),
    Param("command_controller", "forward_position_controller", "forward_command output: the controller whose <name>/commands takes the positions.", read_only=True),
    Param("trajectory_controller", "joint_trajectory_controller", "joint_trajectory output: the controller whose <name>/joint_trajectory takes each move.", read_only=True),
    Param("trajectory_rate_hz", 100.0, "joint_trajectory output: points per second of a move (README: what JTC's interpolation costs each law).", low=1.0, high=1e4, read_only=True),
    *REALTIME_PARAMS,
)


def stroke_of(config: Config, joints: Sequence[str]) -> tuple[list[float], list[float]]:
    """(low, high) ends of the stroke per joint; ValueError unless low < high for every joint."""
    low = per_joint(config["min_position"], joints, "min_position")
    high = per_joint(config["max_position"], joints, "max_position")
    for name, lo, hi in zip(joints, low, high):
        if not lo < hi:
            raise ValueError(f"min_position must be < max_position for joint {name!r}, got [{lo:g}, {hi:g}]")
    return low, high


def build_streamer(config: Config, start: Sequence[float] | np.ndarray | None = None) -> SetpointStreamer:
    """The streamer of a configuration, at rest at ``start`` (default: ``initial_position``).

    ValueError names the parameter at fault.
    """
    joints = list(config["joints"])
    stroke_of(config, joints)
    check_outputs(config.get("outputs", ["flexaxis"]))
    if start is None:
        start = per_joint(config["initial_position"], joints, "initial_position")
    limits = Limits(
        max_velocity=np.array(per_joint(config["max_velocity"], joints, "max_velocity")),
        max_acceleration=np.array(per_joint(config["max_acceleration"], joints, "max_acceleration")),
        max_jerk=jerk_limit(per_joint(config["max_jerk"], joints, "max_jerk")),
    )
    mode = Mode(config["frequency_hz"], config["damping_ratio"])
    return SetpointStreamer(
        config["law"],
        np.asarray(start, dtype=float),
        limits,
        mode,
        1.0 / config["servo_rate_hz"],
        **law_options(config),
    )


def jerk_limit(values: Sequence[float]) -> np.ndarray | None:
    """The per-joint jerk limit, or None when every value is 0 (no jerk limit); ValueError for a mix."""
    arr = np.asarray(values, dtype=float)
    if np.all(arr == 0.0):
        return None
    if np.any(arr == 0.0):
        raise ValueError(f"max_jerk must be 0 (no jerk limit) for every joint or > 0 for every joint, got {arr.tolist()}")
    return arr


def law_options(config: Config) -> dict[str, Any]:
    """The options of the configured law (only those the law takes)."""
    f, x = config["frequency_hz"], config["insensitivity"]
    every = {
        "jerk_multiple": int(config["jerk_multiple"]),
        "tolerance": config["tolerance"],
        "band_hz": (f * (1 - x), f * (1 + x)),
    }
    accepted = options_of_law(config["law"])
    return {k: v for k, v in every.items() if k in accepted}
