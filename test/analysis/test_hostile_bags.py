"""`analyze` and `replay` on a probe set of hostile recordings: seconds, bounded memory, one clear message.

Every probe runs the real command in a subprocess whose peak resident memory is read from
the kernel (``os.wait4``); the bound (300 MB) is far below what the bombs would cost a reader
that trusted their declared sizes (0.5 to 1 GB each), so a reader that allocates first and
checks later fails here.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import hostile_bags as hostile
import pytest
import yaml
from analysis_bags import Move, write_recording

from flexaxis_sim.bag import open_bag
from flexaxis_sim.bag.bounded_yaml import YamlLimitError, load_bounded_yaml
from flexaxis_sim.bag.reader import ReadLimits

PEAK_RSS_BYTES = 300 * 1024 * 1024
CPU_S = 30.0
"""CPU seconds a verb may spend on a hostile file (a sound 2-move recording takes about 2 s, mostly imports)."""
MOVES = [Move("zvd", 0.9), Move("jerk", 0.1)]


def run_measured(*args: str, timeout: float = 120.0) -> tuple[subprocess.CompletedProcess, int, float]:
    """The command in a subprocess: its result, its own peak RSS in bytes and CPU time in seconds (os.wait4:
    what the file made it do, which a busy machine does not inflate as it does the wall time)."""
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        start = time.monotonic()
        proc = subprocess.Popen([sys.executable, "-m", "flexaxis_planner.cli", *args], stdout=out, stderr=err,
                                env=env)
        while True:
            pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                break
            if time.monotonic() - start > timeout:
                proc.kill()
                os.wait4(proc.pid, 0)
                pytest.fail(f"{args[0]} {args[1]} did not finish within {timeout:g} s")
            time.sleep(0.02)
        proc.returncode = os.waitstatus_to_exitcode(status)  # reaped here, not by Popen
        cpu = usage.ru_utime + usage.ru_stime
        out.seek(0)
        err.seek(0)
        result = subprocess.CompletedProcess(args, proc.returncode, out.read(), err.read())
    return result, usage.ru_maxrss * 1024, cpu


@pytest.fixture(scope="module")
def good(tmp_path_factory) -> Path:
    return write_recording(tmp_path_factory.mktemp("hostile") / "good", MOVES,
                           writer_options={"chunk_size": 20_000}).path


@pytest.fixture(scope="module")
def probes(good, tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("probes")
    gib = 1024 * 1024 * 1024
    return {
        "truncated": hostile.truncated(good, root / "truncated"),
        "random after magic": hostile.random_after_magic(root / "random.mcap"),
        "random after header": hostile.random_after_header(root / "random_header.mcap"),
        "record of 2^63 bytes": hostile.huge_record(good, root / "huge"),
        "zstd bomb declaring 100 bytes": hostile.zstd_bomb_bag(good, root / "zstd100", declared=100,
                                                               content_size=False),
        "zstd bomb declaring its size": hostile.zstd_bomb_bag(good, root / "zstdfull", declared=gib,
                                                              content_size=True),
        "zstd bomb whose frame declares its size": hostile.zstd_bomb_bag(good, root / "zstdframe", declared=100,
                                                                         content_size=True),
        "lz4 bomb declaring 100 bytes": hostile.lz4_bomb_bag(good, root / "lz4", declared=100),
        "alias bomb in metadata.yaml": hostile.alias_bomb_metadata(good, root / "alias"),
        "alias bombs inside the file": hostile.alias_bomb_in_file(good, root / "alias_file"),
        "python tag in metadata.yaml": hostile.python_tag_metadata(good, root / "python"),
        "path traversal in metadata.yaml": hostile.path_traversal(good, root / "traversal"),
        "symlink to /etc/passwd": hostile.symlink_to_passwd(root / "passwd.mcap"),
    }


# Bad metadata records and QoS texts inside an otherwise sound file are skipped: the recording itself reads.
READABLE = {"alias bombs inside the file"}


def assert_short_and_clean(result: subprocess.CompletedProcess, codes: tuple[int, ...]) -> None:
    text = result.stdout + result.stderr
    assert "Traceback" not in text, result.stderr
    assert result.returncode in codes, (result.returncode, result.stdout, result.stderr)
    assert "root:x:0" not in text and "lol, lol" not in text
    assert len(result.stderr) < 8000, result.stderr[-2000:]


@pytest.mark.parametrize("verb", ["analyze", "replay"])
@pytest.mark.parametrize("name", [
    "truncated", "random after magic", "random after header", "record of 2^63 bytes",
    "zstd bomb declaring 100 bytes", "zstd bomb declaring its size", "zstd bomb whose frame declares its size",
    "lz4 bomb declaring 100 bytes", "alias bomb in metadata.yaml", "alias bombs inside the file",
    "python tag in metadata.yaml", "path traversal in metadata.yaml", "symlink to /etc/passwd",
])
def test_hostile_recording(name, verb, probes, tmp_path):
    extra = (["--out", str(tmp_path / "out"), "--no-figures"] if verb == "analyze"
             else ["--fast", "--wait-s", "0", "--delay-s", "0", "--report-timeout-s", "0"])
    result, peak, cpu = run_measured(verb, str(probes[name]), *extra)
    assert_short_and_clean(result, (0,) if name in READABLE else (1, 2))
    assert cpu < CPU_S, f"{name}: {cpu:.1f} CPU s"
    assert peak < PEAK_RSS_BYTES, f"{name}: peak RSS {peak / 2**20:.0f} MiB"
    assert not (probes[name].parent / f"{probes[name].name}-ran").exists()


def test_damaged_recordings_still_give_what_could_be_read(probes, tmp_path):
    """The bombs and the huge record sit before the real chunks: those are read, the damage listed."""
    for name in ("record of 2^63 bytes", "zstd bomb declaring 100 bytes", "lz4 bomb declaring 100 bytes",
                 "zstd bomb whose frame declares its size", "path traversal in metadata.yaml",
                 "alias bomb in metadata.yaml", "truncated"):
        result, _, _ = run_measured("analyze", str(probes[name]), "--out", str(tmp_path / name), "--no-figures")
        assert result.returncode == 1, (name, result.stdout, result.stderr)
        assert "damaged" in result.stderr or "problem" in result.stderr, (name, result.stderr)
        assert (tmp_path / name / "summary.json").exists(), name


def test_reader_bounds_are_checked_before_allocating(probes, good):
    bag = open_bag(probes["zstd bomb declaring its size"])
    count = sum(1 for _ in bag)
    assert count == sum(1 for _ in open_bag(good))
    assert any("over the limit" in p for p in bag.problems), bag.problems
    bag = open_bag(probes["zstd bomb whose frame declares its size"])
    assert sum(1 for _ in bag) == count
    assert any("chunk" in p and "skipped" in p for p in bag.problems), bag.problems
    tight = open_bag(good, ReadLimits(max_record_bytes=1000))
    assert sum(1 for _ in tight) == 0 and any("over the limit of 1000" in p for p in tight.problems)


def test_problem_list_is_bounded(good, tmp_path):
    limits = ReadLimits(max_record_bytes=1000, max_problems=3)
    bag = open_bag(good, limits)
    list(bag)
    assert len(bag.problems) == 4 and bag.problems[-1].startswith("... and ")
    assert bag.problems_not_listed >= 1


def test_read_limits_are_checked():
    with pytest.raises(ValueError, match=r"max_chunk_bytes must be an integer in \[1, 2\*\*40\], got 0"):
        ReadLimits(max_chunk_bytes=0)


def test_bounded_yaml_against_plain_yaml():
    plain = "a: &x {b: [1, 2.5, 'y']}\nc: *x\n"
    assert load_bounded_yaml(plain) == yaml.safe_load(plain)
    with pytest.raises(YamlLimitError, match="more than 64 YAML aliases"):
        load_bounded_yaml(hostile.alias_bomb_text())
    with pytest.raises(YamlLimitError, match="over the limit of 10 bytes"):
        load_bounded_yaml("a: 12345678901", max_bytes=10)
    with pytest.raises(yaml.YAMLError):
        load_bounded_yaml("!!python/object/apply:os.system ['true']")
