"""Real-time options on the running nodes: read back from the kernel (/proc/<pid>/task) when the
system allows them, one warning in the status when it refuses; late ticks and bridged setpoints
in the statuses and the move report."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

from flexaxis_msgs_py.moves import MOVE_FINISHED, OVERRUN_KEYS
from flexaxis_sim.graph.launcher import Graph

pytestmark = pytest.mark.graph
FIFO = {"realtime.scheduling_policy": "fifo", "realtime.priority": 30, "realtime.lock_memory": True,
        "realtime.gc": "manual"}


def can_use_fifo() -> bool:
    return subprocess.run(["chrt", "-f", "1", "true"], capture_output=True).returncode == 0


def scheduling_of(pid: int) -> set[tuple[int, int]]:
    """(policy, priority) of every thread of a process, from the kernel."""
    return {(os.sched_getscheduler(int(tid)), os.sched_getparam(int(tid)).sched_priority)
            for tid in os.listdir(f"/proc/{pid}/task")}


def locked_kb(pid: int) -> int:
    status = open(f"/proc/{pid}/status").read()
    return int(next(line.split()[1] for line in status.splitlines() if line.startswith("VmLck:")))


@pytest.mark.skipif(not can_use_fifo(), reason="this machine refuses SCHED_FIFO to this user")
def test_options_applied_to_every_thread_of_planner_and_axis_the_monitor_below(start_graph):
    graph, client = start_graph({"/**": {"pacing": "realtime"}, "planner": FIFO, "axis": FIFO,
                                 "monitor": {"realtime.scheduling_policy": "fifo", "realtime.priority": 10}})
    for name in ("planner", "axis"):
        pid = graph.processes[name].pid
        assert scheduling_of(pid) == {(os.SCHED_FIFO, 30)}, name
        assert locked_kb(pid) > 10_000, name
    assert scheduling_of(graph.processes["monitor"].pid) == {(os.SCHED_FIFO, 10)}
    assert locked_kb(graph.processes["monitor"].pid) == 0
    beats = [r for r in client.statuses if r.values.get("event") == "heartbeat"]
    assert beats and beats[-1].values["realtime_refused"] == "0"
    assert "scheduling fifo priority 30" in beats[-1].values["realtime_applied"]
    # A move under the options: its late ticks in the planner's move_finished, in the move report,
    # and the axis's bridged setpoints of the move beside them.
    move = client.send_goal(["x"], [0.3])
    reports = client.wait_report(move, timeout_s=20)
    finished = [r for r in client.statuses if r.values.get("event") == MOVE_FINISHED
                and r.values.get("finished_move_id") == str(move.move_id)]
    assert len(finished) == 1
    late = int(finished[0].values["late_ticks"])
    assert late >= 0 and float(finished[0].values["worst_lateness_s"]) >= 0.0
    assert all(r.values[k] == finished[0].values[k] for r in reports for k in OVERRUN_KEYS)
    assert [int(r.values["bridged_setpoints"]) for r in reports] == [0]  # reliable setpoints: nothing to bridge
    client.spin_until(lambda: False, 0.6)
    beat = [r for r in client.statuses if r.values.get("event") == "heartbeat"][-1]
    assert int(beat.values["late_ticks"]) >= late


class RefusedGraph(Graph):
    """The nodes without CAP_SYS_NICE and CAP_IPC_LOCK and with rtprio and memlock limits of 0."""

    def command(self, name: str, params_file: Path) -> list[str]:
        return ["prlimit", "--rtprio=0", "--memlock=0", "setpriv", "--bounding-set", "-sys_nice,-ipc_lock",
                *super().command(name, params_file)]


@pytest.mark.skipif(shutil.which("setpriv") is None or shutil.which("prlimit") is None, reason="needs setpriv and prlimit")
def test_refused_options_give_one_warning_each_and_the_nodes_go_on(start_graph, tmp_path):
    refused = {"realtime.scheduling_policy": "fifo", "realtime.priority": 30, "realtime.lock_memory": True}
    nodes = ("axis", "planner")
    graph, client = start_graph({"/**": {"pacing": "realtime"}, "planner": refused, "axis": refused}, nodes=nodes,
                                graph_class=RefusedGraph)
    for name in nodes:
        assert scheduling_of(graph.processes[name].pid) == {(os.SCHED_OTHER, 0)}, name
        assert locked_kb(graph.processes[name].pid) == 0
    move = client.send_goal(["x"], [0.2])  # the graph goes on streaming
    client.spin_until(lambda: any(r.values.get("event") == MOVE_FINISHED for r in client.statuses), 15)
    started = [r for r in client.statuses if r.values.get("event") == "started"]
    beats = [r for r in client.statuses if r.values.get("event") == "heartbeat"]
    for status in (*started, beats[-1], client.axis_statuses[-1]):
        assert status.values["realtime_refused"] == "2"
        warnings = status.values["realtime_warnings"].split("; it needs")
        assert "realtime.scheduling_policy 'fifo' priority 30 refused" in warnings[0] and "EPERM" in warnings[0]
        assert "rtprio" in warnings[1] and "realtime.lock_memory refused" in warnings[1] and "memlock" in warnings[2]
    assert started and started[0].level == "warn"
    assert int(beats[-1].values["tick"]) > 0 and move.move_id == 1
    for name in nodes:  # each refusal logged once
        log = (tmp_path / "logs" / f"{name}.log").read_text()
        assert log.count("realtime.scheduling_policy 'fifo' priority 30 refused") == 1, log
        assert log.count("realtime.lock_memory refused") == 1, log
