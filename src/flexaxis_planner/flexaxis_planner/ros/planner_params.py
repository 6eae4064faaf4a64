"""Parameters of the planner node, and the streamer they build.

The machine's modes are the contract's one description (``flexaxis_msgs_py.mode_description``):
``frequency_hz``, ``damping_ratio`` (one value or one per joint), ``modes.<joint>.*`` and
``mode_table.<joint>.*`` (declared for each joint); ``jerk_multiple``, ``tolerance`` and
``insensitivity`` take one value or one per joint too. Each move is tuned to each joint's mode
at that joint's end point.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from flexaxis_msgs_py.mode_description import JointModes, joint_modes_from_parameters, mode_params
from flexaxis_msgs_py.pacing import PACINGS
from flexaxis_msgs_py.runtime.parameters import Config, Param, per_joint
from flexaxis_msgs_py.runtime.realtime import REALTIME_PARAMS
from flexaxis_planner.laws import LAW_NAMES
from flexaxis_planner.laws import law_options as options_of_law
from flexaxis_planner.envelope import Envelope
from flexaxis_planner.filters.shapers import exported_designs
from flexaxis_planner.machine import Limits
from flexaxis_planner.outputs.names import check_outputs
from flexaxis_planner.law_table import law_row
from flexaxis_planner.retune import RETUNE_PARAMS, RetuneSettings
from flexaxis_planner.ros.stream_input import GOALS, INPUTS
from flexaxis_planner.streamer import SetpointStreamer

PLANNER_PARAMS = (
    Param("law", "jerk", "Motion law of the next move.", choices=LAW_NAMES),
    Param("frequency_hz", 9.8, "Mode frequency the law is tuned to, Hz; one value for all joints or one per joint "
          "(modes.<joint>.frequency_hz replaces it for that joint).", low=0.0, low_open=True, high=1e4, dynamic=True),
    Param("damping_ratio", 0.0132, "Mode damping ratio the law is tuned to; one value for all joints or one per joint.",
          low=0.0, high=1.0, high_open=True, dynamic=True),
    Param("jerk_multiple", 1, "Jerk time T_j = k / frequency_hz for the jerk laws; one value or one per joint.",
          low=1, high=100, dynamic=True),
    Param("tolerance", 0.05, "Vibration tolerance of the EI and SI shapers; one value or one per joint.",
          low=0.0, high=1.0, low_open=True, high_open=True, dynamic=True),
    Param("insensitivity", 0.3, "SI band half-width, as a fraction of frequency_hz; one value or one per joint "
          "(a joint with a mode_table: the band also covers the frequencies the move crosses).",
          low=0.0, high=0.9, low_open=True, dynamic=True),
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
    Param("max_path_deviation", 0.0, "Timed paths: the largest deviation, m (joint space), the law's shaping may "
          "cost a path (shaped against the path delayed by the filter's mean delay); a path beyond it is refused; "
          "0 for no limit.", low=0.0, high=1e3),
    Param("case", "", "Label of the moves that follow (e.g. a test case), copied into the move events."),
    Param("outputs", ["flexaxis"], "Where setpoints go: flexaxis (flexaxis/setpoint), forward_command (<command_controller>/commands), joint_trajectory (<trajectory_controller>/joint_trajectory).", read_only=True),
    Param("command_controller", "forward_position_controller", "forward_command output: the controller whose <name>/commands takes the positions.", read_only=True),
    Param("trajectory_controller", "joint_trajectory_controller", "joint_trajectory output: the controller whose <name>/joint_trajectory takes each move.", read_only=True),
    Param("trajectory_rate_hz", 100.0, "joint_trajectory output: points per second of a move (README: what JTC's interpolation costs each law).", low=1.0, high=1e4, read_only=True),
    Param("input", "goals", "Where motion comes from: goals (flexaxis/goal), stream_forward_command (Float64MultiArray "
          "on stream_topic, joint order from joints), stream_joint_trajectory (one-point JointTrajectory messages on "
          "stream_topic, joints by name). Changes only at rest (refused while moving).", choices=INPUTS),
    Param("stream_topic", "flexaxis/command_stream", "Stream inputs: the topic the commands come on (remap a teleop or "
          "servo publisher onto it).", read_only=True),
    Param("stream_timeout_s", 0.5, "Stream inputs: no command for this long names the stream stale, s (the output "
          "holds the last command and settles).", low=0.0, low_open=True, high=600.0),
    *RETUNE_PARAMS,
    *REALTIME_PARAMS,
)
MODE_PARAMS_HELP = tuple(mode_params(["<joint>"]))
"""The per-joint mode parameters, as ``--help`` lists them (declared for each joint in ``joints``)."""


def joint_params(config: Config) -> list[Param]:
    """The parameters declared for each joint of ``config["joints"]`` (``modes.<joint>.*``, ``mode_table.<joint>.*``)."""
    return mode_params(list(config["joints"]))


def joint_modes(config: Config) -> list[JointModes]:
    """Every joint's modes from the configuration; ValueError names the parameter and its rule."""
    return joint_modes_from_parameters(list(config["joints"]), config)


def stroke_of(config: Config, joints: Sequence[str]) -> tuple[list[float], list[float]]:
    """(low, high) ends of the stroke per joint; ValueError unless low < high for every joint."""
    low = per_joint(config["min_position"], joints, "min_position")
    high = per_joint(config["max_position"], joints, "max_position")
    for name, lo, hi in zip(joints, low, high):
        if not lo < hi:
            raise ValueError(f"min_position must be < max_position for joint {name!r}, got [{lo:g}, {hi:g}]")
    return low, high


def check_planner_config(config: Config) -> None:
    """Every cross-parameter rule of the planner (the streamer it builds, the retune settings); ValueError names the parameter.

    Builds the streamer, so it designs the law's filter (an SI design takes a second): :func:`check_planner_settings`
    is the part that takes no time.
    """
    build_streamer(config)
    retune_settings(config)
    check_input(config)


def check_planner_settings(config: Config) -> None:
    """The planner's cross-parameter rules that take no time: all of :func:`check_planner_config` but the design.

    Stroke, outputs, limits, the modes per joint, the law's options and the retune settings; what only the design
    can tell (a law the core cannot design with these modes and options) is left to :func:`build_streamer`.
    ValueError names the parameter.
    """
    _streamer_arguments(config, None)
    retune_settings(config)
    check_input(config)


def check_input(config: Config) -> None:
    """A command stream needs a law whose filter has positive impulses (the stream's limits kept), and goes out
    tick by tick (``flexaxis``, ``forward_command``), not as whole moves (``joint_trajectory``); ValueError."""
    kind = config.get("input", GOALS)
    if kind == GOALS:
        return
    if not law_row(config["law"]).positive:
        raise ValueError(f"law must have a positive filter while input is {kind!r}, got {config['law']!r} "
                         "(its negative impulses would carry the stream beyond its velocity and acceleration limits)")
    if "joint_trajectory" in config.get("outputs", ()):
        raise ValueError(f"outputs must be flexaxis and/or forward_command while input is {kind!r}, got "
                         f"{list(config['outputs'])} (joint_trajectory sends whole moves; a stream has none)")


def retune_settings(config: Config) -> list[RetuneSettings]:
    """Each joint's retune settings (``retune`` one value or one per joint)."""
    count = len(config["joints"])
    return [RetuneSettings.from_config(config, j, count) for j in range(count)]


def build_streamer(config: Config, start: Sequence[float] | np.ndarray | None = None) -> SetpointStreamer:
    """The streamer of a configuration, at rest at ``start`` (default: ``initial_position``).

    ValueError names the parameter at fault.
    """
    args, options = _streamer_arguments(config, start)
    return SetpointStreamer(*args, **options)


def _streamer_arguments(config: Config, start: Sequence[float] | np.ndarray | None) -> tuple[tuple, dict[str, Any]]:
    """The streamer's arguments and law options, every parameter checked on the way (no design yet)."""
    joints = list(config["joints"])
    low, high = stroke_of(config, joints)
    check_outputs(config.get("outputs", ["flexaxis"]))
    held = "initial_position" if start is None else "the position held"
    if start is None:
        start = per_joint(config["initial_position"], joints, "initial_position")
    for name, x, lo, hi in zip(joints, np.asarray(start, dtype=float), low, high):
        if not lo <= x <= hi:  # no setpoint outside the stroke: a stroke must hold where the axis is
            raise ValueError(f"min_position/max_position [{lo:g}, {hi:g}] m of joint {name!r} must contain "
                             f"{held}, {x:g} m")
    limits = Limits(
        max_velocity=np.array(per_joint(config["max_velocity"], joints, "max_velocity")),
        max_acceleration=np.array(per_joint(config["max_acceleration"], joints, "max_acceleration")),
        max_jerk=jerk_limit(per_joint(config["max_jerk"], joints, "max_jerk")),
    )
    args = (config["law"], np.asarray(start, dtype=float), limits, joint_modes(config), 1.0 / config["servo_rate_hz"])
    return args, {"envelope": Envelope.of_limits(joints, low, high, limits), **law_options(config)}


def designs_for(config: Config, start: Sequence[float] | np.ndarray | None = None) -> list:
    """The shaper designs the configuration's streamer needs, as plain values (``filters.shapers.exported_designs``):
    what a design process hands back to the planner (ValueError names the parameter, as ``build_streamer``)."""
    build_streamer(config, start)
    return exported_designs()


def jerk_limit(values: Sequence[float]) -> np.ndarray | None:
    """The per-joint jerk limit, or None when every value is 0 (no jerk limit); ValueError for a mix."""
    arr = np.asarray(values, dtype=float)
    if np.all(arr == 0.0):
        return None
    if np.any(arr == 0.0):
        raise ValueError(f"max_jerk must be 0 (no jerk limit) for every joint or > 0 for every joint, got {arr.tolist()}")
    return arr


def law_options(config: Config) -> dict[str, Any]:
    """The options of the configured law (only those the law takes), each one value or one per joint.

    ``insensitivity`` x is the SI band (f(1 − x), f(1 + x)) around each joint's tuned frequency f.
    """
    joints = list(config["joints"])
    every = {
        "jerk_multiple": _one_or_per_joint(config, "jerk_multiple", joints, int),
        "tolerance": _one_or_per_joint(config, "tolerance", joints, float),
        "band_fraction": _one_or_per_joint(config, "insensitivity", joints, float),
    }
    accepted = options_of_law(config["law"])
    return {k: v for k, v in every.items() if k in accepted}


def _one_or_per_joint(config: Config, name: str, joints: Sequence[str], kind: type) -> Any:
    """Parameter ``name`` as one value (for every joint) or a list of one per joint; ValueError otherwise."""
    value = config[name]
    if isinstance(value, (str, bytes, bool)) or value is None:
        raise ValueError(f"{name} must be a number or a list of numbers, got {value!r}")
    values = [value] if np.ndim(value) == 0 else per_joint(list(value), joints, name)
    if kind is int and any(float(v) != int(v) for v in values):
        raise ValueError(f"{name} must hold whole numbers, got {list(values)}")
    return [kind(v) for v in values] if len(set(values)) > 1 else kind(values[0])


def retune_changes(config: Config, joint: str, frequency_hz: float, damping_ratio: float,
                   position_m: float | None = None) -> dict[str, Any]:
    """The parameter changes that set joint ``joint``'s first mode to (frequency_hz, damping_ratio).

    A joint with a mode table: the entry nearest ``position_m`` (required); otherwise the first of
    ``modes.<joint>.*`` (created from ``frequency_hz``/``damping_ratio`` when not given). Values
    are not checked here: setting them goes through the node's validation like any change.
    """
    joints = list(config["joints"])
    if joint not in joints:
        raise ValueError(f"joint must be one of {joints}, got {joint!r}")
    current = joint_modes(config)[joints.index(joint)]
    if current.table is not None:
        if position_m is None:
            raise ValueError(f"joint {joint!r} has a mode_table: position_m is required to pick its entry")
        index = current.table.nearest_index(position_m)
        freqs = list(current.table.frequency_hz)
        damps = list(current.table.damping_ratio)
        freqs[index], damps[index] = float(frequency_hz), float(damping_ratio)
        return {f"mode_table.{joint}.frequency_hz": freqs, f"mode_table.{joint}.damping_ratio": damps}
    freqs = [f for f, _ in current.modes]
    damps = [z for _, z in current.modes]
    freqs[0], damps[0] = float(frequency_hz), float(damping_ratio)
    return {f"modes.{joint}.frequency_hz": freqs, f"modes.{joint}.damping_ratio": damps}
