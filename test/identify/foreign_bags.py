"""Recordings as a foreign machine would make them, written with rosbags' writer (MCAP or sqlite3).

The truth comes from the project's plant simulation: each joint is a two-mass axis in its
cascaded loop (``flexaxis_sim.plant``) tuned to a closed-loop mode; its position (load,
i.e. a linear scale, or the motor encoder) after rest-to-rest trapezoidal moves, with
sensor noise and quantisation added here. The moves are built with plain numpy, not
with the planner.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from flexaxis_sim.plant.two_mass import TwoMassAxis, closed_loop_mode, tune_transmission

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
DT = 1e-3


@dataclass
class Reference:
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


@dataclass
class JointTruth:
    name: str
    frequency_hz: float
    damping_ratio: float
    moves: bool = True
    stiffness_variation: float = 0.0


@dataclass
class Recorded:
    t: np.ndarray
    positions: dict[str, np.ndarray]
    accelerations: dict[str, np.ndarray] = field(default_factory=dict)
    truths: dict[str, tuple[float, float]] = field(default_factory=dict)
    parameters: dict[str, object] = field(default_factory=dict)


def trapezoid_sequence(targets: list[float], v_max: float, a_max: float, rest_s: float, start_rest_s: float = 0.5,
                       start: float = 0.0) -> Reference:
    """Rest-to-rest trapezoidal moves to each target, each followed by ``rest_s`` of rest."""
    pieces_a = [np.zeros(int(round(start_rest_s / DT)))]
    x = start
    for target in targets:
        d = target - x
        s = math.copysign(1.0, d)
        t_acc = min(v_max / a_max, math.sqrt(abs(d) / a_max))
        t_coast = abs(d) / (a_max * t_acc) - t_acc
        n_acc, n_coast = int(round(t_acc / DT)), int(round(t_coast / DT))
        # Sample counts rounded: rescale the plateaus so the move ends exactly at the target.
        a = np.concatenate([np.ones(n_acc), np.zeros(n_coast), -np.ones(n_acc)])
        velocity = np.cumsum(a) * DT
        scale = abs(d) / (np.sum(velocity) * DT)
        pieces_a.append(s * scale * a)
        pieces_a.append(np.zeros(int(round(rest_s / DT))))
        x = target
    acceleration = np.concatenate(pieces_a)
    velocity = np.cumsum(acceleration) * DT
    position = start + np.concatenate([[0.0], np.cumsum(velocity)[:-1]]) * DT
    return Reference(position, velocity, acceleration)


def stroke_mode(parameters: object, variation: float, position: float) -> tuple[float, float]:
    """The closed-loop mode at rest at ``position`` of an axis whose stiffness varies linearly over the
    stroke [0, 1] m by ``variation`` from end to end, nominal at mid-stroke (the plant's documented law)."""
    return closed_loop_mode(parameters, stiffness_scale=1.0 + variation * (position - 0.5))


def simulate(joints: list[JointTruth], targets: dict[str, list[float]], *, rest_s: float = 2.0,
             output: str = "load", noise_m: float = 0.0, quantum_m: float = 0.0, seed: int = 1,
             end_cut_s: float = 0.0) -> Recorded:
    """Positions of each joint after its moves; a non-moving joint holds still (noise only)."""
    rng = np.random.default_rng(seed)
    references = {}
    for joint in joints:
        if joint.moves:
            references[joint.name] = trapezoid_sequence(targets[joint.name], 1.0, 4.0, rest_s)
    n = max(r.position.size for r in references.values())
    n -= int(round(end_cut_s / DT))
    out = Recorded(np.arange(n) * DT, {})
    for joint in joints:
        parameters = tune_transmission(joint.frequency_hz, joint.damping_ratio)
        axis = TwoMassAxis(parameters, encoder_counts_per_rev=0, stiffness_variation=joint.stiffness_variation)
        out.truths[joint.name] = closed_loop_mode(axis)
        out.parameters[joint.name] = parameters
        if joint.moves:
            ref = references[joint.name]
            pad = n - ref.position.size
            if pad > 0:
                ref = Reference(np.concatenate([ref.position, np.full(pad, ref.position[-1])]),
                                np.concatenate([ref.velocity, np.zeros(pad)]),
                                np.concatenate([ref.acceleration, np.zeros(pad)]))
            else:
                ref = Reference(ref.position[:n], ref.velocity[:n], ref.acceleration[:n])
            x = axis.simulate(ref, DT, output=output)
        else:
            x = np.full(n, 0.25)
        clean = x.copy()
        x = x + noise_m * rng.standard_normal(n)
        if quantum_m:
            x = np.round(x / quantum_m) * quantum_m
        out.positions[joint.name] = x
        out.accelerations[joint.name] = np.gradient(np.gradient(clean, DT), DT)
    return out


def write_bag(path: Path, recorded: Recorded, *, storage: str = "mcap", topic: str = "/robot/joint_states",
              imu_topic: str | None = None, imu_joint: str | None = None, imu_noise: float = 0.0,
              order_seed: int = 0, extra_topics: dict[str, str] | None = None, seed: int = 3,
              with_velocity: bool = False, messages: bool = True, period_ns: int = 1_000_000) -> Path:
    """A rosbag2 bag written with rosbags' Writer; JointState joints in a shuffled order per message, one
    message every ``period_ns``."""
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    rng = np.random.default_rng(seed)
    order_rng = np.random.default_rng(order_seed)
    JointState = TYPESTORE.types["sensor_msgs/msg/JointState"]
    Header = TYPESTORE.types["std_msgs/msg/Header"]
    Time = TYPESTORE.types["builtin_interfaces/msg/Time"]
    Imu = TYPESTORE.types["sensor_msgs/msg/Imu"]
    Vector3 = TYPESTORE.types["geometry_msgs/msg/Vector3"]
    Quaternion = TYPESTORE.types["geometry_msgs/msg/Quaternion"]
    names = list(recorded.positions)
    velocities = {n: np.gradient(x, DT) for n, x in recorded.positions.items()} if with_velocity else None
    t0 = 1_700_000_000_000_000_000
    with Writer(path, version=9, storage_plugin=plugin) as writer:
        connection = writer.add_connection(topic, "sensor_msgs/msg/JointState", typestore=TYPESTORE) if topic else None
        imu_connection = writer.add_connection(imu_topic, "sensor_msgs/msg/Imu", typestore=TYPESTORE) if imu_topic else None
        for name, kind in (extra_topics or {}).items():
            writer.add_connection(name, kind, typestore=TYPESTORE)
        zero9 = np.zeros(9)
        for k, t in enumerate(recorded.t if messages else []):
            stamp_ns = t0 + k * period_ns
            header = Header(stamp=Time(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000), frame_id="")
            if connection is not None:
                order = order_rng.permutation(len(names)) if order_seed else np.arange(len(names))
                message = JointState(
                    header=header,
                    name=[names[i] for i in order],
                    position=np.array([recorded.positions[names[i]][k] for i in order]),
                    velocity=np.array([velocities[names[i]][k] for i in order]) if velocities
                    else np.array([], dtype=np.float64),
                    effort=np.array([], dtype=np.float64),
                )
                writer.write(connection, stamp_ns + 200_000, TYPESTORE.serialize_cdr(message, JointState.__msgtype__))
            if imu_connection is not None:
                a = recorded.accelerations[imu_joint][k] + imu_noise * rng.standard_normal()
                message = Imu(header=header, orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0),
                              orientation_covariance=zero9, angular_velocity=Vector3(x=0.0, y=0.0, z=0.0),
                              angular_velocity_covariance=zero9,
                              linear_acceleration=Vector3(x=float(a), y=0.0, z=9.81),
                              linear_acceleration_covariance=zero9)
                writer.write(imu_connection, stamp_ns + 300_000, TYPESTORE.serialize_cdr(message, Imu.__msgtype__))
    return path
