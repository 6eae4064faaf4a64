"""ThrottledLog: one line a period per call site, the rest cost no logging."""

from __future__ import annotations

from flexaxis_msgs_py.runtime.throttled_log import ThrottledLog


class _Logger:
    def __init__(self):
        self.lines = []

    def warning(self, text):
        self.lines.append(("warning", text))

    def error(self, text):
        self.lines.append(("error", text))


def test_one_line_a_period_for_each_key():
    logger = _Logger()
    log = ThrottledLog(logger, period_s=3600.0)
    for k in range(1000):
        log.warning("refused", f"refused {k}")
        log.error("lost", f"lost {k}")
    assert logger.lines == [("warning", "refused 0"), ("error", "lost 0")]
    quick = ThrottledLog(logger, period_s=0.0)
    quick.warning("refused", "again")
    quick.warning("refused", "and again")
    assert logger.lines[-2:] == [("warning", "again"), ("warning", "and again")]
