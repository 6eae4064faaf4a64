"""Parameter change benchmark: what setting ``law: si`` (then ``insensitivity``) mid-run costs the servo ticks.

A planner and an axis in realtime pacing (the shipped settings); this process receives the setpoints and
records when each arrives. Phases: idle; ``law: si`` set while idle; a move with it; ``insensitivity`` set
during a move. For each phase: the planner's own late ticks (by more than a period) and stalled ticks (by
more than 5 ms) added, from its heartbeats, and the largest gap between two setpoints' arrivals here.

Run: .venv/bin/python bench/bench_parameter_change.py [--json]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from trajectory_msgs.msg import JointTrajectory

from flexaxis_msgs_py import qos, topics
from flexaxis_sim.graph.client import GraphClient
from flexaxis_sim.graph.launcher import Graph, default_params_file


def _beat(client: GraphClient, since: int, timeout_s: float = 10.0):
    client.spin_until(lambda: any(r.values.get("event") == "heartbeat" for r in client.statuses[since:]), timeout_s)
    return next(r for r in client.statuses[since:] if r.values.get("event") == "heartbeat")


def _event(client: GraphClient, event: str, since: int, timeout_s: float = 60.0) -> bool:
    return bool(client.spin_until(lambda: any(r.values.get("event") == event for r in client.statuses[since:]), timeout_s))


def run() -> dict:
    arrivals: list[int] = []
    phases: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as tmp, Graph(params_file=default_params_file(), nodes=("axis", "planner"),
                                                      log_dir=Path(tmp)) as graph:
        client = GraphClient("bench_parameter_change", watch=graph.check_alive)
        try:
            client.node.create_subscription(JointTrajectory, topics.SETPOINT, lambda _msg: arrivals.append(time.monotonic_ns()),
                                            qos.servo_qos("realtime"), raw=True)
            client.wait_for_nodes(("axis", "planner"), timeout_s=60.0, setpoint_consumers=1)

            def phase(name: str, action) -> None:
                beat0, first = _beat(client, len(client.statuses)), len(arrivals)
                action()
                beat1 = _beat(client, len(client.statuses))
                gaps = [b - a for a, b in zip(arrivals[first:-1], arrivals[first + 1:])]
                phases[name] = {key: int(beat1.values[key]) - int(beat0.values[key]) for key in ("late_ticks", "stalled_ticks")}
                phases[name]["largest_arrival_gap_ms"] = round(max(gaps, default=0) / 1e6, 2)

            phase("idle 1 s", lambda: client.spin_until(lambda: False, 1.0))

            def set_si() -> None:
                mark = len(client.statuses)
                assert client.set_parameters("planner", {"law": "si"}, timeout_s=30.0)[0][0]
                _event(client, "parameters_applied", mark)

            phase("law si set while idle", set_si)

            def move(target: float) -> None:
                mark = len(client.statuses)
                client.send_goal(["x"], [target], timeout_s=30.0)
                _event(client, "move_finished", mark)

            phase("a move with it", lambda: move(0.5))

            def set_during_move() -> None:
                mark = len(client.statuses)
                client.send_goal(["x"], [0.1], timeout_s=30.0)
                assert client.set_parameters("planner", {"insensitivity": 0.35}, timeout_s=30.0)[0][0]
                _event(client, "move_finished", mark)
                _event(client, "parameters_applied", mark)

            phase("insensitivity set during a move", set_during_move)
        finally:
            client.close()
    return phases


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    result = run()
    if parser.parse_args().json:
        print(json.dumps(result))
        return
    print(f"{'phase':34s} {'late ticks':>10s} {'stalled':>8s} {'largest gap ms':>15s}")
    for name, row in result.items():
        print(f"{name:34s} {row['late_ticks']:10d} {row['stalled_ticks']:8d} {row['largest_arrival_gap_ms']:15.2f}")


if __name__ == "__main__":
    main()
