"""Log lines at most once a period per call site, cheaply.

rclpy's own ``throttle_duration_sec`` inspects the caller's frames on every call (about 2 ms), so a
throttled line on a path hit at servo rate (a refused setpoint, a flood of goals) still costs the
ticks that much each time. Here a call that is not due costs one clock read.
"""

from __future__ import annotations

import time
from typing import Any

from flexaxis_msgs_py.trust import Throttle

__all__ = ["ThrottledLog"]


class ThrottledLog:
    """``log.warning(key, text)`` / ``log.error(key, text)``: at most one line per ``period_s`` for each ``key``."""

    def __init__(self, logger: Any, period_s: float = 1.0) -> None:
        self.logger = logger
        self.period_s = period_s
        self._throttles: dict[str, Throttle] = {}

    def due(self, key: str) -> bool:
        throttle = self._throttles.setdefault(key, Throttle(self.period_s))
        return throttle.due(time.monotonic_ns())

    def warning(self, key: str, text: str) -> None:
        if self.due(key):
            self.logger.warning(text)

    def error(self, key: str, text: str) -> None:
        if self.due(key):
            self.logger.error(text)
