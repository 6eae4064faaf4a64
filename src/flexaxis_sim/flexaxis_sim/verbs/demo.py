"""`flexaxis demo`: what `make demo` runs — the paper's experiment through the ROS graph."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

DESCRIPTION = "Run every law through planner, axis and monitor at three stiffness cases; write runs/<timestamp>/."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--laws", default=None, help="comma-separated laws (default: every law)")
    parser.add_argument("--cases", default=None, help="comma-separated cases: nominal, stiffness-30%%, stiffness+30%% (default: all)")
    parser.add_argument("--distance", type=float, default=0.9, help="move length, m (default 0.9, the paper's)")
    parser.add_argument("--settle", type=float, default=5.0,
                        help="measurement window after T_f, s (default 5.0: long enough for bang-bang to settle); grown and run again when a move needs more")
    parser.add_argument("--out", type=Path, default=Path("runs"), help="parent directory of the run (default runs/)")
    parser.add_argument("--parts", default=None,
                        help="comma-separated parts: main (every law, three stiffness cases), learn (retune from "
                             "identification), machine (an XYZ machine, modes per joint), paths (a timed path with via "
                             "points and a command stream); default: all")
    parser.add_argument("--max-jerk", type=float, default=None,
                        help="jerk limit every law holds, m/s^3 (default: none, as in the paper and the study)")


def main(args: argparse.Namespace) -> int:
    from flexaxis_planner.laws import LAW_NAMES
    from flexaxis_sim.graph.demo import CASES, PART_TITLES, PARTS, DemoConfig, format_case_table, part_lines, run_demo

    config = DemoConfig(
        laws=tuple(args.laws.split(",")) if args.laws else LAW_NAMES,
        cases=tuple(args.cases.split(",")) if args.cases else tuple(CASES),
        distance_m=args.distance,
        settle_s=args.settle,
        out_dir=args.out,
        max_jerk_m_s3=args.max_jerk,
        parts=tuple(args.parts.split(",")) if args.parts else PARTS,
    )
    started = time.monotonic()
    run_dir, written = run_demo(config)
    summary = json.loads((run_dir / "summary.json").read_text())
    print(format_case_table(summary["moves"], config.cases))
    print(f"\n{len(summary['moves'])} moves in {time.monotonic() - started:.1f} s. "
          f"Residual vibration: amplitude of the oscillation after T_f (load position); "
          f"cycle time: inside ±0.2 mm for good; lost: setpoints the monitor missed.")
    for part, values in summary.get("parts", {}).items():
        print(f"\n{PART_TITLES[part]} ({values['wall_time_s']:.1f} s)")
        print("\n".join(part_lines(part, values)))
    print(f"Report: {run_dir / 'report.md'}")
    return 0
