"""A counter line on stderr while the study's sweeps run.

On a terminal the line is rewritten in place ("study: fig. 9-11 sweep 37/160"); otherwise
one line is written when each stage ends, so logs stay short.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["Progress", "Stage"]


class Stage:
    """One sweep: ``advance(n)`` counts n steps of ``total``."""

    def __init__(self, progress: "Progress", name: str, total: int = 0) -> None:
        self._progress = progress
        self.name = name
        self.total = max(int(total), 0)
        self.done = 0
        self._start = time.perf_counter()

    def expect(self, n: int) -> None:
        """Announce n more steps (the total grows as a sweep learns its size)."""
        self.total += max(int(n), 0)

    def advance(self, n: int = 1) -> None:
        self.done = min(self.done + n, self.total)
        self._progress.show(self)

    def __enter__(self) -> "Stage":
        self._progress.show(self)
        return self

    def __exit__(self, *exc: object) -> None:
        self._progress.finish(self, time.perf_counter() - self._start)


class Progress:
    """Writes stage counters to ``stream`` (stderr); ``enabled=False`` keeps quiet."""

    def __init__(self, stream: TextIO | None = None, enabled: bool = True) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.live = enabled and bool(getattr(self.stream, "isatty", lambda: False)())
        self.finished: list[tuple[str, int, float]] = []

    def stage(self, name: str, total: int = 0) -> Stage:
        return Stage(self, name, total)

    def show(self, stage: Stage) -> None:
        if self.live:
            self.stream.write(f"\rstudy: {stage.name} {stage.done}/{stage.total}\x1b[K")
            self.stream.flush()

    def finish(self, stage: Stage, elapsed_s: float) -> None:
        self.finished.append((stage.name, stage.done, elapsed_s))
        if not self.enabled:
            return
        line = f"study: {stage.name} {stage.done}/{stage.total} done in {elapsed_s:.1f} s"
        self.stream.write(("\r" + line + "\x1b[K\n") if self.live else line + "\n")
        self.stream.flush()

    def note(self, message: str) -> None:
        if self.enabled:
            self.stream.write(f"study: {message}\n")
            self.stream.flush()
