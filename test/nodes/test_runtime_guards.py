"""Node infrastructure that keeps a node alive and says what went wrong: guarded publishes, silent peers,
and the bit-for-bit comparison of two runs."""

from __future__ import annotations

import math

from sensor_msgs.msg import JointState

from flexaxis_msgs_py.runtime.publish import GuardedPublisher, publish_values
from flexaxis_msgs_py.runtime.silence import BACK, SILENT, SilenceWatch
from flexaxis_sim.graph.compare_runs import differing_moves, identical


def test_a_failing_publish_is_retried_counted_and_never_raises(ros_context):
    import rclpy
    from rclpy.node import Node

    node = Node("guard_probe", context=ros_context)
    guarded = GuardedPublisher(node.create_publisher(JointState, "guard_probe", 10), "encoder", retries=2)
    assert guarded.publish(JointState()) is True
    rclpy.shutdown(context=ros_context)  # from now on rcl refuses every write (a real RCLError)
    assert guarded.publish(JointState()) is False
    assert guarded.publish(JointState()) is False
    values = publish_values([guarded])
    assert values["encoder_publish_dropped"] == 2 and values["encoder_publish_retried"] == 0
    assert "Failed to publish" in values["encoder_publish_error"]


def test_silence_is_reported_once_and_the_return_once():
    watch = SilenceWatch(timeout_ns=300)
    assert watch.check(10_000) is None, "a stream never heard is not silent"
    assert watch.heard(1_000) is None
    assert watch.check(1_300) is None
    assert watch.check(1_301) == SILENT
    assert watch.check(5_000) is None, "reported once"
    assert watch.heard(5_001) == BACK
    assert watch.heard(5_002) is None
    assert watch.silences == 1


def test_runs_compare_bit_for_bit_nan_equal_stamps_left_out():
    move = {"move_id": 1, "law": "zv", "case": "nominal", "start_stamp_ns": 5, "residual_vibration_m": 1e-5,
            "cycle_time_s": math.nan, "monitor": {"start_stamp_ns": 5, "residual_vibration_m": 1e-5}}
    again = {**move, "start_stamp_ns": 9, "monitor": {"start_stamp_ns": 9, "residual_vibration_m": 1e-5}}
    assert differing_moves([move], [again]) == []
    ulp = {**again, "monitor": {"residual_vibration_m": math.nextafter(1e-5, 1.0), "start_stamp_ns": 9}}
    (line,) = differing_moves([move], [ulp])
    assert line.startswith("move 1 zv nominal: monitor.residual_vibration_m")
    assert not identical(0.0, -0.0) and not identical(1, 1.0) and identical(math.nan, -math.nan)
    (missing,) = differing_moves([move], [])
    assert "only in the first run" in missing
