"""One bad status message must not kill the monitor, nor every restarted one (issue 16, item 4):
a latched (transient-local) move_started with ``targets_m="abc"`` reaches each new monitor."""

from __future__ import annotations

import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray

from flexaxis_msgs_py import qos, topics
from flexaxis_msgs_py.checks import ContractError
from flexaxis_msgs_py.convert import Report, reports_to_msg
from flexaxis_msgs_py.moves import MOVE_STARTED, PLANNER_STATUS_NAME, move_start_from_report

GOOD = {"event": MOVE_STARTED, "joints": "x", "targets_m": "0.5", "duration_s": "0.5", "move_id": "1",
        "law": "zv", "start_stamp_ns": "1000000"}


@pytest.mark.parametrize("field, value", [("targets_m", "abc"), ("move_id", "1.5"), ("duration_s", "1e300"),
                                          ("targets_m", "1e999"), ("start_stamp_ns", "x" * 100_000)])
def test_a_malformed_move_started_is_a_short_contract_error(field, value):
    report = Report(PLANNER_STATUS_NAME, "", "ok", "", {**GOOD, field: value})
    with pytest.raises(ContractError) as info:  # before: a plain ValueError the monitor did not catch
        move_start_from_report(report)
    assert len(str(info.value)) < 300


def test_restarted_monitors_survive_the_latched_bad_status(ros_context, tmp_path):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from flexaxis_sim.nodes.monitor_node import MonitorNode

    planner = Node("planner", context=ros_context)
    pub = planner.create_publisher(DiagnosticArray, topics.PLANNER_STATUS, qos.STATUS_QOS)
    pub.publish(reports_to_msg([Report(PLANNER_STATUS_NAME, "move", "ok", "", {**GOOD, "targets_m": "abc"})]))
    for run in range(3):
        monitor = MonitorNode(context=ros_context, parameter_overrides=[
            rclpy.parameter.Parameter("output_dir", value=str(tmp_path)),
            rclpy.parameter.Parameter("bag_name", value=f"run{run}")])
        executor = SingleThreadedExecutor(context=ros_context)
        executor.add_node(monitor)
        deadline = time.monotonic() + 10.0
        while monitor.rejected == 0 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)  # before: the ValueError escaped the callback, the monitor died
        assert monitor.rejected == 1 and "malformed value" in monitor.last_rejection
        monitor.close()
        executor.remove_node(monitor)
        monitor.destroy_node()
    planner.destroy_node()
