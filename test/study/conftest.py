"""One quick study run through the `flexaxis study` command, shared by the study tests."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

FLEXAXIS = Path(sys.executable).with_name("flexaxis")


@dataclass
class StudyRun:
    out: Path
    returncode: int
    stdout: str
    stderr: str

    @property
    def numbers(self) -> dict:
        def refuse(constant: str) -> None:
            raise ValueError(f"study.json holds the non-JSON constant {constant}")

        return json.loads((self.out / "study.json").read_text(encoding="utf-8"), parse_constant=refuse)

    @property
    def claims_md(self) -> str:
        return (self.out / "claims.md").read_text(encoding="utf-8")


@pytest.fixture(scope="session")
def study_run(tmp_path_factory) -> StudyRun:
    out = tmp_path_factory.mktemp("study") / "quick"
    env = dict(os.environ, MPLBACKEND="Agg")
    done = subprocess.run([str(FLEXAXIS), "study", "--quick", "--out", str(out)], capture_output=True, text=True,
                          timeout=240, env=env)
    return StudyRun(out, done.returncode, done.stdout, done.stderr)
