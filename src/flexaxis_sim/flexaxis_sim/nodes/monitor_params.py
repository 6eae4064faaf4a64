"""Parameters of the monitor node, and the ones it records in its bag (imports without rclpy).

``flexaxis analyze`` falls back to these defaults for a bag that does not record a setting.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from flexaxis_msgs_py.pacing import PACINGS
from flexaxis_msgs_py.runtime.parameters import Param
from flexaxis_msgs_py.runtime.realtime import REALTIME_PARAMS

__all__ = ["MONITOR_PARAMS", "RECORDED_SETTINGS", "monitor_defaults"]

MONITOR_PARAMS = (
    Param("output_dir", "runs", "Directory under which the bag directory is created.", read_only=True),
    Param("bag_name", "", "Bag directory name; empty: flexaxis_<date>_<time>.", read_only=True),
    Param("max_bytes", 0, "Start a new MCAP file past this size, bytes (0: never).", low=0, high=2**62, read_only=True),
    Param("max_duration_s", 600.0, "Start a new MCAP file after this long, s (0: never). MCAP keeps every chunk's "
          "index in memory for the file's summary (about 0.5 kB a topic a chunk, two chunks a second): a split "
          "bounds the monitor's memory; 0 lets it grow about 10 MB an hour.", low=0.0, high=1e7, read_only=True),
    Param("servo_rate_hz", 1000.0, "Servo rate of the setpoint stream, Hz.", low=0.0, low_open=True, high=1e5, read_only=True),
    Param("settle_s", 1.5, "Measurement window after the reference stops, s.", low=0.0, low_open=True, high=600.0),
    Param("band_m", 2e-4, "Cycle-time band around the target, m (paper: 0.2 mm).", low=0.0, low_open=True, high=1.0),
    Param("pacing", "realtime", "Pacing of the planner: realtime monitors best-effort, lockstep reliably (loses nothing).", choices=PACINGS, read_only=True),
    Param("measure", "load", "Signal measured against the reference: the load position (flexaxis/load_states, the tool) or the motor encoder (flexaxis/joint_states).", choices=("load", "encoder"), read_only=True),
    Param("kv", 14.0, "Position-loop gain the lag fit assumes, 1/s.", low=0.0, low_open=True, high=1e4),
    Param("feedback_topic", "", "A JointState topic to measure instead of the flexaxis streams (e.g. joint_states from joint_state_broadcaster): joints matched by name, positions resampled onto the setpoint stamps.", read_only=True),
    Param("planner_node", "planner", "The planner whose events (move_started, move_finished on flexaxis/planner_status) are taken: a node name, relative to the monitor's namespace or absolute (a replay: flexaxis_replay). While any other node publishes there, its events are refused and counted.", read_only=True),
    Param("joints", [""], "The joints measured, in the planner's order; [''] (the default): the joints of the setpoint stream. A move_started naming other joints is refused.", read_only=True),
    *REALTIME_PARAMS,
)

RECORDED_SETTINGS = ("kv", "settle_s", "band_m", "measure", "pacing", "servo_rate_hz", "feedback_topic", "joints")
"""The settings of the move measurement (``measure.monitor_core.MonitorSettings``), recorded in the bag's custom
data as ``monitor.<name>``, in this order (the feedback topic as the monitor resolved it, the joints comma-separated)."""


def monitor_defaults(names: Sequence[str] = RECORDED_SETTINGS) -> dict[str, Any]:
    """The default of each named parameter (KeyError for a name the table lacks)."""
    table = {param.name: param.default for param in MONITOR_PARAMS}
    return {name: table[name] for name in names}
