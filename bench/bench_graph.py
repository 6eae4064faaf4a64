"""Graph benchmark: the three nodes over real DDS.

- realtime pacing, ``--seconds`` (default 60) at 1 kHz: lost setpoints, the setpoint
  period as received (p50 / p99 / max), each node's CPU share, and the latency from a
  setpoint to the encoder sample that answers it (both received by this process);
- lockstep pacing: setpoints per second during moves (the ratio to the servo rate is
  the speed-up over real time), and the monitor's MCAP write rate.

Run: .venv/bin/python bench/bench_graph.py [--seconds 60]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from flexaxis_msgs_py import qos, topics
from flexaxis_msgs_py.cdr import header_stamp_ns
from flexaxis_sim.bag.reader import open_bag
from flexaxis_sim.graph.client import GraphClient
from flexaxis_sim.graph.launcher import Graph, default_params_file


def cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def realtime(seconds: float, out: Path) -> dict:
    graph = Graph(params_file=default_params_file(), ros_args=["-p", "pacing:=realtime", "-p", f"output_dir:={out}"])
    with graph, GraphClient("bench_graph") as client:
        client.wait_for_nodes(timeout_s=60)
        setpoints: list[tuple[int, int]] = []
        encoder: list[tuple[int, int]] = []
        client.node.create_subscription(JointTrajectory, topics.SETPOINT, lambda d: setpoints.append((header_stamp_ns(d), time.monotonic_ns())), qos.SETPOINT_QOS, raw=True)
        client.node.create_subscription(JointState, topics.JOINT_STATES, lambda d: encoder.append((header_stamp_ns(d), time.monotonic_ns())), qos.ENCODER_QOS, raw=True)
        client.spin_until(lambda: len(setpoints) > 500, 10)
        cpu0 = {name: cpu_seconds(p.pid) for name, p in graph.processes.items()}
        start, wall0 = len(setpoints), time.monotonic()
        client.spin_until(lambda: False, seconds)
        wall = time.monotonic() - wall0
        cpu = {name: (cpu_seconds(p.pid) - cpu0[name]) / wall for name, p in graph.processes.items()}
        axis_lost = int(client.axis_statuses[-1].values["lost"]) if client.axis_statuses else -1
    stamps = np.array([s for s, _ in setpoints[start:]], dtype=np.int64)
    arrivals = np.array([a for _, a in setpoints[start:]], dtype=np.int64)
    period_ms = np.diff(arrivals) / 1e6
    by_stamp = dict(setpoints)
    latency_ms = np.array([(a - by_stamp[s]) / 1e6 for s, a in encoder if s in by_stamp and s >= stamps[0]])
    return {
        "seconds": wall,
        "setpoints": int(stamps.size),
        "lost_setpoints_axis": axis_lost,
        "stamp_gaps": int(np.count_nonzero(np.diff(stamps) != 1_000_000)),
        "period_ms_p50": float(np.percentile(period_ms, 50)),
        "period_ms_p99": float(np.percentile(period_ms, 99)),
        "period_ms_max": float(period_ms.max()),
        "latency_ms_p50": float(np.percentile(latency_ms, 50)),
        "latency_ms_p99": float(np.percentile(latency_ms, 99)),
        "cpu_share": {k: round(v, 3) for k, v in cpu.items()},
    }


def lockstep(out: Path, laws=("zvd", "jerk", "zv", "ei")) -> dict:
    graph = Graph(params_file=default_params_file(), ros_args=["-p", "pacing:=lockstep", "-p", f"output_dir:={out}", "-p", "bag_name:=lockstep", "-p", "settle_s:=1.0"])
    simulated = wall = 0.0
    with graph, GraphClient("bench_graph") as client:
        client.wait_for_nodes(timeout_s=60)
        for i, law in enumerate(laws):
            client.set_parameters("planner", {"law": law})
            t0 = time.monotonic()
            move = client.send_goal(["x"], [0.9 if i % 2 == 0 else 0.0])
            client.wait_report(move, timeout_s=60)
            wall += time.monotonic() - t0
            simulated += move.duration_s + 1.0
    messages = sum(1 for _ in open_bag(out / "lockstep"))
    rate = simulated * 1000.0 / wall
    return {"setpoints_per_s": rate, "x_real_time": rate / 1000.0, "mcap_messages_per_s": messages / wall, "moves": len(laws)}


def lockstep_loop(seconds: float = 4.0) -> dict:
    """Planner and axis alone in lockstep (no monitor): ticks per second of the bare servo loop."""
    graph = Graph(params_file=default_params_file(), nodes=("axis", "planner"), ros_args=["-p", "pacing:=lockstep", "-p", "lockstep_hold_s:=60.0"])
    with graph, GraphClient("bench_graph") as client:
        client.wait_for_nodes(("axis", "planner"), timeout_s=60)
        client.send_goal(["x"], [0.9])
        client.spin_until(lambda: False, 0.5)

        def tick() -> tuple[float, int]:
            beats = [r for r in client.statuses if r.values.get("event") == "heartbeat"]
            return time.monotonic(), int(beats[-1].values["tick"])

        t0, k0 = tick()
        client.spin_until(lambda: False, seconds)
        t1, k1 = tick()
    rate = (k1 - k0) / (t1 - t0)
    return {"setpoints_per_s": rate, "x_real_time": rate / 1000.0}


def run(seconds: float = 60.0) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        return {"realtime": realtime(seconds, Path(tmp)), "lockstep": lockstep(Path(tmp)), "lockstep_loop": lockstep_loop()}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    result = run(parser.parse_args().seconds)
    rt, ls = result["realtime"], result["lockstep"]
    print(f"realtime {rt['seconds']:.1f} s at 1 kHz: {rt['setpoints']} setpoints, lost at the axis {rt['lost_setpoints_axis']}, stamp gaps {rt['stamp_gaps']}")
    print(f"  setpoint period received: p50 {rt['period_ms_p50']:.3f} ms, p99 {rt['period_ms_p99']:.3f} ms, max {rt['period_ms_max']:.3f} ms")
    print(f"  setpoint -> encoder latency: p50 {rt['latency_ms_p50']:.3f} ms, p99 {rt['latency_ms_p99']:.3f} ms")
    print(f"  CPU share: " + ", ".join(f"{k} {v * 100:.1f} %" for k, v in rt["cpu_share"].items()))
    print(f"lockstep, three nodes (the monitor lossless, keep-all): {ls['setpoints_per_s']:.0f} setpoints/s = {ls['x_real_time']:.2f}x real time; monitor MCAP {ls['mcap_messages_per_s']:.0f} msg/s")
    loop = result["lockstep_loop"]
    print(f"lockstep, planner and axis alone: {loop['setpoints_per_s']:.0f} setpoints/s = {loop['x_real_time']:.2f}x real time")
