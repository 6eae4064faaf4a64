"""The backlog of a fast subscription: bounded, in order, and no executor event left behind per lost sample.

The last tests run a model of rclpy's EventsExecutor (one queued event per sample the reader announces,
one take per event, the reader a KEEP_LAST history) beside an overloaded handler: with a plain
subscription the event queue grows by one per sample the history overwrote (the soak's native memory
growth), with :class:`BatchedSubscription` it stays bounded. No rclpy.
"""

from __future__ import annotations

from collections import deque
from typing import Any

import pytest

from flexaxis_msgs_py.runtime.backlog import BATCH, Backlog, BatchedSubscription


def test_backlog_keeps_the_newest_in_order_and_counts_what_it_dropped():
    backlog = Backlog(limit=3)
    for i in range(5):
        backlog.push(i)
    assert len(backlog) == 3
    assert backlog.dropped == 2 and backlog.taken == 5
    assert backlog.pop(2) == [2, 3]
    assert backlog.pop(10) == [4]
    assert backlog.pop(1) == []


def test_an_unbounded_backlog_drops_nothing():
    backlog = Backlog(limit=None)
    for i in range(10_000):
        backlog.push(i)
    assert len(backlog) == 10_000 and backlog.dropped == 0


@pytest.mark.parametrize("limit", [0, -1])
def test_a_limit_below_one_is_refused_by_name(limit):
    with pytest.raises(ValueError, match="limit must be a positive number"):
        Backlog(limit)


# --- a model of the executor and the reader ------------------------------------------------------

class Reader:
    """A DDS reader's KEEP_LAST history; every arrival announces one event to the executor."""

    def __init__(self, depth: int, executor: Executor) -> None:
        self.history: deque[int] = deque(maxlen=depth)
        self.executor = executor
        self.subscription: Subscription | None = None

    def arrive(self, sample: int) -> None:
        self.history.append(sample)  # the oldest unread sample is overwritten when full
        self.executor.events.append(("message", self.subscription))

    def take(self) -> int | None:
        return self.history.popleft() if self.history else None


class Handle:
    def __init__(self, reader: Reader) -> None:
        self.reader = reader

    def __enter__(self) -> Handle:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def take_message(self, msg_type: Any, raw: bool) -> tuple[int, dict] | None:
        sample = self.reader.take()
        return None if sample is None else (sample, {})


class Subscription:
    def __init__(self, reader: Reader, callback: Any) -> None:
        self.handle = Handle(reader)
        self.msg_type = int
        self.raw = True
        self.callback = callback
        reader.subscription = self


class Executor:
    """EventsExecutor's shape: a FIFO of events; a message event takes one sample and calls the callback."""

    def __init__(self) -> None:
        self.events: deque[tuple[str, Any]] = deque()

    def create_task(self, fn: Any) -> None:
        self.events.append(("task", fn))

    def run_one(self) -> None:
        kind, what = self.events.popleft()
        if kind == "task":
            what()
            return
        taken = what.handle.take_message(what.msg_type, what.raw)
        if taken is not None:
            what.callback(taken[0])


class Node:
    def __init__(self, depth: int) -> None:
        self.executor = Executor()
        self.reader = Reader(depth, self.executor)

    def create_subscription(self, msg_type: Any, topic: str, callback: Any, qos_profile: Any, raw: bool = True) -> Subscription:
        return Subscription(self.reader, callback)


def overloaded_run(batched: bool, seconds: float = 20.0, handle_ms: float = 3.0, depth: int = 1000) -> dict:
    """A 1 kHz stream into a handler that needs ``handle_ms`` per message (a starved node). The clock advances by
    the handler's cost and 0.02 ms per event, samples arrive as it passes their time (the middleware's threads
    announce them while a handler runs); returns the longest event queue and what was handled."""
    node = Node(depth)
    executor = node.executor
    state = {"ms": 0.0, "arrived": 0, "longest": 0}
    handled: list[int] = []

    def advance(ms: float) -> None:
        state["ms"] += ms
        while state["arrived"] <= state["ms"]:
            node.reader.arrive(state["arrived"])
            state["arrived"] += 1
        state["longest"] = max(state["longest"], len(executor.events))

    def handler(sample: int) -> None:
        handled.append(sample)
        advance(handle_ms)

    if batched:
        BatchedSubscription(node, int, "/x", handler, None, limit=depth, on_error=pytest.fail)
    else:
        node.create_subscription(int, "/x", handler, None)
    while state["ms"] < seconds * 1000.0:
        if executor.events:
            advance(0.02)
            executor.run_one()
        else:
            advance(state["arrived"] - state["ms"])
    return {"longest_queue": state["longest"], "handled": handled, "arrived": state["arrived"]}


def test_the_model_shows_the_plain_subscriptions_event_queue_growing_with_the_samples_lost():
    """The control: one event per arrival, one sample per event; the samples the history overwrote leave their
    events behind, so the queue ends about as long as the samples lost."""
    run = overloaded_run(batched=False)
    lost = run["arrived"] - len(run["handled"])
    assert lost > 0.5 * run["arrived"]
    assert run["longest_queue"] > 0.9 * (lost - 1000)  # all but the history's depth are orphaned events


def test_a_batched_subscription_keeps_the_event_queue_bounded_under_overload():
    run = overloaded_run(batched=True)
    lost = run["arrived"] - len(run["handled"])
    assert lost > 0.5 * run["arrived"]  # as overloaded as the control
    # Bounded by the arrivals during one batch (BATCH messages of 3 ms), not by the run's length:
    assert run["longest_queue"] <= BATCH * 3 + 10
    assert run["handled"] == sorted(run["handled"])  # in arrival order


def test_a_batched_subscription_handles_as_many_messages_as_the_plain_one():
    plain, batched = overloaded_run(batched=False), overloaded_run(batched=True)
    assert len(batched["handled"]) >= 0.95 * len(plain["handled"])


def test_a_batched_subscription_loses_nothing_when_the_node_keeps_up():
    run = overloaded_run(batched=True, handle_ms=0.5)
    assert run["handled"] == list(range(len(run["handled"])))
    assert run["arrived"] - len(run["handled"]) <= 1
    assert run["longest_queue"] <= 2


def test_a_message_is_handled_at_once_when_nothing_waits():
    node = Node(10)
    got: list[int] = []
    sub = BatchedSubscription(node, int, "/x", got.append, None, limit=10, on_error=pytest.fail)
    node.reader.arrive(7)
    node.executor.run_one()
    assert got == [7] and not node.executor.events and sub.batches == 0


def test_what_a_batch_handler_raises_goes_to_on_error_and_the_batch_goes_on():
    node = Node(10)
    got: list[int] = []
    errors: list[Exception] = []

    def handler(sample: int) -> None:
        if sample == 1:
            raise RuntimeError("bad sample")
        got.append(sample)

    BatchedSubscription(node, int, "/x", handler, None, limit=10, on_error=errors.append)
    for i in range(4):
        node.reader.arrive(i)
    while node.executor.events:
        node.executor.run_one()
    assert got == [0, 2, 3]
    assert [str(e) for e in errors] == ["bad sample"]


def test_a_full_backlog_drops_the_oldest_and_counts_them():
    node = Node(100)
    got: list[int] = []
    sub = BatchedSubscription(node, int, "/x", got.append, None, limit=5, on_error=pytest.fail)
    for i in range(20):  # all arrive before the first event runs
        node.reader.arrive(i)
    while node.executor.events:
        node.executor.run_one()
    assert got == list(range(15, 20))
    assert sub.dropped == 15
