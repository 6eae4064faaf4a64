"""What the bag-reading verbs share."""

from __future__ import annotations

import sys
from collections.abc import Sequence


def report_damage(verb: str, bag: object, problems: Sequence[str], outcome: str) -> int:
    """Print the problems found in a damaged bag and what was still done; returns exit code 1."""
    for problem in problems:
        print(f"problem: {problem}", file=sys.stderr)
    print(f"flexaxis {verb}: {bag} is damaged; {outcome}", file=sys.stderr)
    return 1
