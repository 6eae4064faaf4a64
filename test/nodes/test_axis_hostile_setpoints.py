"""The axis against hostile setpoints (issue 16, items 1, 2 and 10): stamps beyond a bounded
horizon, absurd finite values, a reset after them, a restarted stream, run-time parameters.

The node runs in this process; its subscription callback is called with the CDR bytes a
publisher would send, so each case is exact and takes milliseconds."""

from __future__ import annotations

import math
import time

import pytest
from std_srvs.srv import Trigger

from flexaxis_msgs_py.cdr import encode_setpoint
from flexaxis_sim.nodes.setpoint_guard import LIMIT_MARGIN, POSITION_MARGIN, PhysicalBounds, StampGate, StampVerdict

PERIOD = 1_000_000


@pytest.fixture()
def axis(ros_context):
    from flexaxis_sim.nodes.axis_node import AxisNode

    node = AxisNode(context=ros_context)
    yield node
    node.destroy_node()


def feed(axis, stamp_ns: int, position: float, velocity: float = 0.0, acceleration: float = 0.0) -> None:
    axis._on_setpoint(encode_setpoint(stamp_ns, ("x",), [position], [velocity], [acceleration]))


def hold(axis, first_tick: int, ticks: int, position: float) -> None:
    for k in range(first_tick, first_tick + ticks):
        feed(axis, k * PERIOD, position)


def test_one_future_stamp_neither_stalls_the_axis_nor_drops_the_stream(axis):
    hold(axis, 1, 10, 0.0)
    started = time.process_time()
    feed(axis, 10**6 * 10**9, 0.0)  # stamped 10^6 s ahead: before, ~10^9 bridging steps (no answer, no SIGTERM)
    assert time.process_time() - started < 1.0
    hold(axis, 11, 50, 0.0)
    assert axis.check.last_ns == 60 * PERIOD  # the stream goes on: before, every later setpoint was out of order
    assert axis.check.out_of_order == 0 and axis.check.lost == 0
    assert "horizon" in axis.last_rejection


def test_a_jump_confirmed_by_the_next_setpoint_is_a_new_start_without_a_step(axis):
    hold(axis, 1, 200, 0.0)  # a stream held where the axis is
    base = 10**12
    feed(axis, base, 0.0)
    feed(axis, base + PERIOD, 0.0)  # continues the jump by one period: the planner restarted with another clock
    assert axis.stamp_gate.jumps == 1 and axis.check.last_ns == base + PERIOD
    assert axis.check.skipped == (base + PERIOD) // PERIOD - 200 - 1  # the refused stamp among them
    hold(axis, base // PERIOD + 2, 10, 0.0)
    assert axis.check.lost == 0 and axis.motor[0] == 0.0
    assert axis.guard.counts["streams_lost"] == 1 and axis.guard.counts["streams_resumed"] == 2  # at start, after


def test_a_restarted_axis_refuses_a_stream_held_elsewhere_and_does_not_step(axis):
    hold(axis, 1, 200, 0.9)  # the planner holds 0.9 m; the axis (restarted) holds at 0.0
    assert axis.motor[0] == 0.0  # before issue 16: an 8.8 m/s step response; then: resynchronised at 0.9 m
    assert axis.guard.counts["refused_discontinuous"] == 200 and axis.guard.mode.value == "holding"
    hold(axis, 201, 10, 0.0)  # a stream that starts where the axis holds is taken
    assert axis.guard.mode.value == "following" and axis.guard.counts["streams_resumed"] == 1


def test_huge_finite_setpoints_are_refused_and_reset_still_works(axis):
    hold(axis, 1, 10, 0.0)
    for k in range(11, 31):
        feed(axis, k * PERIOD, 1.7e308)
    feed(axis, 31 * PERIOD, 0.0, velocity=1e300)
    feed(axis, 32 * PERIOD, 0.0, acceleration=-1e300)
    assert all(math.isfinite(v) for v in axis.motor + axis.load)
    assert axis.motor[0] == pytest.approx(0.0, abs=1e-6)  # held: before, NaN for good
    assert axis.out_of_bounds == 22 and "outside" in axis.last_rejection
    assert axis.check.lost == 0  # every tick was answered with the held setpoint
    response = axis._on_reset(Trigger.Request(), Trigger.Response())
    assert response.success and axis.motor[0] == pytest.approx(0.0)  # before: ValueError, the axis exited


def test_wrong_length_initial_position_is_refused_at_set_time(axis):
    from rclpy.parameter import Parameter

    result = axis.set_parameters([Parameter("initial_position", Parameter.Type.DOUBLE_ARRAY, [0.1, 0.2])])
    assert not result[0].successful and "initial_position" in result[0].reason


def test_a_second_publisher_interleaving_its_setpoints_is_refused(axis):
    hold(axis, 1, 100, 0.0)
    for k in range(101, 400):  # another stream 0.4 ms off the grid, each of its setpoints between two of ours
        feed(axis, k * PERIOD, 0.0)
        feed(axis, k * PERIOD + 400_000, 0.05)
    assert axis.motor[0] == pytest.approx(0.0, abs=1e-12)  # before: the axis moved (7 mm in the probe)
    assert axis.check.lost == 0 and axis.rejected == 299 and "servo grid" in axis.last_rejection


def test_a_planner_restarted_off_the_grid_is_followed_after_one_setpoint(axis):
    hold(axis, 1, 100, 0.0)
    restart = 100 * PERIOD + 123_456  # inside the horizon, another grid
    for k in range(50):
        feed(axis, restart + k * PERIOD, 0.0)
    assert axis.stamp_gate.jumps == 1 and axis.rejected == 1 and axis.check.last_ns == restart + 49 * PERIOD


def test_a_rejection_reason_never_repeats_a_huge_input(axis):
    axis._on_setpoint(encode_setpoint(PERIOD, ("x" * 1_000_000,), [0.0], [0.0], [0.0]))
    assert axis.rejected == 1 and len(axis.last_rejection) < 500  # before: the whole 1 MB name


def test_bounds_margins():
    bounds = PhysicalBounds.of(("x",), [0.0], [1.0], [2.0], [4.0])
    assert bounds.violation([1.0 + POSITION_MARGIN * 0.99], [0.0], [0.0]) is None
    assert "position" in bounds.violation([1.0 + POSITION_MARGIN * 1.01], [0.0], [0.0])
    assert bounds.violation([0.5], [2.0 * LIMIT_MARGIN], [-4.0 * LIMIT_MARGIN]) is None
    assert "velocity" in bounds.violation([0.5], [2.0 * LIMIT_MARGIN * 1.01], [0.0])
    assert "position" in bounds.violation([float("nan")], [0.0], [0.0])
    with pytest.raises(ValueError, match="min_position must be < max_position"):
        PhysicalBounds.of(("x",), [1.0], [1.0], [2.0], [4.0])


def test_stamp_gate_needs_a_continuation_to_jump():
    gate = StampGate(PERIOD, 1000 * PERIOD)
    assert gate.admit(None, 5) is StampVerdict.CONTINUES
    assert gate.admit(0, 1000 * PERIOD) is StampVerdict.CONTINUES
    assert gate.admit(0, -1001 * PERIOD) is StampVerdict.REFUSED
    assert gate.admit(0, 2 * PERIOD) is StampVerdict.CONTINUES  # an in-order one clears the candidate
    assert gate.admit(0, 2 * PERIOD + 1) is StampVerdict.REFUSED  # off the grid
    assert gate.admit(0, 2 * PERIOD) is StampVerdict.CONTINUES
    assert gate.admit(0, -5000 * PERIOD - 2) is StampVerdict.REFUSED
    assert gate.admit(0, -5000 * PERIOD - 2 + PERIOD) is StampVerdict.RESTART
    assert gate.jumps == 1
