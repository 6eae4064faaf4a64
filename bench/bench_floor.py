"""The middleware's floor: a bare rclpy relay of the graph's shape against the flexaxis graph, in the same run.

The relay has the graph's three processes, topics and QoS, and does nothing else: raw CDR in and out, the
header stamp the only field read.

- ``planner`` publishes one setpoint a tick on ``flexaxis/setpoint``; in lockstep the next ones go out when an
  encoder answer comes, at most ``lockstep_window`` (32) unanswered and at most 1024 ticks ahead of the
  monitor's progress, as :class:`flexaxis_planner.ros.pacing.LockstepPacing` sends; in realtime one a
  millisecond from a 1 kHz timer, catching up what a late call missed;
- ``axis`` answers every setpoint with a ``joint_states`` and a ``load_states`` sample of its stamp;
- ``monitor`` takes the three servo topics and publishes its progress every 48 servo messages (16 ticks of
  three streams, as the monitor does).

This process is the extra subscriber on the setpoints (the monitoring QoS of the pacing) and counts them. Each
pacing is measured for ``--seconds`` after a warm-up, first on the relay and then on the graph (planner, axis,
monitor from the shipped parameter file, at rest in realtime, in one long lockstep hold after a move in
lockstep): setpoints a second, each process's CPU share and CPU per tick (µs), and the graph against the floor
as ratios.

Run: .venv/bin/python bench/bench_floor.py [--seconds 10] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_graph import cpu_seconds  # noqa: E402

from flexaxis_planner.ros.pacing import CONSUMER_WINDOW  # noqa: E402
from flexaxis_planner.ros.planner_params import PLANNER_PARAMS  # noqa: E402
from flexaxis_sim.nodes.monitor_node import PROGRESS_EVERY  # noqa: E402

ROLES = ("planner", "axis", "monitor")
PERIOD_NS = 1_000_000
LOCKSTEP_WINDOW = next(p.default for p in PLANNER_PARAMS if p.name == "lockstep_window")
WARM_UP_S = 2.0


def relay(role: str, pacing: str) -> None:
    """One relay process, spun by the EventsExecutor as the nodes are, until SIGTERM."""
    import rclpy
    from rclpy.experimental import EventsExecutor
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory

    from flexaxis_msgs_py import qos, topics
    from flexaxis_msgs_py.cdr import JointStateEncoder, SetpointEncoder, header_stamp_ns

    rclpy.init()
    node = rclpy.create_node(f"floor_{role}")
    servo = qos.servo_qos(pacing)
    answer = JointStateEncoder(("x",))
    if role == "planner":
        setpoint = SetpointEncoder(("x",))
        pub = node.create_publisher(JointTrajectory, topics.SETPOINT, servo)
        state = {"ticks": 0, "acked": -1, "progress": -1}

        def send(n: int) -> None:
            for _ in range(n):
                pub.publish(setpoint.encode(PERIOD_NS * (1000 + state["ticks"]), (0.0,), (0.0,), (0.0,)))
                state["ticks"] += 1

        def tick_of(data: bytes) -> int:
            return header_stamp_ns(data) // PERIOD_NS - 1000

        if pacing == "lockstep":
            def room() -> int:
                return max(0, min(state["acked"] + 1 + LOCKSTEP_WINDOW, state["progress"] + CONSUMER_WINDOW) - state["ticks"])

            def on_answer(data: bytes) -> None:
                state["acked"] = max(state["acked"], tick_of(data))
                state["heard_ns"] = time.monotonic_ns()
                send(room())

            def on_progress(data: bytes) -> None:
                state["progress"] = max(state["progress"], tick_of(data))
                send(room())

            answers = node.create_subscription(JointState, topics.JOINT_STATES, on_answer, servo, raw=True)
            progress = node.create_subscription(JointState, topics.MONITOR_PROGRESS, on_progress, qos.PROGRESS_QOS, raw=True)

            def nudge() -> None:
                """The start once the axis and the monitor have matched both ways; then, as LockstepPacing's stall
                nudge, one tick when no answer came for 50 ms (a setpoint sent before a reader matched)."""
                if state["ticks"] == 0:
                    if pub.get_subscription_count() >= 2 and answers.get_publisher_count() and progress.get_publisher_count():
                        state["progress"], state["heard_ns"] = 0, time.monotonic_ns()
                        send(room())
                elif time.monotonic_ns() - state["heard_ns"] > 50_000_000:
                    state["heard_ns"] = time.monotonic_ns()
                    send(1)

            node.create_timer(0.01, nudge)
        else:
            wall0 = time.monotonic_ns()
            node.create_timer(PERIOD_NS / 1e9, lambda: send(min(100, (time.monotonic_ns() - wall0) // PERIOD_NS + 1 - state["ticks"])))
    elif role == "axis":
        encoder = node.create_publisher(JointState, topics.JOINT_STATES, servo)
        load = node.create_publisher(JointState, topics.LOAD_STATES, servo)

        def on_setpoint(data: bytes) -> None:
            sample = answer.encode(header_stamp_ns(data), (0.0,))
            encoder.publish(sample)
            load.publish(sample)

        node.create_subscription(JointTrajectory, topics.SETPOINT, on_setpoint, servo, raw=True)
    else:
        progress = node.create_publisher(JointState, topics.MONITOR_PROGRESS, qos.PROGRESS_QOS)
        watched = qos.monitoring_qos(pacing)
        seen = {"count": 0, "last": {}}

        def taker(topic: str):
            def on_message(data: bytes) -> None:
                seen["last"][topic] = header_stamp_ns(data)
                seen["count"] += 1
                if seen["count"] % PROGRESS_EVERY == 0:
                    progress.publish(answer.encode(min(seen["last"].values()), ()))
            return on_message

        for topic, kind in ((topics.SETPOINT, JointTrajectory), (topics.JOINT_STATES, JointState), (topics.LOAD_STATES, JointState)):
            node.create_subscription(kind, topic, taker(topic), watched, raw=True)
    stop = {"now": False}
    signal.signal(signal.SIGTERM, lambda *_: stop.update(now=True))
    executor = EventsExecutor()
    executor.add_node(node)
    while not stop["now"]:
        executor.spin_once(timeout_sec=0.05)
    executor.shutdown(timeout_sec=1.0)
    node.destroy_node()
    rclpy.try_shutdown()


class Counter:
    """This process's subscription to the setpoints (the extra subscriber), spun in a thread of its own."""

    def __init__(self, pacing: str) -> None:
        import threading

        import rclpy
        from rclpy.experimental import EventsExecutor
        from trajectory_msgs.msg import JointTrajectory

        from flexaxis_msgs_py import qos, topics

        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("floor_counter", context=self.context)
        self.count = 0
        self.node.create_subscription(JointTrajectory, topics.SETPOINT, self._on, qos.monitoring_qos(pacing), raw=True)
        self.executor = EventsExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.running = True
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _on(self, _data: bytes) -> None:
        self.count += 1

    def _spin(self) -> None:
        while self.running:
            self.executor.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        self.running = False
        self.thread.join()
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        self.context.try_shutdown()


def measure(pids: dict[str, int], counter: Counter, seconds: float, check=lambda: None) -> dict:
    """Setpoints a second at ``counter`` and each process's CPU over ``seconds``, after a warm-up."""
    deadline = time.monotonic() + 60.0
    while counter.count < 100:
        check()
        if time.monotonic() > deadline:
            raise TimeoutError("no setpoints within 60 s")
        time.sleep(0.05)
    time.sleep(WARM_UP_S)
    cpu0 = {name: cpu_seconds(pid) for name, pid in pids.items()}
    n0, t0 = counter.count, time.monotonic()
    time.sleep(seconds)
    wall, ticks = time.monotonic() - t0, counter.count - n0
    check()
    cpu = {name: cpu_seconds(pid) - cpu0[name] for name, pid in pids.items()}
    return {
        "setpoints_per_s": ticks / wall,
        "cpu_share": {name: c / wall for name, c in cpu.items()},
        "cpu_us_per_tick": {name: 1e6 * c / max(ticks, 1) for name, c in cpu.items()},
        "cpu_share_total": sum(cpu.values()) / wall,
    }


def floor(pacing: str, seconds: float) -> dict:
    procs = {role: subprocess.Popen([sys.executable, __file__, "--role", role, "--pacing", pacing]) for role in ROLES}
    counter = Counter(pacing)

    def check() -> None:
        gone = {role: p.returncode for role, p in procs.items() if p.poll() is not None}
        if gone:
            raise RuntimeError(f"relay processes exited: {gone}")

    try:
        return measure({role: p.pid for role, p in procs.items()}, counter, seconds, check)
    finally:
        counter.close()
        for p in procs.values():
            p.send_signal(signal.SIGTERM)
        for p in procs.values():
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def graph(pacing: str, seconds: float, out: Path) -> dict:
    from flexaxis_sim.graph.client import GraphClient
    from flexaxis_sim.graph.launcher import Graph, default_params_file

    ros_args = ["-p", f"pacing:={pacing}", "-p", f"output_dir:={out}", "-p", f"bag_name:={pacing}"]
    if pacing == "lockstep":
        ros_args += ["-p", "lockstep_hold_s:=600.0"]
    with Graph(params_file=default_params_file(), ros_args=ros_args) as nodes, \
            GraphClient("floor_graph_client", watch=nodes.check_alive) as client:
        client.wait_for_nodes(timeout_s=60)
        counter = Counter(pacing)
        try:
            if pacing == "lockstep":
                client.send_goal(["x"], [0.5])
            return measure({name: p.pid for name, p in nodes.processes.items()}, counter, seconds, nodes.check_alive)
        finally:
            counter.close()


def ratios(flexaxis: dict, relay: dict) -> dict:
    return {
        "speed": flexaxis["setpoints_per_s"] / relay["setpoints_per_s"],
        "cpu_share": flexaxis["cpu_share_total"] / relay["cpu_share_total"],
        "cpu_per_tick": (flexaxis["cpu_share_total"] / flexaxis["setpoints_per_s"])
        / (relay["cpu_share_total"] / relay["setpoints_per_s"]),
    }


def print_table(result: dict) -> None:
    for pacing, row in result.items():
        relay, flexaxis, r = row["floor"], row["flexaxis"], row["ratio"]
        print(f"{pacing}: setpoints/s floor {relay['setpoints_per_s']:.0f}, flexaxis {flexaxis['setpoints_per_s']:.0f} "
              f"({flexaxis['setpoints_per_s'] / 1000:.2f} x real time; {r['speed']:.2f} x the floor's speed)")
        print(f"  CPU share floor {relay['cpu_share_total']:.3f}, flexaxis {flexaxis['cpu_share_total']:.3f} "
              f"({r['cpu_share']:.2f} x); CPU per tick {r['cpu_per_tick']:.2f} x the floor's")
        for name in ROLES:
            print(f"  {name:8s} CPU per tick: floor {relay['cpu_us_per_tick'][name]:6.1f} us, "
                  f"flexaxis {flexaxis['cpu_us_per_tick'][name]:6.1f} us")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--role", choices=ROLES)
    parser.add_argument("--pacing", choices=("lockstep", "realtime"), default="lockstep")
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    if args.role:
        relay(args.role, args.pacing)
        return 0
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    result = {}
    with tempfile.TemporaryDirectory(prefix="bench_floor_") as tmp:
        for pacing in ("lockstep", "realtime"):
            relay_row = floor(pacing, args.seconds)
            flexaxis_row = graph(pacing, args.seconds, Path(tmp))
            result[pacing] = {"floor": relay_row, "flexaxis": flexaxis_row, "ratio": ratios(flexaxis_row, relay_row)}
    print_table(result)
    if args.json:
        args.json.write_text(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
