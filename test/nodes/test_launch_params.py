"""`flexaxis launch --params` on bad files, and the merged parameter file (issue 16, item 10)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from flexaxis_sim.graph.launcher import Graph, read_params_file

BAD = {
    "python_tag": ("a: !!python/object:os.system x\n", "not a safe YAML parameter file at line 1"),
    "list": ("- 1\n- 2\n", "must map node names to parameters, got a YAML list"),
    "unclosed": ("planner: [1\n", "not a safe YAML parameter file at line 2"),
    "section": ("planner: 3\n", "section 'planner' must be a mapping"),
    "aliases": ("a: &a [x, x]\n" + "".join(f"{c}: &{c} [*{p}, *{p}]\n" for p, c in zip("abcdefghij", "bcdefghijk")) * 8,
                "aliases"),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_a_bad_params_file_is_a_clear_error(name, tmp_path):
    text, expected = BAD[name]
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    with pytest.raises(ValueError, match=expected):  # before: ConstructorError, AttributeError tracebacks
        read_params_file(path)


def test_the_cli_prints_no_traceback(tmp_path):
    path = tmp_path / "list.yaml"
    path.write_text(BAD["list"][0])
    run = subprocess.run([sys.executable, "-m", "flexaxis_planner.cli", "launch", "--params", str(path)],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and "Traceback" not in run.stderr and "got a YAML list" in run.stderr


def test_the_merged_params_file_is_removed_on_stop(tmp_path):
    graph = Graph(params_file=None, nodes=()).start()
    merged = graph.merged_params
    assert merged.is_file()
    graph.stop()
    assert not merged.exists()  # before: one flexaxis_params_*.yaml left behind per launch
