"""`flexaxis analyze` and `flexaxis replay` on good, damaged and unrelated inputs: never a traceback."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from analysis_bags import Move, write_recording

from flexaxis_sim.bag.writer import BagWriter

MOVES = [Move("zvd", 0.9), Move("jerk", 0.1), Move("ei", 0.8)]


def flexaxis(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess:
    """The command in a subprocess: what a user sees, tracebacks included."""
    return subprocess.run([sys.executable, "-m", "flexaxis_planner.cli", *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, env={**os.environ, "PYTHONWARNINGS": "ignore"})


@pytest.fixture
def run_verb(capsys):
    """The command in this process (faster); an exception escaping it fails the test."""

    def run(*args: str) -> subprocess.CompletedProcess:
        from flexaxis_planner.cli import main

        code = main([str(a) for a in args])
        out = capsys.readouterr()
        return subprocess.CompletedProcess(args, code, out.out, out.err)

    return run


def assert_clean(result: subprocess.CompletedProcess, code: int) -> None:
    assert "Traceback" not in result.stderr and "Traceback" not in result.stdout, result.stderr
    assert result.returncode == code, (result.returncode, result.stdout, result.stderr)
    if code == 2:
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and "error:" in lines[0], result.stderr


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    return write_recording(tmp_path_factory.mktemp("cli") / "bag", MOVES, writer_options={"chunk_size": 20_000}).path


def test_analyze_a_complete_bag(bag, tmp_path):
    result = flexaxis("analyze", bag, "--out", tmp_path / "out", "--no-figures")
    assert_clean(result, 0)
    rows = [line.split()[0] for line in result.stdout.splitlines()[2:5]]
    assert rows == ["1", "2", "3"]
    assert "monitor check: 3 of 3 reported moves agree" in result.stdout
    data = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert data["bag"]["complete"] is True and len(data["moves"]) == 3


def test_analyze_json_and_default_out_dir(bag, tmp_path, run_verb):
    single = tmp_path / "copy.mcap"
    single.write_bytes((bag / "bag_0.mcap").read_bytes())
    result = run_verb("analyze", single, "--json", "--no-figures")
    assert_clean(result, 0)
    printed = json.loads(result.stdout)
    assert [m["law"] for m in printed["moves"]] == ["zvd", "jerk", "ei"]
    assert (tmp_path / "copy_analysis" / "summary.json").is_file()


def test_truncated_bag_reports_what_it_could_read(bag, tmp_path):
    data = (bag / "bag_0.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * 0.6)])
    result = flexaxis("analyze", cut, "--no-figures")
    assert_clean(result, 1)
    assert "problem: cut.mcap: cut off" in result.stderr and "is damaged" in result.stderr
    summary = json.loads((tmp_path / "cut_analysis" / "summary.json").read_text())
    assert summary["bag"]["complete"] is False and summary["bag"]["problems"]
    assert 1 <= len(summary["moves"]) <= 3


def test_corrupt_chunk_in_a_finished_bag(bag, tmp_path, run_verb):
    data = bytearray((bag / "bag_0.mcap").read_bytes())
    middle = len(data) // 2
    data[middle : middle + 64] = os.urandom(64)
    broken = tmp_path / "broken.mcap"
    broken.write_bytes(bytes(data))
    result = run_verb("analyze", broken, "--no-figures")
    assert_clean(result, 1)
    assert "problem:" in result.stderr


def test_random_bytes_after_a_valid_header(bag, tmp_path, run_verb):
    head = (bag / "bag_0.mcap").read_bytes()[:200]
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(head[:8 + 9 + int.from_bytes(head[9:17], "little")] + os.urandom(5000))
    result = run_verb("analyze", junk, "--no-figures")
    assert_clean(result, 1)
    summary = json.loads((tmp_path / "junk_analysis" / "summary.json").read_text())
    assert summary["moves"] == [] and summary["bag"]["problems"]


@pytest.mark.parametrize("kind", ["random", "text", "empty_file", "empty_dir", "missing"])
def test_unreadable_inputs_give_one_line(kind, tmp_path, run_verb):
    target = tmp_path / "input.mcap"
    if kind == "random":
        target.write_bytes(os.urandom(4096))
    elif kind == "text":
        target = tmp_path / "notes.txt"
        target.write_text("these are not the bags you are looking for\n")
    elif kind == "empty_file":
        target.write_bytes(b"")
    elif kind == "empty_dir":
        target = tmp_path / "dir"
        target.mkdir()
    assert_clean(run_verb("analyze", target), 2)


def test_an_unrelated_ros2_bag(tmp_path):
    from std_msgs.msg import String

    from flexaxis_msgs_py.message_cdr import serialize

    with BagWriter(tmp_path / "chatter") as writer:
        writer.add_topic("/chatter", "std_msgs/msg/String")
        for i in range(10):
            writer.write("/chatter", serialize(String(data=f"hello {i}")), 1_000_000 * (i + 1))
    result = flexaxis("analyze", tmp_path / "chatter")
    assert_clean(result, 2)
    assert "not a flexaxis recording" in result.stderr and "/chatter" in result.stderr


def test_analyze_refuses_bad_options(bag, tmp_path, run_verb):
    assert_clean(run_verb("analyze", bag, "--settle-s", "-1", "--out", tmp_path / "o"), 2)
    blocker = tmp_path / "file"
    blocker.write_text("x")
    result = run_verb("analyze", bag, "--out", blocker / "sub", "--no-figures")
    assert_clean(result, 2)
    assert "cannot write the outputs" in result.stderr


@pytest.mark.parametrize(
    "args, text",
    [
        (("--rate", "-1"), "rate must be finite and >= 0"),
        (("--rate", "nan"), "rate must be finite and >= 0"),
        (("--topics", "/nope"), "'/nope' is not a recorded topic"),
        (("--wait-s", "-2"), "--wait-s must be in"),
    ],
)
def test_replay_refuses_bad_input_before_touching_the_graph(bag, args, text, run_verb):
    result = run_verb("replay", bag, *args)
    assert_clean(result, 2)
    assert text in result.stderr


def test_replay_of_unreadable_inputs(tmp_path, run_verb):
    assert_clean(run_verb("replay", tmp_path / "missing"), 2)
    text = tmp_path / "t.txt"
    text.write_text("no")
    assert_clean(run_verb("replay", text), 2)


def test_random_bytes_and_a_bad_rate_in_a_subprocess(bag, tmp_path):
    noise = tmp_path / "noise.mcap"
    noise.write_bytes(os.urandom(4096))
    assert_clean(flexaxis("analyze", noise), 2)
    result = flexaxis("replay", bag, "--rate", "-1")
    assert_clean(result, 2)
    assert "rate must be finite and >= 0" in result.stderr
