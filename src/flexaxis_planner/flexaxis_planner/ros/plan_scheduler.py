"""Moves planned off the tick path, pure (no rclpy): at most one plan in a worker, one goal queued behind it.

The planner node (``ros/node.py``) hands :class:`PlanScheduler` a request of its streamer
(``SetpointStreamer.preemption(...)`` or ``start_request(...)``) and the move's id, targets and goal stamp.
The worker runs :func:`plan_preemption` or :func:`plan_start` only: a function of the request and of frozen
values handed to it (the law's name), which returns the plan and touches nothing else. The tick path (the
executor's thread) asks the scheduler each tick while a plan is in flight:

- :meth:`PlanScheduler.announcement`: a preemption's plan is ready: its ``move_started`` is said now, ahead of
  the tick it takes effect (a trajectory controller gets the remainder before it is due), once;
- :meth:`PlanScheduler.due`: a preemption at its tick (``PREEMPT_LEAD_TICKS`` after its goal), a move from rest
  at the first tick after its plan is ready;
- :meth:`PlanScheduler.take`: the plan to install; a preemption whose plan is late at its tick is waited for
  there and counted (:attr:`PlanScheduler.late`);
- :meth:`PlanScheduler.take_queued`: the goal that arrived meanwhile (latest wins), to plan next.

The scheduler's state is read and written on the tick path only, so it holds no lock; the hand-over between the
threads is the future and a queue: the worker's future, done, puts itself on it, and the tick path drains it (an
empty queue costs the tick 0.2 µs; asking the future ``done()`` takes its lock, some µs on every tick). The worker lowers the interpreter's switch interval while it plans
(:class:`SwitchInterval`, a count under a lock: the preemption worker and the parameter design worker never
undo each other's).
"""

from __future__ import annotations

import sys
import threading
from queue import SimpleQueue
from collections.abc import Callable, Iterator
from concurrent.futures import Future, wait
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from flexaxis_planner.bases.timed_path import PathPoints
from flexaxis_planner.laws import Motion
from flexaxis_planner.streamer import (PathPreemption, PathStart, PlanInfo, PlannedPreemption, PlannedStart, Preemption,
                                       StartRequest)

AnyPreemption = Preemption | PathPreemption
"""A point goal's preemption or a timed path's replacement: both plan a ``PlannedPreemption``."""
AnyStart = StartRequest | PathStart
"""A point move or a timed path from rest: both plan a ``PlannedStart``."""
MoveGoal = np.ndarray | PathPoints
"""What a goal asks: a point goal's targets for every joint, or a timed path."""

GIL_SWITCH_INTERVAL_S = 0.0002
"""The planner process's interpreter switch interval (Python's default is 5 ms)."""
PLANNING_SWITCH_INTERVAL_S = 0.00002
"""While a worker plans, it hands the interpreter back to the tick path this often
(bench/bench_graph.py ``preemption_ticks``: the added tick work falls from 0.15 ms at 0.2 ms to 0.06 ms)."""


class SwitchInterval:
    """The interpreter's switch interval: ``planning_s`` while any worker plans, ``normal_s`` otherwise.

    Holders are counted under a lock, so a worker that finishes never restores the normal interval while
    another still plans. ``setter`` is ``sys.setswitchinterval`` (a test passes its own)."""

    def __init__(self, normal_s: float = GIL_SWITCH_INTERVAL_S, planning_s: float = PLANNING_SWITCH_INTERVAL_S,
                 setter: Callable[[float], None] = sys.setswitchinterval) -> None:
        self.normal_s, self.planning_s = normal_s, planning_s
        self._set = setter
        self._holders = 0
        self._lock = threading.Lock()
        setter(normal_s)

    def lower(self) -> None:
        """One more worker plans (the first lowers the interval)."""
        with self._lock:
            self._holders += 1
            if self._holders == 1:
                self._set(self.planning_s)

    def restore(self) -> None:
        """A worker is done (the last restores the interval)."""
        with self._lock:
            self._holders -= 1
            if self._holders == 0:
                self._set(self.normal_s)

    @contextmanager
    def planning(self) -> Iterator[None]:
        self.lower()
        try:
            yield
        finally:
            self.restore()

    @property
    def holders(self) -> int:
        with self._lock:
            return self._holders


def plan_preemption(request: AnyPreemption, law: str, switch: SwitchInterval) -> tuple[PlannedPreemption, PlanInfo]:
    """In the worker: the preemption's plan and what its announcement says (its first tick is the request's)."""
    try:
        planned = request.plan()
    finally:  # before the future is done: the next plan's lowering is never undone by this one
        switch.restore()
    info = PlanInfo(law, planned.goal, request.origin, request.origin + planned.last_index,
                    planned.motion.duration_s, True, planned.strategy, dict(planned.motion.metadata))
    return planned, info


def plan_start(request: AnyStart, switch: SwitchInterval) -> PlannedStart:
    """In the worker: a move from rest's plan (announced when it begins, on the tick path)."""
    try:
        return request.plan()
    finally:
        switch.restore()


@dataclass(frozen=True)
class ScheduledMove:
    """A goal being planned: its move id, targets, goal stamp, and the streamer tick it takes effect
    (``at_tick``; None: a move from rest, at the first tick after its plan is ready)."""

    move_id: int
    targets: np.ndarray
    goal_stamp: int
    at_tick: int | None


@dataclass(frozen=True)
class Announcement:
    """A preemption planned: what its ``move_started`` says (first tick ``move.at_tick``)."""

    move: ScheduledMove
    info: PlanInfo
    motion: Motion


@dataclass(frozen=True)
class Taken:
    """A plan due on this tick: the plan (None when it failed: ``error``, the goal's refusal), whether it was
    late, and the announcement still to make (a preemption whose plan was not ready before its tick)."""

    move: ScheduledMove
    planned: PlannedPreemption | PlannedStart | None
    error: ValueError | None
    late: bool
    announcement: Announcement | None


Submit = Callable[..., Future]
"""``executor.submit``: runs ``fn(*args)`` in the worker, returns its future."""


class PlanScheduler:
    """The plan in flight (at most one) and the goal queued behind it; used on the tick path only (module doc)."""

    def __init__(self, submit: Submit, switch: SwitchInterval, start_lead_ticks: int = 0) -> None:
        """``start_lead_ticks``: a move from rest begins this many ticks after the tick its plan was seen ready
        (:meth:`start_announcement`), so that what is sent at once (a trajectory controller's whole move, stamped
        with its first tick) arrives before that tick; 0: at the first tick after its plan is ready."""
        self._submit = submit
        self._switch = switch
        self.start_lead_ticks = start_lead_ticks
        self._start_tick: int | None = None
        self.move: ScheduledMove | None = None
        """The move being planned, None when no plan is in flight."""
        self._future: Future | None = None
        self._finished: SimpleQueue[Future] = SimpleQueue()  # the worker's futures, put there once done
        self._ready = False  # the plan in flight is done (seen on the queue)
        self._announced = False
        self._queued: tuple[MoveGoal, int] | None = None
        self.late = 0
        """Preemptions whose plan was not ready at their tick."""

    @property
    def busy(self) -> bool:
        return self.move is not None

    def preempt(self, request: AnyPreemption, law: str, move: ScheduledMove) -> None:
        """Plan ``request`` (a preemption at ``move.at_tick``) in the worker."""
        if move.at_tick is None:
            raise ValueError("a preemption's move must name its at_tick")
        self._schedule(move, plan_preemption, request, law)

    def start(self, request: AnyStart, move: ScheduledMove) -> None:
        """Plan ``request`` (a move from rest) in the worker; it begins at the first tick after it is ready."""
        if move.at_tick is not None:
            raise ValueError(f"a move from rest begins when planned, at_tick must be None, got {move.at_tick}")
        self._schedule(move, plan_start, request)

    def _schedule(self, move: ScheduledMove, job: Callable[..., object], *args: object) -> None:
        if self.move is not None:
            raise RuntimeError(f"move {self.move.move_id} is still being planned: queue the goal instead")
        self._switch.lower()  # the worker restores it (plan_*), before its future is done
        try:
            future = self._submit(job, *args, self._switch)
        except BaseException:
            self._switch.restore()
            raise
        self.move, self._future, self._ready, self._announced = move, future, False, False
        self._start_tick = None
        future.add_done_callback(self._finished.put)  # in the worker when it finishes (here if it already has)

    def _done(self) -> bool:
        """The plan in flight is done: its future came through the queue (stale ones, of plans taken late, skipped)."""
        while not self._ready and not self._finished.empty():
            self._ready = self._finished.get_nowait() is self._future
        return self._ready

    def queue(self, targets: MoveGoal, goal_stamp: int) -> int | None:
        """A goal that arrived while a plan is in flight: planned next (latest wins). Returns the goal stamp
        of the goal it supersedes, to refuse, or None."""
        superseded = None if self._queued is None else self._queued[1]
        self._queued = (targets, goal_stamp)
        return superseded

    def take_queued(self) -> tuple[MoveGoal, int] | None:
        """The queued goal (targets, goal stamp), now to be planned, or None."""
        queued, self._queued = self._queued, None
        return queued

    def wait(self, timeout_s: float | None = None) -> bool:
        """Wait up to ``timeout_s`` for the plan in flight to be ready (done or failed); True when it is, or
        when none is in flight. Never on the tick path (a test, or a caller that must not go on before)."""
        future = self._future
        return future is None or not wait([future], timeout=timeout_s).not_done

    def has_work(self, streamer_tick: int) -> bool:
        """Something to do on this tick (an announcement or a plan due), asked on every tick while a plan is in
        flight: one call, no lock, no allocation."""
        move = self.move
        if move is None:
            return False
        if move.at_tick is None:
            return self._done()
        return streamer_tick == move.at_tick or (not self._announced and self._done())

    def announcement(self) -> Announcement | None:
        """A preemption's plan just became ready (and did not fail): what to announce, once; else None."""
        move, future = self.move, self._future
        if self._announced or move is None or move.at_tick is None or future is None or not self._done():
            return None
        self._announced = True
        if future.exception() is not None:
            return None
        planned, info = future.result()
        return Announcement(move, info, planned.motion)

    def start_announcement(self, streamer_tick: int) -> tuple[PlannedStart, int] | None:
        """With a start lead: a move from rest's plan just became ready (and did not fail), seen on the tick
        the streamer is about to step: the plan and the streamer tick it begins at, ``start_lead_ticks`` later;
        once, else None."""
        move, future = self.move, self._future
        if (self.start_lead_ticks == 0 or self._announced or move is None or move.at_tick is not None
                or future is None or not self._done()):
            return None
        self._announced = True
        self._start_tick = streamer_tick + self.start_lead_ticks
        if future.exception() is not None:
            return None
        return future.result(), self._start_tick

    def due(self, streamer_tick: int) -> bool:
        """The plan takes effect on the tick the streamer is about to step (``streamer_tick``)."""
        move = self.move
        if move is None:
            return False
        if move.at_tick is None:
            if not self._done():
                return False
            return self.start_lead_ticks == 0 or (self._start_tick is not None and streamer_tick >= self._start_tick)
        return streamer_tick == move.at_tick

    def take(self) -> Taken:
        """The due plan, the scheduler free again; a late preemption's plan is waited for here (counted).

        A plan that failed with ValueError comes back as ``error``; any other exception is raised."""
        move, future = self.move, self._future
        if move is None or future is None:
            raise RuntimeError("no plan in flight")
        late = move.at_tick is not None and not (self._done() or future.done())  # once a plan: the lock is fine
        self.late += late
        self.move, self._future = None, None
        try:
            result = future.result()
        except ValueError as exc:
            return Taken(move, None, exc, late, None)
        if move.at_tick is None:
            return Taken(move, result, None, late, None)
        planned, info = result
        pending = None if self._announced else Announcement(move, info, planned.motion)
        return Taken(move, planned, None, late, pending)
