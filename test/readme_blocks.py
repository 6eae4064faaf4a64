"""The README's sections and code blocks, for the tests that run or recompute what it says."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def readme_section(title: str, text: str | None = None) -> str:
    """The body of the README's ``## title`` section (or ``### title``), up to the next ``## `` heading."""
    text = README.read_text() if text is None else text
    for marker in (f"\n## {title}\n", f"\n### {title}\n"):
        if marker in text:
            return text.split(marker, 1)[1].split("\n## ", 1)[0]
    raise KeyError(f"the README has no section {title!r}")


def code_blocks(section: str, language: str) -> list[str]:
    """The fenced ``language`` blocks of ``section``, in order, each as written (without its fences)."""
    return re.findall(rf"```{re.escape(language)}\n(.*?)```", section, flags=re.S)
