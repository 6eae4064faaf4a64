"""`flexaxis study [--out DIR] [--quick]`: the paper's numerical study and its claims table."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

DESCRIPTION = "Reproduce the paper's numerical study (figs. 4, 7, 9-12, eqs. 2, 4) and check its claims."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default=None, metavar="DIR",
                        help="output directory (default runs/study-<timestamp>/)")
    parser.add_argument("--quick", action="store_true", help="coarse sweeps (a few seconds; for tests)")
    parser.add_argument("--quiet", action="store_true", help="no progress lines on stderr")


def default_out_dir(now: float | None = None) -> Path:
    """runs/study-<YYYYmmdd-HHMMSS>/ under the current directory."""
    return Path("runs") / time.strftime("study-%Y%m%d-%H%M%S", time.localtime(now))


def main(args: argparse.Namespace) -> int:
    from flexaxis_sim.study.progress import Progress
    from flexaxis_sim.study.runner import run_study

    out = Path(args.out) if args.out else default_out_dir()
    result = run_study(out, quick=args.quick, progress=Progress(enabled=not args.quiet))
    counts = {v: sum(c.verdict == v for c in result.claims) for v in ("holds", "partly", "does not hold")}
    print(f"study written to {result.out_dir} in {result.elapsed_s:.1f} s: {len(result.files)} files, "
          f"{len(result.claims)} claims (" + ", ".join(f"{n} {v}" for v, n in counts.items()) + ")")
    for claim in result.claims:
        print(f"  {claim.verdict:>13}  {claim.claim}")
    return 0
