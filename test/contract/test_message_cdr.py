"""message_cdr.serialize against two writers that are not ours: rosbags' CDR writer and Fast DDS itself.

Fast DDS writes the exact payload, gaps zero, when publisher and subscriber share a process (no
transport padding), so there a raw subscription receives the reference bytes.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from builtin_interfaces.msg import Duration
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import Bool, Empty, String
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from flexaxis_msgs_py.message_cdr import serialize


def camera_info() -> CameraInfo:
    msg = CameraInfo(d=[1.0, 2.0], distortion_model="plumb_bob", binning_x=3)
    msg.k[0], msg.roi.do_rectify, msg.header.frame_id = 3.0, True, "cam"
    return msg


MESSAGES = {
    "joint-state": JointState(name=["x", "yy"], position=[1.0, 2.0], velocity=[3.0, 4.0]),
    "joint-state-odd": JointState(name=["abc"], position=[1.0], effort=[np.pi]),
    "trajectory": JointTrajectory(joint_names=["x"], points=[
        JointTrajectoryPoint(positions=[1.0], velocities=[0.5], time_from_start=Duration(sec=1, nanosec=2))]),
    "diagnostics": DiagnosticArray(status=[DiagnosticStatus(level=b"\x02", name="ab", message="c", values=[
        KeyValue(key="k", value="vv"), KeyValue(key="é", value="")])]),
    "camera-info": camera_info(),
    "image": Image(height=1, width=3, encoding="mono8", data=b"abc"),
    "empty": Empty(),
    "string": String(data="hé\u4e2d"),
    "bool": Bool(data=True),
    "odometry": Odometry(child_frame_id="base"),
}
TYPENAMES = {
    "joint-state": "sensor_msgs/msg/JointState", "joint-state-odd": "sensor_msgs/msg/JointState",
    "trajectory": "trajectory_msgs/msg/JointTrajectory", "diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
    "camera-info": "sensor_msgs/msg/CameraInfo", "image": "sensor_msgs/msg/Image", "empty": "std_msgs/msg/Empty",
    "string": "std_msgs/msg/String", "bool": "std_msgs/msg/Bool", "odometry": "nav_msgs/msg/Odometry",
}


@pytest.mark.parametrize("name", MESSAGES)
def test_equals_rosbags_writer_and_rclpy_reads_it(name):
    from rosbags.typesys import Stores, get_typestore

    msg, typename = MESSAGES[name], TYPENAMES[name]
    data = serialize(msg)
    assert deserialize_message(data, type(msg)) == msg
    store = get_typestore(Stores.ROS2_JAZZY)
    theirs = store.deserialize_cdr(data, typename)  # strict: refuses any byte too many
    assert bytes(store.serialize_cdr(theirs, typename)) == data


def test_equals_what_fast_dds_delivers(ros_context):
    import rclpy

    node = rclpy.create_node("message_cdr_test", context=ros_context)
    executor = rclpy.executors.SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    received: dict[str, list[bytes]] = {name: [] for name in MESSAGES}
    publishers = {}
    for name, msg in MESSAGES.items():
        topic = f"message_cdr_{name.replace('-', '_')}"
        node.create_subscription(type(msg), topic, received[name].append, 10, raw=True)
        publishers[name] = node.create_publisher(type(msg), topic, 10)
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline and not all(received.values()):
        for name, msg in MESSAGES.items():
            if not received[name]:
                publishers[name].publish(msg)
        executor.spin_once(timeout_sec=0.05)
    node.destroy_node()
    for name, msg in MESSAGES.items():
        assert received[name], f"nothing received on {name}"
        assert received[name][0] == serialize(msg), name
