"""What the bag-reading verbs (analyze, replay) share: how they report a bad input or a damaged bag."""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence


def report_error(verb: str, text: object) -> int:
    """Print ``text`` as one error line (white space folded); returns exit code 2."""
    print(f"flexaxis {verb}: error: {' '.join(str(text).split())}", file=sys.stderr)
    return 2


def report_damage(verb: str, bag: str | os.PathLike[str], problems: Sequence[str], outcome: str) -> int:
    """Print the problems found in a damaged bag and what was still done; returns exit code 1."""
    for problem in problems:
        print(f"problem: {problem}", file=sys.stderr)
    print(f"flexaxis {verb}: {bag} is damaged; {outcome}", file=sys.stderr)
    return 1
