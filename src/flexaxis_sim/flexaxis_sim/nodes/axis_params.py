"""Parameters of the axis node and the plants they build."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from flexaxis_msgs_py.mode_description import JointModes, joint_modes_from_parameters
from flexaxis_msgs_py.pacing import PACINGS
from flexaxis_msgs_py.runtime.parameters import Param, per_joint
from flexaxis_msgs_py.runtime.realtime import REALTIME_PARAMS
from flexaxis_sim.nodes.setpoint_guard import PhysicalBounds
from flexaxis_sim.plant.lti import poles_with_round_off
from flexaxis_sim.plant.nominal import AxisParameters

NOMINAL = AxisParameters()
MODELS = ("two_mass", "reduced")


AXIS_PARAMS = (
    Param("joints", ["x"], "Joint names this axis answers for.", read_only=True),
    Param("servo_rate_hz", 1000.0, "Servo rate of the setpoint stream, Hz.", low=0.0, low_open=True, high=1e5, read_only=True),
    Param("initial_position", [0.0], "Position at start, m.", per_joint=True),
    Param("pacing", "realtime", "Pacing of the planner (QoS of the servo topics: lockstep loses nothing).", choices=PACINGS, read_only=True),
    Param("model", "two_mass", "Plant: the two-mass axis in its cascaded loop, or the reduced model of eq. (1).", choices=MODELS),
    Param("frequency_hz", [NOMINAL.frequency_hz], "Closed-loop mode, Hz (the two-mass axis: its stiffness is set for it). The mode description of flexaxis_msgs_py.mode_description, shared with the planner: modes.<joint>.* (every mode rings: the first is the drive train's, the others structural modes of the load with their participation) and mode_table.<joint>.* override it per joint.", low=0.0, low_open=True, high=1e4, per_joint=True, dynamic=True),
    Param("damping_ratio", [NOMINAL.damping_ratio], "Damping ratio of the reduced model's mode (the two-mass axis's is its loop's).", low=0.0, high=1.0, high_open=True, per_joint=True, dynamic=True),
    Param("kv", NOMINAL.kv, "Position-loop gain, 1/s.", low=0.0, low_open=True, high=1e4),
    Param("kfv", NOMINAL.kfv, "Velocity feedforward fraction (1 = full).", low=0.0, high=2.0),
    Param("stiffness_scale", [1.0], "True transmission stiffness over nominal (moves the mode by its square root).", low=0.0, low_open=True, high=100.0, per_joint=True),
    Param("stiffness_variation", 0.0, "Relative change of stiffness over the stroke (0.3 = 30 %), two-mass model; the shorthand of a mode_table (not with one).", low=0.0, high=0.9),
    Param("coulomb_friction_n", 0.0, "Coulomb (dry) friction force on the load, N.", low=0.0, high=1e5),
    Param("publish_load", True, "Also publish the load position on flexaxis/load_states."),
    Param("input", "flexaxis", "Setpoints from flexaxis/setpoint, or as a ros2_control controller: <command_controller>/commands (forward_command) or <trajectory_controller>/joint_trajectory (joint_trajectory); the last two answer on joint_states.", choices=("flexaxis", "forward_command", "joint_trajectory"), read_only=True),
    Param("command_controller", "forward_position_controller", "input forward_command: the controller name of <name>/commands.", read_only=True),
    Param("trajectory_controller", "joint_trajectory_controller", "input joint_trajectory: the controller name of <name>/joint_trajectory.", read_only=True),
    Param("min_position", [NOMINAL.stroke_min_m], "Lower end of the stroke, m: the drive's, declared on flexaxis/axis_limits (setpoints beyond it by 10 % of the stroke are refused).", low=-1e3, high=1e3, per_joint=True),
    Param("max_position", [NOMINAL.stroke_max_m], "Upper end of the stroke, m.", low=-1e3, high=1e3, per_joint=True),
    Param("max_velocity", [NOMINAL.max_velocity], "Velocity limit, m/s, declared on flexaxis/axis_limits (setpoints over twice it, or moving faster between two setpoints, are refused).", low=0.0, low_open=True, high=1e3, per_joint=True),
    Param("max_acceleration", [NOMINAL.max_acceleration], "Acceleration limit, m/s^2, declared on flexaxis/axis_limits (setpoints over twice it, or accelerating harder between two setpoints, are refused).", low=0.0, low_open=True, high=1e5, per_joint=True),
    Param("max_jerk", [0.0], "Jerk limit of the drive, m/s^3 (its controlled stops hold it); 0 for none (every joint).", low=0.0, high=1e8, per_joint=True),
    *REALTIME_PARAMS,
)


def axis_modes(config: dict[str, Any], joints: Sequence[str]) -> list[JointModes]:
    """Every joint's modes from the configuration; ValueError names the parameter and its rule."""
    return joint_modes_from_parameters(joints, config)


def physical_bounds(config: dict[str, Any], joints: Sequence[str]) -> PhysicalBounds:
    """The stroke and limits every setpoint is checked against; ValueError names a bad parameter."""
    values = [per_joint(config[name], joints, name) for name in ("min_position", "max_position", "max_velocity", "max_acceleration")]
    return PhysicalBounds.of(joints, *values)


def jerk_limit(config: dict[str, Any], joints: Sequence[str]) -> np.ndarray | None:
    """The drive's jerk limit per joint, or None (every value 0: no jerk limit); ValueError for a mix."""
    values = np.asarray(per_joint(config["max_jerk"], joints, "max_jerk"), dtype=float)
    if np.all(values == 0.0):
        return None
    if np.any(values == 0.0):
        raise ValueError(f"max_jerk must be 0 (no jerk limit) for every joint or > 0 for every joint, got {values.tolist()}")
    return values


def build_axis_model(config: dict[str, Any], joints: Sequence[str]) -> list[Any]:
    """One plant per joint from the node's configuration; ValueError names a bad parameter."""
    from flexaxis_sim.plant import ReducedModel, TwoMassAxis
    from flexaxis_sim.plant.structure import structural_modes_of
    from flexaxis_sim.plant.two_mass import transmission_for

    def make(modes: JointModes, scale: float) -> Any:
        frequency, damping = modes.first
        if config["model"] == "reduced":
            if modes.table is not None:
                raise ValueError(f"mode_table.{modes.joint}.* needs model two_mass (the reduced model has one mode)")
            return ReducedModel(frequency * scale**0.5, damping, config["kv"], config["kfv"],
                                structure=structural_modes_of(modes))
        parameters = transmission_for(modes, config["stiffness_variation"], kv=config["kv"], kfv=config["kfv"],
                                      coulomb_friction_n=config["coulomb_friction_n"])
        return TwoMassAxis(parameters, stiffness_scale=scale)

    scales = per_joint(config["stiffness_scale"], joints, "stiffness_scale")
    return [make(modes, scale) for modes, scale in zip(axis_modes(config, joints), scales)]


def check_axis_config(config: dict[str, Any]) -> None:
    """What a configuration implies, checked before it is used: ValueError names the parameters.

    Every joint's closed loop must be stable (all poles of its continuous model in the left half
    plane) and the servo period must resolve its mode (at least ten samples per period, the
    stepper's own rule), so that a combination inside every declared range cannot fail later in a
    reset or a plant change.
    """
    joints = config["joints"]
    rate = config["servo_rate_hz"]
    per_joint(config["initial_position"], joints, "initial_position")
    physical_bounds(config, joints)
    jerk_limit(config, joints)
    for joint, model in zip(joints, build_axis_model(config, joints)):
        # unstable: a pole to the right of the imaginary axis by more than its computation's round-off (an
        # undamped mode, ζ = 0, sits on the axis and may come out at +1e-15 rad/s on some platform)
        poles, round_off = poles_with_round_off(model.continuous_model()[0])
        worst = poles[int(np.argmax(poles.real - round_off))]
        if not np.all(poles.real <= round_off):
            raise ValueError(
                f"the closed loop of joint {joint!r} is unstable with model {config['model']}, kv {config['kv']:g}, "
                f"kfv {config['kfv']:g} (pole at {worst.real:.4g}{worst.imag:+.4g}j rad/s): lower kv"
            )
        frequency = model.mode_frequency_hz
        if 10.0 * frequency > rate:
            raise ValueError(
                f"servo_rate_hz {rate:g} is too slow for joint {joint!r}: its mode at {frequency:.4g} Hz needs at "
                f"least {10.0 * frequency:.4g} Hz (ten samples per period); lower stiffness_scale, frequency_hz "
                "or kv, or raise servo_rate_hz"
            )
