"""Real messages for the recording tests, serialized at their exact CDR size (what DDS delivers)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from flexaxis_msgs_py.message_cdr import serialize
from flexaxis_sim.bag.writer import BagWriter

SETPOINT_TOPIC = "/flexaxis/setpoint"
ENCODER_TOPIC = "/flexaxis/encoder"
REPORT_TOPIC = "/flexaxis/move_report"
SETPOINT_TYPE = "trajectory_msgs/msg/JointTrajectory"
ENCODER_TYPE = "sensor_msgs/msg/JointState"
REPORT_TYPE = "diagnostic_msgs/msg/DiagnosticArray"
T0_NS = 1_700_000_000_000_000_000
DT_NS = 1_000_000


def setpoint(k: int) -> Any:
    from builtin_interfaces.msg import Duration
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    msg = JointTrajectory(joint_names=["x"])
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(T0_NS + k * DT_NS, 1_000_000_000)
    msg.header.frame_id = "axis"
    msg.points = [
        JointTrajectoryPoint(
            positions=[1e-3 * k],
            velocities=[0.5 + 1e-6 * k],
            accelerations=[-2.0 * k],
            effort=[float(k % 7)],
            time_from_start=Duration(sec=k // 1000, nanosec=(k % 1000) * DT_NS),
        )
    ]
    return msg


def encoder(k: int) -> Any:
    from sensor_msgs.msg import JointState

    msg = JointState(name=["x"], position=[1e-3 * k - 1e-7], velocity=[0.25 * k], effort=[3.0])
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(T0_NS + k * DT_NS, 1_000_000_000)
    return msg


def report(k: int) -> Any:
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    msg = DiagnosticArray(
        status=[
            DiagnosticStatus(
                level=DiagnosticStatus.OK,
                name="flexaxis/move",
                message=f"move {k}",
                hardware_id="axis",
                values=[KeyValue(key="residual_vibration_m", value=f"{1e-6 * k:.3e}"),
                        KeyValue(key="cycle_time_s", value=f"{0.5 + k:.4f}")],
            )
        ]
    )
    msg.header.stamp.sec = k
    return msg


@dataclass(frozen=True)
class Written:
    """One message as it was handed to the writer."""

    topic: str
    type_name: str
    data: bytes
    log_time_ns: int
    msg: Any


def message_stream(count: int, report_every: int = 250) -> list[Written]:
    """Interleaved setpoint / encoder messages at 1 kHz, with a move report now and then."""
    out: list[Written] = []
    for k in range(count):
        t = T0_NS + k * DT_NS
        if k % 2 == 0:
            msg = setpoint(k)
            out.append(Written(SETPOINT_TOPIC, SETPOINT_TYPE, serialize(msg), t, msg))
        else:
            msg = encoder(k)
            out.append(Written(ENCODER_TOPIC, ENCODER_TYPE, serialize(msg), t, msg))
        if report_every and k % report_every == report_every - 1:
            msg = report(k)
            out.append(Written(REPORT_TOPIC, REPORT_TYPE, serialize(msg), t + 1, msg))
    return out


def record(path: Path, messages: list[Written], qos: Any = None, **writer_args: Any) -> BagWriter:
    """Write ``messages`` to a new bag directory and close it."""
    with BagWriter(path, **writer_args) as bag:
        for topic, type_name in ((SETPOINT_TOPIC, SETPOINT_TYPE), (ENCODER_TOPIC, ENCODER_TYPE),
                                 (REPORT_TOPIC, REPORT_TYPE)):
            bag.add_topic(topic, type_name, qos)
        for item in messages:
            bag.write(item.topic, item.data, item.log_time_ns)
    return bag


def as_tuples(messages: list[Written]) -> list[tuple[str, str, bytes, int]]:
    return [(m.topic, m.type_name, m.data, m.log_time_ns) for m in messages]
