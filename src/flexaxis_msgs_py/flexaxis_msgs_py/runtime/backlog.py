"""A fast stream's subscription that takes every waiting message at once: no event per lost sample. No rclpy.

rclpy's ``EventsExecutor`` queues one event per sample the middleware announces and takes one
message per event. When a node handles fewer samples than arrive (beside a CPU hog), the reader's
KEEP_LAST history overwrites the oldest unread samples, but their events stay queued: every later
event still finds a sample to take (the newer ones), so the queue never drains and grows by one
event (about 150 bytes of native memory, outside Python's allocator) per sample lost. Measured:
the axis and the monitor grew 200-400 MB/h in the soak, in step with the setpoints they lost.

:class:`Backlog` is the bounded queue, pure; :class:`BatchedSubscription` is the node's side: its
callback takes every message the reader holds into the backlog (so the events of those samples
find nothing and cost one empty take each), and the handler runs on them in arrival order, at once
when the node keeps up, else in batches of at most ``BATCH`` scheduled behind the events already
queued (timers and other subscriptions run in between). The backlog keeps the newest ``limit``
messages, as the KEEP_LAST history did, and counts what it dropped; None (KEEP_ALL) drops nothing.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from typing import Any

BATCH = 64
"""Messages handled per scheduled batch before the other callbacks get their turn (64 ms of a 1 kHz stream)."""


class Backlog:
    """Messages taken and not handled yet: the newest ``limit`` (None: all), oldest first; ``dropped`` counts the rest."""

    def __init__(self, limit: int | None) -> None:
        if limit is not None and limit < 1:
            raise ValueError(f"limit must be a positive number of messages or None, got {limit}")
        self.limit = limit
        self._items: deque[Any] = deque()
        self.dropped = 0
        self.taken = 0
        self.peak = 0

    def push(self, item: Any) -> None:
        self._items.append(item)
        self.taken += 1
        if self.limit is not None and len(self._items) > self.limit:
            self._items.popleft()
            self.dropped += 1
        self.peak = max(self.peak, len(self._items))

    def pop(self, count: int) -> list[Any]:
        """Up to ``count`` of the oldest messages, removed."""
        return [self._items.popleft() for _ in range(min(count, len(self._items)))]

    def __len__(self) -> int:
        return len(self._items)


class BatchedSubscription:
    """A subscription whose callback drains the reader into a :class:`Backlog` (module docstring).

    ``node``: an rclpy node (``create_subscription``, ``executor``); ``handler`` gets each message (raw bytes
    with ``raw=True``); ``on_error(exc)`` gets what a handler raised in a scheduled batch (there no caller
    would catch it, and an exception would end the executor's spin). ``limit``: the backlog's bound, the
    reader's KEEP_LAST depth (None for KEEP_ALL).
    """

    def __init__(self, node: Any, msg_type: Any, topic: str, handler: Callable[[Any], None], qos_profile: Any,
                 limit: int | None, on_error: Callable[[Exception], None], raw: bool = True) -> None:
        self.handler = handler
        self.on_error = on_error
        self.backlog = Backlog(limit)
        self.batches = 0
        self._node = node
        self._scheduled = False
        self.subscription = node.create_subscription(msg_type, topic, self._on_message, qos_profile, raw=raw)

    def _drain(self) -> None:
        """Every message the reader holds now, into the backlog (what an executor's take does, without the event)."""
        sub = self.subscription
        with sub.handle:
            while (taken := sub.handle.take_message(sub.msg_type, sub.raw)) is not None:
                self.backlog.push(taken[0])

    def _on_message(self, msg: Any) -> None:
        self.backlog.push(msg)
        self._drain()
        if self._scheduled:
            return
        if len(self.backlog) == 1:  # keeping up: handled at once, as a plain subscription would
            self.handler(self.backlog.pop(1)[0])
            return
        self._schedule()

    def _schedule(self) -> None:
        self._scheduled = True
        executor = self._node.executor
        if executor is None:  # not spun by an executor (a test driving the callback): handle now
            self._run_batch()
        else:
            executor.create_task(self._run_batch)

    def _run_batch(self) -> None:
        self._scheduled = False
        self.batches += 1
        for msg in self.backlog.pop(BATCH):
            try:
                self.handler(msg)
            except Exception as exc:  # noqa: BLE001 - one bad message never ends the node
                self.on_error(exc)
        if len(self.backlog):
            self._schedule()

    @property
    def dropped(self) -> int:
        """Messages taken from the reader but dropped unhandled (the backlog was full)."""
        return self.backlog.dropped
