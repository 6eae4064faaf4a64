"""The README's user test runs as written, through the installed pytest plugin, in a pytest of its own."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from readme_blocks import code_blocks, readme_section

pytestmark = pytest.mark.graph


def test_the_readme_user_test_passes_as_written(tmp_path: Path) -> None:
    (block,) = code_blocks(readme_section("Testing your own system"), "python")
    (tmp_path / "test_mine.py").write_text(block)
    env = {**os.environ, "FLEXAXIS_TEST_DOMAIN": os.environ["ROS_DOMAIN_ID"]}
    result = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "test_mine.py"],
                            cwd=tmp_path, env=env, capture_output=True, text=True, timeout=240)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-2000:]
    assert "1 passed" in result.stdout
