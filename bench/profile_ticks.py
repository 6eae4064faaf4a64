"""Where a tick's time goes: py-spy on each node of a running graph, summed by function.

Starts the graph from the shipped parameter file (lockstep: one move, then a long lockstep hold, so the servo
loop runs at full speed; realtime: at rest at 1 kHz), samples each node with ``py-spy record`` for ``--seconds``,
and prints, per node, the functions with the largest share of samples, on their own ("self") and with what they
call ("inclusive"). With ``--native``, C and C++ frames too (the middleware under ``Publisher.publish``); the
sampling then slows the nodes down, so shares are only indicative.

py-spy is not a dependency of the project: ``.venv/bin/pip install py-spy`` first. It needs ptrace rights over
the nodes (root, or ``kernel.yama.ptrace_scope`` 0).

Run: .venv/bin/python bench/profile_ticks.py [--pacing lockstep|realtime] [--seconds 15] [--native] [--out DIR]
"""

from __future__ import annotations

import argparse
import collections
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SAMPLES_PER_S = 250
SHOWN = 15


def frame_name(frame: str) -> str:
    """``function (path/file.py:line)`` -> ``function (file.py)``."""
    function, _, where = frame.partition(" (")
    return f"{function} ({where.split(':')[0].rsplit('/', 1)[-1].rstrip(')')})" if where else function


def shares(raw: Path) -> tuple[int, collections.Counter, collections.Counter]:
    """Samples, self counts and inclusive counts by function from py-spy's raw (collapsed) output."""
    own: collections.Counter = collections.Counter()
    inclusive: collections.Counter = collections.Counter()
    total = 0
    for line in raw.read_text().splitlines():
        stack, _, count = line.rpartition(" ")
        n = int(count)
        total += n
        frames = [frame_name(f) for f in stack.split(";")[1:]] or ["?"]  # the first frame names the thread
        own[frames[-1]] += n
        for name in set(frames):
            inclusive[name] += n
    return total, own, inclusive


def profile(pacing: str, seconds: float, native: bool, out: Path) -> float:
    from flexaxis_sim.graph.client import GraphClient
    from flexaxis_sim.graph.launcher import Graph, default_params_file

    spy = shutil.which("py-spy", path=str(Path(sys.executable).parent)) or shutil.which("py-spy")
    if spy is None:
        raise SystemExit("py-spy not found: .venv/bin/pip install py-spy")
    args = ["-p", f"pacing:={pacing}", "-p", f"output_dir:={out}", "-p", "bag_name:=profiled"]
    if pacing == "lockstep":
        args += ["-p", "lockstep_hold_s:=600.0"]
    with Graph(params_file=default_params_file(), ros_args=args) as graph, \
            GraphClient("profile_ticks", watch=graph.check_alive) as client:
        client.wait_for_nodes(timeout_s=60)
        if pacing == "lockstep":
            client.send_goal(["x"], [0.5])

        def tick() -> int | None:
            beats = [r for r in client.statuses if r.values.get("event") == "heartbeat" and "tick" in r.values]
            return int(beats[-1].values["tick"]) if beats else None

        client.spin_until(lambda: tick() is not None and tick() > 2000, 30.0)
        options = ["--native"] if native else ["--nonblocking"]
        spies = [subprocess.Popen([spy, "record", "-p", str(p.pid), "-r", str(SAMPLES_PER_S), "-d", str(int(seconds)),
                                   "--format", "raw", *options, "-o", str(out / f"{name}.txt")],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
                 for name, p in graph.processes.items()]
        k0, t0 = tick(), time.monotonic()
        client.spin_until(lambda: all(s.poll() is not None for s in spies), seconds + 60.0)
        return (tick() - k0) / (time.monotonic() - t0)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pacing", choices=("lockstep", "realtime"), default="lockstep")
    parser.add_argument("--seconds", type=float, default=15.0)
    parser.add_argument("--native", action="store_true")
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="profile_ticks_"))
    out.mkdir(parents=True, exist_ok=True)
    rate = profile(args.pacing, args.seconds, args.native, out)
    print(f"{args.pacing}: {rate:.0f} ticks a second while sampled; raw stacks in {out}")
    for raw in sorted(out.glob("*.txt")):
        total, own, inclusive = shares(raw)
        print(f"\n{raw.stem}: {total} samples")
        for title, counts in (("self", own), ("inclusive", inclusive)):
            print(f"  {title}:")
            for name, n in counts.most_common(SHOWN):
                print(f"    {100 * n / max(total, 1):5.1f} %  {name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
