"""Waiting for DDS matching in a node test: the middleware matches writers and readers in its own threads."""

from __future__ import annotations

import time

MATCH_TIMEOUT_S = 10.0


def wait_publishers(subscription, count: int, timeout_s: float = MATCH_TIMEOUT_S) -> None:
    """Until ``subscription`` has matched exactly ``count`` publishers (no spin needed)."""
    deadline = time.monotonic() + timeout_s
    while subscription.get_publisher_count() != count:
        assert time.monotonic() < deadline, f"{subscription.topic_name}: {subscription.get_publisher_count()} " \
                                            f"publisher(s) matched, never {count}"
        time.sleep(0.01)
