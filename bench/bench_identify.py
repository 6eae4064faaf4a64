"""Cost of ``flexaxis identify`` on a long foreign recording, against reading and decoding it alone.

The recording: ``--minutes`` (default 10) of a 6-joint machine's ``/joint_states`` at 1 kHz,
written with rosbags' writer (MCAP), each joint a two-mass axis with its own mode making a
rest-to-rest move every few seconds (test/identify/foreign_bags.py), 5 um noise, 1 um steps.
Peers, each in a fresh child process of this run (so each has its own peak memory):

- import: the child imports what identify imports and stops (the memory baseline; its wall
  time is the import time, left out of the two others);
- floor: open the recording and decode every JointState into per-joint series
  (``read_joint_states``, the reading identify itself does);
- identify: :func:`identify_recording` (reading, finding the moves, identifying each one,
  combining) plus ``identify.json`` (no figures).

Wall seconds and peak resident memory (ru_maxrss; the bag is built in a child too, since a
child starts from its parent's peak); the ratios identify / floor are the figures that matter. Run: ``.venv/bin/python bench/bench_identify.py [--minutes M]``
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "test" / "identify"))

JOINTS = (("j1", 9.8, 0.0132), ("j2", 16.0, 0.03), ("j3", 5.5, 0.04), ("j4", 12.0, 0.02), ("j5", 7.5, 0.03),
          ("j6", 14.0, 0.03))


def _child(mode: str, bag: str, out: str) -> None:
    if mode == "build":  # in a child too: the parent stays small, and a child inherits its peak
        started = time.perf_counter()
        info = build(Path(bag), float(out))
        print(json.dumps({**info, "build_s": time.perf_counter() - started}))
        return
    started = time.perf_counter()
    from flexaxis_sim.bag.foreign import open_recording
    from flexaxis_sim.identify.report import write_outputs
    from flexaxis_sim.identify.run import identify_recording
    from flexaxis_sim.identify.signals import read_joint_states

    start = started if mode == "import" else time.perf_counter()
    count = 0
    if mode == "floor":
        signals = read_joint_states(open_recording(bag), "/joint_states")
        count = sum(s[0].size for s in signals.series.values())
    elif mode == "identify":
        ident = identify_recording(bag)
        write_outputs(ident, Path(out), figures=False)
        count = sum(len(r.moves) for r in ident.joints.values())
    wall = time.perf_counter() - start
    print(json.dumps({"wall_s": wall, "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                      "count": count}))


def _measure(mode: str, bag: Path, out: Path) -> dict:
    env = {**os.environ, "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS", "1")}  # as make sets it
    done = subprocess.run([sys.executable, __file__, "--child", mode, str(bag), str(out)], check=True,
                          capture_output=True, text=True, env=env)
    return json.loads(done.stdout.strip().splitlines()[-1])


def build(path: Path, minutes: float) -> dict:
    from foreign_bags import JointTruth, simulate, write_bag

    seconds = 60.0 * minutes
    moves = int(seconds / 3.0) + 2  # more than fit (a move and its rest take 3.6 to 3.9 s): cut at ``minutes``
    targets = {name: [0.1 + 0.8 * ((k * 0.37 + i * 0.11) % 1.0) for k in range(moves)] for i, (name, _, _) in enumerate(JOINTS)}
    recorded = simulate([JointTruth(n, f, z) for n, f, z in JOINTS], targets, rest_s=3.0, noise_m=5e-6, quantum_m=1e-6)
    keep = int(round(seconds / 1e-3))
    recorded.t = recorded.t[:keep]
    recorded.positions = {k: v[:keep] for k, v in recorded.positions.items()}
    write_bag(path, recorded, storage="mcap", topic="/joint_states")
    return {"samples": int(recorded.t.size), "joints": len(JOINTS), "moves_planned_per_joint": moves}


def run(minutes: float = 10.0) -> dict:
    root = Path(tempfile.mkdtemp(prefix="bench_identify_"))
    try:
        info = _measure("build", root / "bag", Path(str(minutes)))
        info["bag_mb"] = sum(p.stat().st_size for p in (root / "bag").iterdir()) / 1e6
        results = {mode: _measure(mode, root / "bag", root / "out") for mode in ("import", "floor", "identify")}
    finally:
        shutil.rmtree(root, ignore_errors=True)
    floor, ident = results["floor"], results["identify"]
    return {
        **info,
        **{f"{mode}_{key}": value for mode, r in results.items() for key, value in r.items() if key != "count"},
        "decoded_samples": floor["count"],
        "moves_identified": ident["count"],
        "time_ratio_identify_over_floor": ident["wall_s"] / floor["wall_s"],
        "memory_ratio_identify_over_floor": ident["peak_rss_mb"] / floor["peak_rss_mb"],
        "memory_above_import_mb": {"floor": floor["peak_rss_mb"] - results["import"]["peak_rss_mb"],
                                   "identify": ident["peak_rss_mb"] - results["import"]["peak_rss_mb"]},
    }


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == "--child":
        _child(*sys.argv[2:5])
        return
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=10.0)
    args = parser.parse_args()
    result = run(args.minutes)
    for key, value in result.items():
        print(f"{key:>36}: {value:.3f}" if isinstance(value, float) else f"{key:>36}: {value}")


if __name__ == "__main__":
    main()
