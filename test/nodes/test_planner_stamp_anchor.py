"""Realtime stamps are anchored where the ticks are: at the first timer call, not at the node's construction.

Before, tick k was stamped t_construction + k·dt but sent from the first timer call on, so every stamp lagged the
clock by the node's start-up (about 0.1 s in a graph): a joint_trajectory stamped with a move's first tick
reached JTC already 0.1 s old, and JTC started part-way into it. Driven in this process, one timer call."""

from __future__ import annotations

import time

import pytest

from flexaxis_msgs_py.cdr import header_stamp_ns
from flexaxis_planner.ros.node import TIMER_MARGIN_NS
from planner_harness import planner_nodes

START_UP_S = 0.2
"""The time between the node's construction and its first timer call, as a slow start-up gives it (the input)."""


@pytest.fixture
def planner(ros_context):
    yield from planner_nodes(ros_context, {"pacing": "realtime"})


def test_the_first_realtime_stamp_is_the_time_of_the_first_timer_call(planner):
    node, sent, _ = planner()
    time.sleep(START_UP_S)
    before = node.get_clock().now().nanoseconds
    node._on_timer()
    after = node.get_clock().now().nanoseconds
    assert sent, "the first timer call sends the tick due"
    stamps = [header_stamp_ns(bytes(data)) for data in sent]
    assert before - TIMER_MARGIN_NS <= stamps[0] <= after, (stamps[0] - before) / 1e9
    period = node.servo_clock.period_ns
    assert stamps == [stamps[0] + k * period for k in range(len(stamps))]  # and the grid goes on from there
