"""`flexaxis analyze BAG [--out DIR] [--json]`: recompute and report every move of a recording.

Exit status: 0 when the bag was read completely, 1 when it is damaged (the outputs
then hold what could be read, and the problems are listed), 2 with a one-line error
when the input is not a readable flexaxis recording or the outputs cannot be written.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from flexaxis_msgs_py.json_rules import print_json
from flexaxis_sim.verbs._common import report_damage, report_error

DESCRIPTION = (
    "Recompute every move's metrics from a monitor recording (rosbag2 directory or .mcap), "
    "check them against the monitor's reports, write summary.json, report.md and figures."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", type=Path, help="bag directory (metadata.yaml + .mcap files) or one .mcap file")
    parser.add_argument("--out", type=Path, default=None,
                        help="output directory (default: BAG/analysis, or <name>_analysis next to a .mcap file)")
    parser.add_argument("--json", action="store_true", help="print summary.json instead of the table")
    parser.add_argument("--no-figures", action="store_true", help="write no PNG figures")
    parser.add_argument("--max-move-figures", type=int, default=100, metavar="N",
                        help="at most N per-move figures (the first move of each law and case first; default 100)")
    parser.add_argument("--settle-s", type=float, default=None, help="measurement window after T_f, s (default: the bag's)")
    parser.add_argument("--band-m", type=float, default=None, help="cycle-time band, m (default: the bag's)")
    parser.add_argument("--measure", choices=("load", "encoder"), default=None,
                        help="signal measured against the reference (default: the bag's)")


def default_out_dir(bag: Path) -> Path:
    """BAG/analysis for a bag directory, <stem>_analysis beside a single file."""
    return bag / "analysis" if bag.is_dir() else bag.with_name(f"{bag.stem}_analysis")


def main(args: argparse.Namespace) -> int:
    from mcap.exceptions import McapError

    from flexaxis_sim.analysis import analyze_bag, format_table, summary, write_outputs

    try:
        analysis = analyze_bag(args.bag, settle_s=args.settle_s, band_m=args.band_m, measure=args.measure)
    except (ValueError, OSError, McapError) as exc:  # BagError and NoFlexaxisTopicsError are ValueErrors
        return report_error("analyze", str(exc))
    except Exception as exc:  # never a traceback for a bad input: name what failed
        return report_error("analyze", f"cannot analyse {args.bag}: {type(exc).__name__}: {exc}")

    out = args.out if args.out is not None else default_out_dir(args.bag)
    try:
        written = write_outputs(analysis, out, figures=not args.no_figures, max_move_figures=args.max_move_figures)
    except (ValueError, OSError) as exc:
        return report_error("analyze", f"cannot write the outputs to {out}: {exc}")

    if args.json:
        print_json(summary(analysis))
    else:
        print(format_table(analysis))
        figures = len(written.get("moves", [])) + (written.get("by_law") is not None)
        print(f"\nwrote {written['summary']}, {written['report'].name}, {written['table'].name} and {figures} figures")
        compared, mismatched = analysis.compared, analysis.mismatched
        if compared:
            print(f"monitor check: {len(compared) - len(mismatched)} of {len(compared)} reported moves agree")
        for move in mismatched:
            print(f"  move {move.values['move_id']} ({move.joint}) differs in {', '.join(move.mismatches)}")
    for note in analysis.notes:
        print(f"note: {note}", file=sys.stderr)
    if analysis.problems:
        return report_damage("analyze", args.bag, analysis.problems, "the outputs hold what could be read")
    return 0
