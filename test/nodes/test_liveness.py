"""The verdict on a watched node from its heartbeats, its DDS liveliness and its process (graph/liveness.py)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest

from flexaxis_sim.graph.liveness import Liveness, fastdds_pid16, process_state


def test_nothing_is_judged_before_the_first_heartbeat():
    watch = Liveness("planner")
    watch.liveliness(False, 1.0)
    assert watch.verdict(100.0) is None


def test_a_lapse_with_a_late_heartbeat_is_a_gone_node():
    watch = Liveness("planner", confirm_s=0.4, late_s=1.0)
    watch.heard(10.0)
    watch.liveliness(False, 10.3)
    assert watch.verdict(10.35) is None  # the heartbeat is not late yet: may be a DDS hiccup
    reason = watch.verdict(10.45)
    assert reason is not None and reason.startswith("node planner is gone") and "0.45 s old" in reason


def test_a_starved_node_whose_liveliness_holds_is_late_never_gone():
    watch = Liveness("monitor", confirm_s=0.4, late_s=1.0)
    watch.heard(0.0)
    watch.liveliness(True, 0.0)
    assert watch.late(0.9) is None
    assert watch.verdict(60.0) is None  # before: "is stalled" (an error) after 5 s beside CPU hogs
    assert watch.late(60.0) == "node monitor is late: no heartbeat for 60.0 s, its DDS liveliness holds (a busy machine starves it)"
    watch.heard(61.0)
    assert watch.late(61.1) is None and watch.worst_late_s == 61.0 and watch.late_times == 1


def test_a_lapse_of_a_process_that_lives_is_late_and_of_one_that_exited_gone():
    watch = Liveness("monitor", confirm_s=0.4, late_s=1.0)
    watch.heard(0.0)
    watch.liveliness(False, 0.5)
    for state in ("stopped", "running"):  # SIGSTOP, or DDS threads starved: it comes back
        assert watch.verdict(12.0, state) is None  # before: gone 0.4 s after its last heartbeat
        assert f"lapsed but its process lives ({state})" in watch.late(12.0, state)
    assert watch.verdict(12.0, "exited").endswith("its process has exited")
    assert watch.verdict(12.0, None).startswith("node monitor is gone")  # another host: the lapse is all there is
    assert watch.late_so_far_s(12.0) == 12.0
    watch.liveliness(True, 12.5)
    watch.heard(12.5)
    assert watch.late_so_far_s(13.0) == 12.5 and watch.verdict(13.0, None) is None


def test_the_pid_in_a_fastdds_gid_is_trusted_only_as_the_own_gid_shows_it():
    own = bytes.fromhex("010f78fd") + (4242).to_bytes(2, "little") + bytes(10)
    peer = bytes.fromhex("010f78fd") + (70000 & 0xFFFF).to_bytes(2, "little") + bytes(10)
    assert fastdds_pid16(peer, own, 4242) == 70000 & 0xFFFF
    assert fastdds_pid16(peer, own, 4243) is None  # the own gid does not hold the own pid: another layout
    assert fastdds_pid16(bytes.fromhex("010f1111") + peer[4:], own, 4242) is None  # another host
    assert fastdds_pid16(bytes.fromhex("0110") + peer[2:], own, 4242) is None  # another vendor


def test_process_state_tells_a_stopped_process_from_an_exited_one():
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        pid16 = child.pid & 0xFFFF
        assert process_state(pid16, own_pid=os.getpid()) == "running"
        child.send_signal(signal.SIGSTOP)
        assert _wait_state(pid16, "stopped")
        child.send_signal(signal.SIGCONT)
        child.kill()
        assert _wait_state(pid16, "exited")  # a zombie (not yet reaped) is exited
        child.wait()
        assert process_state(pid16, own_pid=os.getpid()) == "exited"
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()


def _wait_state(pid16: int, state: str, tries: int = 1000) -> bool:
    """The kernel changes a process's state asynchronously to the signal: poll /proc (a condition, not a sleep)."""
    return any(process_state(pid16, own_pid=os.getpid()) == state for _ in range(tries))


def test_a_lapse_that_recovers_clears_and_a_heartbeat_resets_the_silence():
    watch = Liveness("monitor")
    watch.heard(0.0)
    watch.liveliness(False, 0.2)
    watch.liveliness(True, 0.3)
    assert watch.verdict(1.0) is None and watch.lapses == 1
    watch.liveliness(False, 1.1)
    watch.heard(1.2)
    assert watch.verdict(1.5) is None  # heard 0.3 s ago
    assert watch.verdict(1.7) is not None


def test_confirm_must_be_shorter_than_late():
    with pytest.raises(ValueError, match="confirm_s must be in"):
        Liveness("planner", confirm_s=6.0, late_s=5.0)
