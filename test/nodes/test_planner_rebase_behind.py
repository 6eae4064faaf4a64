"""An idle planner starts where the axis holds only for a hold the axis declared after answering what the planner
sent since it last moved or last started there.

Two sequences of hour-long soaks beside a CPU hog, replayed here on a planner node in this process, tick by tick:

- the axis ran 1.8 s behind, refused a stamp jump and held at A while the planner rested at B; the planner started
  at A; the axis, still working through the B setpoints sent before, then declared a hold at B, and the planner,
  believing it, started at B, then at A again... four steps in four seconds, each refused by the axis;
- the axis, 3 s behind, held at A (where the last move but one ended) after a stamp jump, while the planner had
  already moved on to B and rested there; the planner started at A, a step back; the axis meanwhile took the
  stream again and followed the move to B, refused the planner's A, held at B, and the planner stepped again.
"""

from __future__ import annotations

import pytest

import numpy as np

from flexaxis_msgs_py.axis_declaration import AxisDeclaration
from flexaxis_msgs_py.cdr import decode_setpoint, encode_joint_state
from flexaxis_msgs_py.convert import reports_to_msg
from flexaxis_planner.ros.node import REBASE_CONFIRM_S
from planner_harness import planner_nodes

B, A = 0.0, 0.247673055  # where the planner rests (initial_position), where the axis held after its refusal


@pytest.fixture
def planner(ros_context):
    yield from planner_nodes(ros_context, {"pacing": "realtime", "initial_position": [B]})


def declare(node, held: float | None, stamp_ns: int) -> None:
    """The axis's latched declaration: the shipped stroke and limits, holding at ``held`` (None: following)."""
    declaration = AxisDeclaration(("x",), (0.0,), (1.0,), (2.0,), (4.0,), None, None if held is None else (held,))
    node._on_axis_declaration(reports_to_msg([declaration.to_report()], stamp_ns))


def answer(node, tick: int, position: float) -> None:
    node._on_encoder(encode_joint_state(node.servo_clock.stamp_ns(tick), ("x",), [position]))


def starts(statuses) -> list[float]:
    return [float(str(r.message).split("[")[1].split("]")[0]) for r in statuses if r.values.get("event") == "start_at_axis"]


def tick(node, sent, count: int = 1) -> float:
    """``count`` servo ticks; the position of the last setpoint sent."""
    for _ in range(count):
        node._emit(1)
    return decode_setpoint(sent[-1]).position[0]


def test_a_hold_declared_by_an_axis_behind_the_start_it_was_sent_is_not_followed(planner):
    node, sent, statuses = planner()
    node._on_timer()
    assert tick(node, sent, 50) == B
    answer(node, node.tick - 40, B)  # the axis answers, 40 ticks behind
    # the axis refused a stamp jump and holds at A, where it was: the planner starts there
    declare(node, A, node.servo_clock.stamp_ns(node.tick - 40))
    node._check_axis()
    assert starts(statuses) == [A]
    rebased = node.tick
    assert tick(node, sent, 10) == A
    # still working through the B setpoints sent before the start, the axis takes them and then refuses the first A
    # (a step from B): it declares a hold at B, with the stamp of a setpoint sent before the start
    answer(node, rebased - 5, B)
    declare(node, B, node.servo_clock.stamp_ns(rebased - 5))
    for _ in range(10):  # every 50 ms check while the axis is still behind the start
        node._check_axis()
        assert tick(node, sent, 3) == A
    assert starts(statuses) == [A], "a hold declared before the axis saw the start stepped the setpoints back"
    # the axis has now answered setpoints sent after the start and still holds at B: that hold is current
    confirm = node.servo_clock.ticks_in(REBASE_CONFIRM_S)
    answer(node, rebased + confirm - 1, B)
    node._check_axis()
    assert starts(statuses) == [A]
    answer(node, rebased + confirm, B)
    node._check_axis()
    assert starts(statuses) == [A, B]
    assert tick(node, sent) == B
    # the axis takes the stream at B and follows: nothing more to start from, however often it is checked
    declare(node, None, node.servo_clock.stamp_ns(node.tick))
    for _ in range(5):
        answer(node, node.tick, B)
        node._check_axis()
        tick(node, sent, 30)
    assert starts(statuses) == [A, B]
    assert {decode_setpoint(m).position[0] for m in sent[-150:]} == {B}


def test_a_restarted_planner_starts_where_the_axis_holds_at_once(planner):
    """The first start needs no answer: a planner that just came up has sent nothing the axis could be behind on."""
    node, sent, statuses = planner()
    declare(node, A, 0)
    node._check_axis()
    assert starts(statuses) == [A]
    node._on_timer()
    assert decode_setpoint(sent[-1]).position[0] == A


def moved_to(node, sent, target: float) -> int:
    """A goal's move from rest to ``target``, streamed to its end (the node's timer sends nothing meanwhile:
    ticks are the test's); the tick of its last moving setpoint."""
    node.pacer.on_timer = lambda tick, now: 0
    node._start_goal(np.array([target]), node.tick)
    assert node.plans.wait(30.0)
    last = node.tick
    while True:
        node._emit(1)
        if not node.streamer.is_moving:
            return last
        last = node.tick - 1  # the tick just sent was still moving


@pytest.mark.parametrize("axis_follows", [True, False], ids=["the-axis-catches-up", "the-axis-keeps-its-hold"])
def test_a_hold_declared_before_the_axis_saw_the_last_move_is_not_followed(planner, axis_follows):
    node, sent, statuses = planner()
    node._on_timer()
    answer(node, node.tick - 1, B)
    end = moved_to(node, sent, A)  # the planner moves to A, and then on to C
    C = 0.622559149
    end = moved_to(node, sent, C)
    assert decode_setpoint(sent[-1]).position[0] == pytest.approx(C, abs=1e-12)
    # the axis, seconds behind, refused a stamp jump while it was at A and holds there; its latest answer is a
    # setpoint of the move to A
    answer(node, end - 600, A)
    declare(node, A, node.servo_clock.stamp_ns(end - 600))
    for _ in range(10):
        node._check_axis()
        tick(node, sent, 3)
    assert starts(statuses) == [], "a hold of a stream before the last move stepped the setpoints back"
    assert decode_setpoint(sent[-1]).position[0] == pytest.approx(C, abs=1e-12)
    confirm = node.servo_clock.ticks_in(REBASE_CONFIRM_S)
    if axis_follows:  # it takes the stream where it holds, follows the move to C and says so
        declare(node, None, node.servo_clock.stamp_ns(end - 590))
        for k in range(end - 590, node.tick, 10):
            answer(node, k, C)
            node._check_axis()
        assert starts(statuses) == []
    else:  # it refuses the move to C and keeps holding A: answered past the move's end, the hold is current
        answer(node, end + confirm - 1, A)
        node._check_axis()
        assert starts(statuses) == []
        answer(node, end + confirm, A)
        node._check_axis()
        assert starts(statuses) == [A]
        assert tick(node, sent) == A

