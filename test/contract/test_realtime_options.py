"""Real-time options: applied when the system allows them, one warning each when it refuses, the
collector kept out of the ticks. What the kernel did is read back from the kernel (/proc, sched_*),
in a child process, so this test process keeps its own scheduling."""

from __future__ import annotations

import gc
import json
import os
import subprocess
import sys
import textwrap
import weakref

import pytest

from flexaxis_msgs_py.runtime.parameters import ParameterSet
from flexaxis_msgs_py.runtime.realtime import (
    REALTIME_PARAMS,
    GcControl,
    RealtimeOptions,
    parse_cpu_list,
)

CPUS = sorted(os.sched_getaffinity(0))

CHILD = textwrap.dedent("""
    import json, os, resource, sys, threading, time
    from flexaxis_msgs_py.runtime.realtime import RealtimeOptions, apply_realtime
    options = RealtimeOptions(**json.loads(sys.argv[1]))
    if sys.argv[2] == "unprivileged":
        resource.setrlimit(resource.RLIMIT_RTPRIO, (0, 0))
        resource.setrlimit(resource.RLIMIT_MEMLOCK, (0, 0))
        os.setgid(65534); os.setuid(65534)
    stop = threading.Event()
    worker = threading.Thread(target=stop.wait)  # a thread that exists before the options are applied
    worker.start()
    report = apply_realtime(options)
    tids = sorted(int(t) for t in os.listdir("/proc/self/task"))
    status = open("/proc/self/status").read()
    locked_kb = int(next(l.split()[1] for l in status.splitlines() if l.startswith("VmLck:")))
    out = {"applied": report.applied, "warnings": report.warnings,
           "policies": [os.sched_getscheduler(t) for t in tids],
           "priorities": [os.sched_getparam(t).sched_priority for t in tids],
           "affinities": [sorted(os.sched_getaffinity(t)) for t in tids], "locked_kb": locked_kb}
    stop.set(); worker.join()
    print(json.dumps(out))
""")


def run_child(options: dict, mode: str = "privileged") -> dict:
    result = subprocess.run([sys.executable, "-c", CHILD, json.dumps(options), mode], capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def can_use_fifo() -> bool:
    return subprocess.run(["chrt", "-f", "1", "true"], capture_output=True).returncode == 0


@pytest.mark.skipif(not can_use_fifo(), reason="this machine refuses SCHED_FIFO to this user")
def test_options_applied_to_every_thread_when_allowed():
    out = run_child({"scheduling_policy": "fifo", "priority": 20, "cpu_affinity": str(CPUS[-1]),
                     "lock_memory": True})
    assert out["warnings"] == []
    assert len(out["policies"]) >= 2
    assert set(out["policies"]) == {os.SCHED_FIFO} and set(out["priorities"]) == {20}
    assert all(a == [CPUS[-1]] for a in out["affinities"])
    assert out["locked_kb"] > 1000  # the interpreter, numpy-free, is several MB


def test_round_robin_policy():
    if not can_use_fifo():
        pytest.skip("this machine refuses real-time policies to this user")
    out = run_child({"scheduling_policy": "rr", "priority": 5})
    assert set(out["policies"]) == {os.SCHED_RR} and set(out["priorities"]) == {5}


@pytest.mark.skipif(os.geteuid() != 0, reason="dropping privileges to refuse the options needs root")
def test_refusal_gives_one_warning_each_and_leaves_the_process_as_it_was():
    out = run_child({"scheduling_policy": "fifo", "priority": 50, "lock_memory": True}, "unprivileged")
    assert len(out["warnings"]) == 2, out["warnings"]
    sched, memory = out["warnings"]
    assert "realtime.scheduling_policy 'fifo' priority 50 refused" in sched and "EPERM" in sched
    assert "CAP_SYS_NICE" in sched and "the node goes on" in sched
    assert "realtime.lock_memory refused" in memory and "CAP_IPC_LOCK" in memory
    assert set(out["policies"]) == {os.SCHED_OTHER} and out["locked_kb"] == 0
    assert out["applied"] == []


def test_defaults_change_nothing():
    out = run_child({})
    assert out == {**out, "applied": [], "warnings": [], "locked_kb": 0}
    assert set(out["policies"]) == {os.SCHED_OTHER}


@pytest.mark.parametrize("text, cpus", [("", set(CPUS)), (str(CPUS[0]), {CPUS[0]}),
                                        (f"{CPUS[0]}-{CPUS[-1]}", set(CPUS)), (f" {CPUS[-1]} ,{CPUS[0]}", set(CPUS))])
def test_cpu_lists(text, cpus):
    assert parse_cpu_list(text) == cpus


@pytest.mark.parametrize("text", ["a", "1-", "3-1", "-1", "0,,1", "0-99999"])
def test_malformed_cpu_lists(text):
    with pytest.raises(ValueError, match="realtime.cpu_affinity must be a CPU list like '0,2-3'"):
        parse_cpu_list(text)


def test_cpu_outside_the_cpuset():
    with pytest.raises(ValueError, match=r"realtime.cpu_affinity must name CPUs in \[0, 1\], got \[7\]"):
        parse_cpu_list("7", available={0, 1})


@pytest.mark.parametrize("options, text", [
    ({"scheduling_policy": "deadline"}, "realtime.scheduling_policy must be one of"),
    ({"scheduling_policy": "fifo"}, r"realtime.priority must be in \[1, 99\] with scheduling_policy 'fifo', got 0"),
    ({"scheduling_policy": "rr", "priority": 100}, r"realtime.priority must be in \[1, 99\]"),
    ({"priority": 10}, "realtime.priority must be 0 with scheduling_policy 'other', got 10"),
    ({"gc": "off"}, "realtime.gc must be one of"),
])
def test_bad_options(options, text):
    with pytest.raises(ValueError, match=text):
        RealtimeOptions(**options)


def test_parameter_table_checks_as_the_options_do():
    """The node's parameter set refuses what RealtimeOptions refuses, with the same reason."""
    params = ParameterSet(REALTIME_PARAMS, check=lambda config: RealtimeOptions.from_config(config))
    defaults = {p.name: p.default for p in REALTIME_PARAMS}
    assert params.reason({}, defaults) is None
    assert "must be one of ['other', 'fifo', 'rr']" in params.reason({"realtime.scheduling_policy": "x"}, defaults)
    bad = {**defaults, "realtime.scheduling_policy": "fifo"}
    assert "realtime.priority must be in [1, 99]" in params.reason({"realtime.scheduling_policy": "fifo"}, bad)
    assert "must be in [0, 99], got 120" in params.reason({"realtime.priority": 120}, defaults)
    assert all(p.read_only for p in REALTIME_PARAMS)


def test_manual_collector_collects_between_moves_and_on_budget():
    control = GcControl("manual", young_budget=1000)
    was_enabled = gc.isenabled()
    try:
        control.started()
        assert not gc.isenabled() and gc.get_freeze_count() > 0

        class Node:
            pass

        cycle = Node()
        cycle.me = cycle
        alive = weakref.ref(cycle)
        del cycle
        for _ in range(3):
            gc.get_count()  # automatic collection is off: the cycle survives ticks with little allocation
            control.after_tick()
        assert alive() is not None
        control.between_moves()
        assert alive() is None and control.collections == 1
        garbage = [[] for _ in range(5000)]  # over the young budget
        control.after_tick()
        assert control.collections == 2 and gc.get_count()[0] < 1000
        del garbage
    finally:
        control.stop()
        if was_enabled:
            gc.enable()
    assert gc.isenabled() and gc.get_freeze_count() == 0


def test_default_collector_is_left_alone():
    control = GcControl("default")
    control.started()
    control.between_moves()
    control.after_tick()
    assert gc.isenabled() and gc.get_freeze_count() == 0 and control.collections == 0
