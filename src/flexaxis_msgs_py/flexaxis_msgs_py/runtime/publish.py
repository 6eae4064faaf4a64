"""Publishing that never kills a node: a failed write is retried, counted and reported.

A reliable KEEP_ALL writer whose reader falls behind blocks, and rmw gives up with
``RCLError: Failed to publish`` (a ``RuntimeError``); a transient DDS error looks the
same. :class:`GuardedPublisher` retries such a write ``retries`` times, then drops
it, and counts both, so the node goes on and says on its status topic what it lost.
No rclpy import: it wraps any object with ``publish``.
"""

from __future__ import annotations

import time
from typing import Any


class GuardedPublisher:
    """``publish(msg) -> bool``: True when written, False when dropped after the retries."""

    def __init__(self, publisher: Any, name: str, retries: int = 2, backoff_s: float = 0.0005) -> None:
        self.publisher = publisher
        self.name = name
        self.retries = retries
        self.backoff_s = backoff_s
        self.retried = 0  # writes that failed at least once and went out on a retry
        self.dropped = 0  # writes given up after every retry failed
        self.last_error = ""

    def publish(self, msg: Any) -> bool:
        for attempt in range(self.retries + 1):
            try:
                self.publisher.publish(msg)
            except RuntimeError as exc:  # rclpy's RCLError: a timed-out or failed DDS write
                self.last_error = str(exc)
                if attempt < self.retries:
                    time.sleep(self.backoff_s * (attempt + 1))
                continue
            if attempt:
                self.retried += 1
            return True
        self.dropped += 1
        return False

    def get_subscription_count(self) -> int:
        return int(self.publisher.get_subscription_count())

    def as_values(self) -> dict[str, Any]:
        """Status keys: ``<name>_publish_retried``, ``<name>_publish_dropped``, the last error."""
        values: dict[str, Any] = {f"{self.name}_publish_retried": self.retried, f"{self.name}_publish_dropped": self.dropped}
        if self.last_error:
            values[f"{self.name}_publish_error"] = self.last_error
        return values


def publish_values(publishers: list[GuardedPublisher]) -> dict[str, Any]:
    """The status keys of several guarded publishers, merged."""
    values: dict[str, Any] = {}
    for publisher in publishers:
        values.update(publisher.as_values())
    return values
