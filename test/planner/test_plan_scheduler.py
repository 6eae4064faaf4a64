"""The planner node's moves planned off the tick path (ros/plan_scheduler), pure: no rclpy, no timing.

The worker is a test executor: a submitted job runs only when the test says (on a thread of its own), or,
when the tick path waits for a plan that is late, inline in the waiting call, so every interleaving here is
chosen by the test."""

from __future__ import annotations

import threading
from concurrent.futures import Future
from typing import Any

import numpy as np
import pytest

from flexaxis_planner.machine import Limits, Mode
from flexaxis_planner.ros.plan_scheduler import PlanScheduler, ScheduledMove, SwitchInterval
from flexaxis_planner.streamer import SetpointStreamer

DT = 1e-3
LEAD = 20
START, FIRST, SECOND = [0.1, 0.2], [0.9, 0.2], [0.5, 0.3]


class _Job(Future):
    """A job's future: run by the test (``run_in_thread``), or inline by a ``result()`` that would wait."""

    def __init__(self, fn: Any, args: tuple) -> None:
        super().__init__()
        self._fn, self._args = fn, args
        self.ran_on: int | None = None

    def run(self) -> None:
        if self.done():
            return
        self.ran_on = threading.get_ident()
        try:
            self.set_result(self._fn(*self._args))
        except Exception as exc:
            self.set_exception(exc)

    def run_in_thread(self) -> None:
        worker = threading.Thread(target=self.run)
        worker.start()
        worker.join()

    def result(self, timeout: float | None = None) -> Any:
        self.run()
        return super().result(timeout)


class _Executor:
    def __init__(self) -> None:
        self.jobs: list[_Job] = []

    def submit(self, fn: Any, *args: Any) -> _Job:
        self.jobs.append(_Job(fn, args))
        return self.jobs[-1]


class _Interval:
    """SwitchInterval's setter: the values set, in order."""

    def __init__(self) -> None:
        self.set: list[float] = []

    def __call__(self, value: float) -> None:
        self.set.append(value)


def streamer() -> SetpointStreamer:
    return SetpointStreamer("zvd", START, Limits(1.0, 4.0), Mode(9.8, 0.0132), DT)


def moving(ticks: int = 150) -> SetpointStreamer:
    s = streamer()
    s.set_goal(FIRST)
    for _ in range(ticks):
        s.step()
    return s


@pytest.fixture
def scheduler() -> tuple[PlanScheduler, _Executor, SwitchInterval, _Interval]:
    executor, setter = _Executor(), _Interval()
    switch = SwitchInterval(2e-4, 2e-5, setter)
    return PlanScheduler(executor.submit, switch), executor, switch, setter


def preempt(plans: PlanScheduler, s: SetpointStreamer, target=SECOND, move_id: int = 2) -> ScheduledMove:
    at_tick = s.tick + LEAD
    request = s.preemption(target, at_tick)
    assert request is not None
    move = ScheduledMove(move_id, np.array(target), 77, at_tick)
    plans.preempt(request, s.law, move)
    return move


def test_a_preemption_is_announced_once_when_planned_and_installed_on_its_tick_as_if_planned_inline(scheduler):
    plans, executor, switch, setter = scheduler
    s, inline = moving(), moving()
    move = preempt(plans, s)
    assert plans.busy and switch.holders == 1 and setter.set[-1] == 2e-5  # lowered while the worker plans
    assert plans.announcement() is None and not plans.due(s.tick)  # nothing to say before the plan exists
    assert not plans.has_work(s.tick)
    executor.jobs[0].run_in_thread()
    assert plans.has_work(s.tick)  # the announcement
    assert executor.jobs[0].ran_on != threading.get_ident() and switch.holders == 0 and setter.set[-1] == 2e-4
    ready = plans.announcement()
    assert ready is not None and ready.move == move
    assert plans.announcement() is None  # once
    while s.tick < move.at_tick:
        assert not plans.due(s.tick) and not plans.has_work(s.tick)
        s.step()
    assert plans.due(s.tick) and plans.has_work(s.tick)
    taken = plans.take()
    assert not plans.busy and not taken.late and taken.error is None and taken.announcement is None
    installed = s.install(taken.planned)
    # what was announced ahead is what installing says
    assert (ready.info.start_tick, ready.info.end_tick, ready.info.strategy) == \
        (installed.start_tick, installed.end_tick, installed.strategy)
    assert ready.info.duration_s == installed.duration_s and ready.motion is s.motion
    # the same stream as the goal set inline at that tick
    while inline.tick < move.at_tick:
        inline.step()
    inline.set_goal(SECOND)
    for _ in range(3000):
        assert all(np.array_equal(a, b) for a, b in zip(s.step(), inline.step()))
    assert plans.late == 0


def test_a_preemption_late_at_its_tick_is_waited_for_there_counted_and_announced_before_it_is_installed(scheduler):
    plans, executor, switch, _ = scheduler
    s = moving()
    move = preempt(plans, s)
    for _ in range(LEAD):
        assert plans.announcement() is None  # the worker has not run
        s.step()
    assert plans.due(s.tick)
    taken = plans.take()  # the plan is made while the tick path waits
    assert taken.late and plans.late == 1 and switch.holders == 0
    assert taken.announcement is not None and taken.announcement.move == move
    assert s.install(taken.planned).end_tick == taken.announcement.info.end_tick
    s.step()
    preempt(plans, s, [0.7, 0.2], 3)  # the late plan's future came through the queue after it was taken
    assert not plans.has_work(s.tick) and plans.announcement() is None  # ... and is not taken for this one's
    executor.jobs[1].run_in_thread()
    assert plans.has_work(s.tick) and plans.announcement().move.move_id == 3


def test_a_plan_that_fails_is_not_announced_and_comes_back_as_the_goals_refusal(scheduler):
    plans, executor, switch, _ = scheduler

    class Refused:
        origin = 0

        def plan(self):
            raise ValueError("preempting the move to [0.5] m would leave the envelope (stroke); the move in progress runs on")

    plans.preempt(Refused(), "zvd", ScheduledMove(3, np.array([0.5]), 9, 140))
    executor.jobs[0].run_in_thread()
    assert plans.announcement() is None and switch.holders == 0
    taken = plans.take()
    assert taken.planned is None and "envelope" in str(taken.error) and taken.announcement is None


def test_a_move_from_rest_is_due_at_the_first_tick_after_its_plan_and_never_announced_ahead(scheduler):
    plans, executor, _, _ = scheduler
    s = streamer()
    plans.start(s.start_request(FIRST), ScheduledMove(1, np.array(FIRST), 5, None))
    for _ in range(3):
        assert not plans.due(s.tick) and not plans.has_work(s.tick)
        s.step()  # the axis holds
    executor.jobs[0].run_in_thread()
    assert plans.has_work(s.tick) and plans.announcement() is None and plans.due(s.tick)
    taken = plans.take()
    assert not taken.late and s.start(taken.planned).start_tick == s.tick


def test_with_a_start_lead_a_move_from_rest_is_announced_when_ready_and_begins_that_many_ticks_later(scheduler):
    """A trajectory controller's move is sent when the plan is ready, stamped with a first tick LEAD later."""
    _, executor, switch, _ = scheduler
    plans = PlanScheduler(executor.submit, switch, start_lead_ticks=LEAD)
    s = streamer()
    plans.start(s.start_request(FIRST), ScheduledMove(1, np.array(FIRST), 5, None))
    assert plans.start_announcement(s.tick) is None  # not planned yet
    executor.jobs[0].run_in_thread()
    ready_tick = s.tick
    planned, first = plans.start_announcement(ready_tick)
    assert first == ready_tick + LEAD and planned.samples is not None
    assert plans.start_announcement(ready_tick) is None  # once
    for _ in range(LEAD):
        assert plans.has_work(s.tick) and not plans.due(s.tick)
        s.step()  # the axis holds meanwhile
    assert plans.due(s.tick)
    taken = plans.take()
    info = s.start(taken.planned)
    assert info.start_tick == first  # the tick the announcement named
    np.testing.assert_array_equal(s.step()[0], planned.samples[0, 0])  # and the plan announced is the one begun


def test_goals_queue_behind_the_plan_in_flight_latest_wins_and_one_plan_at_a_time(scheduler):
    plans, _, _, _ = scheduler
    s = moving()
    preempt(plans, s)
    assert plans.queue(np.array([0.4, 0.2]), 10) is None
    assert plans.queue(np.array([0.3, 0.2]), 11) == 10  # the superseded goal's stamp, to refuse
    with pytest.raises(RuntimeError, match="still being planned"):
        preempt(plans, s, [0.7, 0.2], 3)
    targets, stamp = plans.take_queued()
    assert stamp == 11 and np.array_equal(targets, [0.3, 0.2]) and plans.take_queued() is None


def test_a_worker_that_finishes_keeps_the_interval_lowered_while_another_still_plans(scheduler):
    """The preemption worker and the design worker overlap: the first to finish must not restore the
    interpreter's interval under the other (before, each set it back on its own)."""
    plans, executor, switch, setter = scheduler
    s = moving()
    with switch.planning():  # a parameter design in progress
        preempt(plans, s)
        executor.jobs[0].run_in_thread()
        assert setter.set[-1] == 2e-5 and switch.holders == 1
    assert setter.set[-1] == 2e-4 and switch.holders == 0


def test_a_move_must_say_which_kind_it_is(scheduler):
    plans, _, _, _ = scheduler
    s = moving()
    with pytest.raises(ValueError, match="at_tick"):
        plans.preempt(s.preemption(SECOND, s.tick + LEAD), s.law, ScheduledMove(2, np.array(SECOND), 1, None))
    with pytest.raises(ValueError, match="at_tick must be None"):
        plans.start(streamer().start_request(FIRST), ScheduledMove(1, np.array(FIRST), 1, 5))
    assert not plans.busy
