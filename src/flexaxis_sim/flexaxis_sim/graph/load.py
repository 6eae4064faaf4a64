"""Bounded CPU hogs beside the graph (load tests and benchmarks): one busy process per core.

Every hog spins for at most ``max_s`` seconds even if the test that started it dies,
and :meth:`CpuHogs.stop` (or leaving the ``with`` block) ends them at once.
"""

from __future__ import annotations

import os
import subprocess
import sys

HOG = "import time\nend = time.monotonic() + {max_s}\nwhile time.monotonic() < end:\n    pass\n"


class CpuHogs:
    """``with CpuHogs(): ...`` runs ``count`` (default: one per core) busy loops meanwhile."""

    def __init__(self, count: int | None = None, max_s: float = 180.0) -> None:
        self.count = count or os.cpu_count() or 1
        self.max_s = max_s
        self.processes: list[subprocess.Popen] = []

    def start(self) -> CpuHogs:
        code = HOG.format(max_s=self.max_s)
        self.processes = [subprocess.Popen([sys.executable, "-c", code]) for _ in range(self.count)]
        return self

    def running(self) -> int:
        return sum(p.poll() is None for p in self.processes)

    def stop(self) -> None:
        for p in self.processes:
            if p.poll() is None:
                p.terminate()
        for p in self.processes:
            p.wait(timeout=5)

    def __enter__(self) -> CpuHogs:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()
