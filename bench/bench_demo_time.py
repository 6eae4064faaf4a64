"""The README's demo time: `flexaxis demo` (every part) timed, against the range the README states.

The README says "The whole demo takes N to M s on an otherwise idle" machine; this runs the demo
once into a temporary directory and fails (status 1) when its wall time falls outside that range on
an idle machine (1-minute load average below the number of cores before the run): the README
drifted from what the demo costs. On a busy machine it prints the time and the load, unchecked
(lockstep pacing: slower there, never wrong). Slow (minutes), so it is a benchmark, not a test.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"
STATED = re.compile(r"The whole demo takes (\d+) to (\d+) s on an\s+otherwise idle")


def stated_range_s(text: str) -> tuple[float, float]:
    """The (low, high) seconds the README states for the whole demo."""
    found = STATED.search(text)
    if found is None:
        raise ValueError(f"{README.name} states no demo time ('The whole demo takes N to M s on an otherwise idle ...')")
    return float(found.group(1)), float(found.group(2))


def main() -> int:
    low, high = stated_range_s(README.read_text())
    load, cores = os.getloadavg()[0], os.cpu_count() or 1
    with tempfile.TemporaryDirectory(prefix="flexaxis_demo_time_") as out:
        started = time.monotonic()
        run = subprocess.run([sys.executable, "-m", "flexaxis_planner.cli", "demo"], cwd=out,
                             capture_output=True, text=True)
        elapsed = time.monotonic() - started
    print(f"flexaxis demo: {elapsed:.0f} s wall (README: {low:g} to {high:g} s idle), load average {load:.1f} "
          f"on {cores} cores before it, exit status {run.returncode}")
    if run.returncode != 0:
        print(run.stdout[-2000:] + run.stderr[-2000:])
        return 1
    if load >= cores:
        print("not checked: the machine is busy, the README's range is for an idle one")
        return 0
    if not low <= elapsed <= high:
        print(f"drift: the README's demo time ({low:g} to {high:g} s) does not hold")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
