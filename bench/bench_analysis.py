"""Cost of ``flexaxis analyze`` against reading the same bag, on a synthetic monitor recording.

The recording holds ``moves`` moves, written as the monitor writes them (setpoints and load
positions at 1 kHz, move events, the monitor's reports; the generator of the analysis tests,
test/analysis/analysis_bags.py). Peers measured in the same run, best of ``repeats``:

- read: iterate every message of the bag (BagReader), no decoding;
- decode: read the servo topics and decode every setpoint and position (the CDR codec);
- analyze: :func:`analyze_bag`, which also feeds the monitor's core (MonitorCore) and measures each move;
- outputs: :func:`write_outputs` without figures (summary.json, report.md, table), and the time of
  one per-move figure and of the by-law figure.

Times are wall seconds (the figures are I/O and rendering); per-message figures in microseconds.

Run: ``.venv/bin/python bench/bench_analysis.py [--moves N] [--repeats N]``
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "test" / "analysis"))

from analysis_bags import LOAD, SETPOINT, Move, write_recording  # noqa: E402

from flexaxis_msgs_py.cdr import decode_joint_state, decode_setpoint  # noqa: E402
from flexaxis_sim.analysis.figures import law_figure, move_figure  # noqa: E402
from flexaxis_sim.analysis.recompute import analyze_bag  # noqa: E402
from flexaxis_sim.analysis.report import write_outputs  # noqa: E402
from flexaxis_sim.bag.reader import open_bag  # noqa: E402

LAWS = ("zvd", "jerk", "ei", "sine", "mzv")


def _best(repeats: int, run) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - start)
    return best


def run(moves: int = 10, repeats: int = 3) -> dict:
    """Seconds and µs/message of reading, decoding and analysing one recording; output and figure times."""
    root = Path(tempfile.mkdtemp(prefix="bench_analysis_"))
    try:
        plan = [Move(LAWS[i % len(LAWS)], 0.9 if i % 2 == 0 else 0.0, case=f"case{i % 3}") for i in range(moves)]
        bag = write_recording(root / "bag", plan).path
        messages = sum(1 for _ in open_bag(bag))

        def decode() -> None:
            for message in open_bag(bag).messages((SETPOINT, LOAD)):
                (decode_setpoint if message.topic == SETPOINT else decode_joint_state)(message.data)

        read_s = _best(repeats, lambda: sum(1 for _ in open_bag(bag)))
        decode_s = _best(repeats, decode)
        analyze_s = _best(repeats, lambda: analyze_bag(bag))
        analysis = analyze_bag(bag)
        outputs_s = _best(repeats, lambda: write_outputs(analysis, root / "out", figures=False))
        figure_s = _best(repeats, lambda: move_figure(analysis.moves[0], 2e-4, root / "move.png"))
        law_s = _best(repeats, lambda: law_figure(analysis, root / "law.png"))
    finally:
        shutil.rmtree(root, ignore_errors=True)
    per = 1e6 / messages
    return {
        "moves": moves,
        "messages": messages,
        "read_s": read_s,
        "decode_s": decode_s,
        "analyze_s": analyze_s,
        "read_us_per_message": read_s * per,
        "decode_us_per_message": decode_s * per,
        "analyze_us_per_message": analyze_s * per,
        "analyze_over_read": analyze_s / read_s,
        "analyze_over_decode": analyze_s / decode_s,
        "outputs_s": outputs_s,
        "move_figure_s": figure_s,
        "law_figure_s": law_s,
        "load_average": os.getloadavg()[0],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--moves", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    r = run(args.moves, args.repeats)
    print(f"bench_analysis: {r['moves']} moves, {r['messages']} messages, load average {r['load_average']:.2f}")
    print(f"{'step':<22}{'s':>9}{'µs/message':>12}{'x read':>8}")
    for name, key in (("read (peer)", "read"), ("read + decode (peer)", "decode"), ("analyze_bag", "analyze")):
        seconds = r[f"{key}_s"]
        print(f"{name:<22}{seconds:>9.3f}{r[f'{key}_us_per_message']:>12.1f}{seconds / r['read_s']:>8.2f}")
    print(f"analyze / decode: {r['analyze_over_decode']:.2f}")
    print(f"write_outputs without figures: {r['outputs_s']:.3f} s; one move figure {r['move_figure_s']:.3f} s; "
          f"by-law figure {r['law_figure_s']:.3f} s")


if __name__ == "__main__":
    main()
