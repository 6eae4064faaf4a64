"""runtime/allocator: once after each move, at rest only; glibc's malloc_trim returns memory to the system."""

from __future__ import annotations

import ctypes
import ctypes.util
import platform

from pathlib import Path

import pytest

from flexaxis_msgs_py.runtime.allocator import Trimmer, malloc_trim


def test_trims_once_after_each_move_and_never_in_motion() -> None:
    calls: list[int] = []
    trimmer = Trimmer(lambda: calls.append(1) or True)
    assert not trimmer.idle(False, 1)  # moving (or a plan running): never
    assert trimmer.idle(True, 1)  # the first heartbeat at rest after move 1
    assert not trimmer.idle(True, 1) and not trimmer.idle(True, 1)  # once per move
    assert not trimmer.idle(False, 2)
    assert trimmer.idle(True, 2)
    assert not trimmer.idle(True, 2)
    assert trimmer.idle(True, 4)  # moves 3 and 4 back to back (a preemption): one trim at rest after them
    assert len(calls) == trimmer.trims == 3


def rss_anon_mb() -> float:
    line = next(x for x in Path("/proc/self/status").read_text().splitlines() if x.startswith("RssAnon:"))
    return int(line.split()[1]) / 1024.0


@pytest.mark.skipif(platform.system() != "Linux" or not platform.libc_ver()[0] == "glibc", reason="glibc only")
def test_malloc_trim_returns_freed_memory_to_the_system() -> None:
    libc = ctypes.CDLL(ctypes.util.find_library("c"))
    libc.malloc.restype = ctypes.c_void_p
    libc.malloc.argtypes = [ctypes.c_size_t]
    libc.free.argtypes = [ctypes.c_void_p]
    libc.mallopt(-1, 64 << 20)  # M_TRIM_THRESHOLD: free() alone keeps up to 64 MB (no trim of its own)
    libc.mallopt(-3, 64 << 20)  # M_MMAP_THRESHOLD: these blocks come from the heap, not from mmap
    try:
        blocks = [libc.malloc(64 << 10) for _ in range(160)]  # 10 MB in 64 kB blocks, each written
        for b in blocks:
            ctypes.memset(b, 1, 64 << 10)
        held = rss_anon_mb()
        for b in blocks:
            libc.free(b)
        assert rss_anon_mb() > held - 2.0  # freed but kept: the thresholds stop free() from trimming
        assert malloc_trim() is True
        assert rss_anon_mb() < held - 8.0  # most of the 10 MB went back
    finally:
        libc.mallopt(-1, 128 << 10)
        libc.mallopt(-3, 128 << 10)
