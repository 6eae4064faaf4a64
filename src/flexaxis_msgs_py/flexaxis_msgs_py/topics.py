"""Topic names of the flexaxis graph.

Names are relative, so a node started in a namespace (``--ros-args -r __ns:=/gantry``)
uses ``/gantry/flexaxis/setpoint`` and so on; remap any of them with ``-r``.
"""

from __future__ import annotations

from typing import Final

GOAL: Final = "flexaxis/goal"
"""trajectory_msgs/JointTrajectory: the last point holds the target positions of the named joints."""

SETPOINT: Final = "flexaxis/setpoint"
"""trajectory_msgs/JointTrajectory: one point per servo tick, header.stamp = sample time."""

JOINT_STATES: Final = "flexaxis/joint_states"
"""sensor_msgs/JointState: motor encoder position, stamped with the setpoint it answers."""

LOAD_STATES: Final = "flexaxis/load_states"
"""sensor_msgs/JointState: load (tool) position of the simulated axis."""

MOVE_REPORT: Final = "flexaxis/move_report"
"""diagnostic_msgs/DiagnosticArray: one status per finished move, with its metrics."""

PLANNER_STATUS: Final = "flexaxis/planner_status"
"""diagnostic_msgs/DiagnosticArray: planner state, accepted goals and rejections with their reason."""

AXIS_STATUS: Final = "flexaxis/axis_status"
"""diagnostic_msgs/DiagnosticArray: gaps and duplicates the axis saw in the setpoint stream."""

AXIS_LIMITS: Final = "flexaxis/axis_limits"
"""diagnostic_msgs/DiagnosticArray, latched: the axis's stroke and limits per joint and the position it holds
(:mod:`flexaxis_msgs_py.axis_declaration`). Not recorded."""
MONITOR_PROGRESS: Final = "flexaxis/monitor_progress"
"""sensor_msgs/JointState, header only: the latest servo stamp the monitor has processed on every
servo topic (back-pressure: a lockstep planner and a replay keep a bounded window ahead of it). Not recorded."""

HEARTBEAT_PERIOD_S: Final = 0.25
"""The planner's and the monitor's heartbeat period on their status topics."""

MONITOR_STATUS: Final = "flexaxis/monitor_status"
"""diagnostic_msgs/DiagnosticArray: the monitor's heartbeat (4 Hz) with its loss and publish counts. Not recorded."""

TYPES: Final[dict[str, str]] = {
    GOAL: "trajectory_msgs/msg/JointTrajectory",
    SETPOINT: "trajectory_msgs/msg/JointTrajectory",
    JOINT_STATES: "sensor_msgs/msg/JointState",
    LOAD_STATES: "sensor_msgs/msg/JointState",
    MOVE_REPORT: "diagnostic_msgs/msg/DiagnosticArray",
    PLANNER_STATUS: "diagnostic_msgs/msg/DiagnosticArray",
    AXIS_STATUS: "diagnostic_msgs/msg/DiagnosticArray",
}
"""ROS type name of every topic, as rosbag2 writes it."""
