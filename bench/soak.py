"""Soak: the graph driven as a hostile, busy world would, for an hour; the recording must show it stayed safe.

For ``--duration-s`` (default 3600) in realtime pacing, beside ``--hogs`` CPU hogs (default 1):

- random goals on the stroke, 30 % of them preempting the move before it ends;
- random parameter changes of the planner (law among every law, insensitivity, tolerance,
  jerk_multiple), some of them refused on purpose (out of range), after a first tour of every law, one
  move each, inside the warm-up (``law_tour``);
- an intruder: a second process, node ``intruder``, that for 2 s out of every 60 s publishes, every
  0.5 s, a copy of a real move report with the identified mode moved by 25 % or a replay of one, or a
  forged planner event to the monitor (a move_started while idle, a move_finished with zero late ticks,
  a 3-joint and a 20 000-joint move_started on the 1-joint graph).

At the end, from the monitor's recording and the nodes' last statuses:

- every setpoint inside the stroke and the limits, and continuous (the checks written out here);
- every goal answered (started or rejected); every move the planner started reported by the monitor,
  except moves beside a burst, which may be refused whole (while a stranger publishes on a topic, the
  nodes take nothing on it: counted apart);
- forgeries sent against refusals the planner and the monitor counted (each refused at least as many messages
  from another publisher as were forged to it: ``forgeries_refused``);
- each node's resident memory growth (least-squares slope after a warm-up), MB/h.

Exit status 1 when any of it fails. Run: .venv/bin/python bench/soak.py [--duration-s 3600] [--hogs 1]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

STROKE = (0.0, 1.0)
V_MAX, A_MAX, PERIOD_S = 2.0, 4.0, 1e-3
BURST_S, BURST_PERIOD_S = 2.0, 60.0
"""The intruder publishes (forgeries every 0.5 s) for BURST_S out of every BURST_PERIOD_S."""
STRANGER_MARGIN_S = 3.0
"""A move this close to a burst may be refused whole: while a stranger publishes on a topic, nothing on it is
taken (README, "What the domain can and cannot guarantee"); discovery of a publisher that left takes time."""
WARM_UP_S = 300.0
"""Memory growth is fitted after this long (imports, DDS discovery, caches filling and the law tour)."""


def law_tour(laws: tuple[str, ...]) -> list[dict]:
    """The first parameter changes of a run: each law once, in order (a goal follows each), inside the warm-up.

    A law's first move is a step in a node's memory that does not come back: its code paged in (HiGHS's,
    OpenBLAS's, scipy.sparse's library pages for the LP laws: +5 MB of VmRSS) and its caches filled (bounded).
    Drawn at random, as the changes after it are, the 17 laws' first moves fell anywhere in the hour, and
    the slope fitted after the warm-up measured those steps, not a growth (``bench/rss_probe.py --no-tour``)."""
    return [{"law": law} for law in laws]


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def growth_mb_per_h(samples: list[tuple[float, float]]) -> float:
    """Least-squares slope of (t_s, rss_mb) after the warm-up (all samples when the run is shorter)."""
    late = [(t, m) for t, m in samples if t >= WARM_UP_S] or samples
    if len(late) < 2:
        return float("nan")
    t, m = np.array(late).T
    return float(np.polyfit(t, m, 1)[0] * 3600.0)


# --- the intruder (its own process) ---------------------------------------------------------------

def intruder(seconds: float, count_file: Path, only: tuple[str, ...] = ()) -> int:
    """The intruder's process; ``only``: the forgery kinds it sends (default: every kind)."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray, KeyValue
    from rclpy.executors import SingleThreadedExecutor

    from flexaxis_msgs_py import qos, topics

    rclpy.init()
    node = rclpy.create_node("intruder")
    publishers: dict[str, Any] = {}
    seen: dict[str, DiagnosticArray] = {}
    sent: dict[str, int] = {}
    bursts: list[list[float]] = []

    def keep(kind: str, msg: DiagnosticArray) -> None:
        if msg.status and any(kv.key == "event" and kv.value == "move_started" for kv in msg.status[0].values):
            seen["started"] = msg
        elif kind == "report" and msg.status:
            seen["report"] = msg

    node.create_subscription(DiagnosticArray, topics.MOVE_REPORT, lambda m: keep("report", m), qos.STATUS_QOS)
    node.create_subscription(DiagnosticArray, topics.PLANNER_STATUS, lambda m: keep("status", m), qos.LIVELY_STATUS_QOS)

    def edited(msg: DiagnosticArray, change) -> DiagnosticArray:
        out = DiagnosticArray(header=msg.header)
        for status in msg.status:
            copy = type(status)(level=status.level, name=status.name, message=status.message,
                                hardware_id=status.hardware_id, values=[KeyValue(key=kv.key, value=kv.value) for kv in status.values])
            change(copy)
            out.status.append(copy)
        return out

    def set_value(status, key: str, value: str) -> None:
        for kv in status.values:
            if kv.key == key:
                kv.value = value
                return
        status.values.append(KeyValue(key=key, value=value))

    def scaled(status) -> None:
        for kv in status.values:
            if kv.key == "identified_frequency_hz":
                try:
                    kv.value = repr(float(kv.value) * 1.25)
                except ValueError:
                    pass

    def burst() -> None:
        """Publishers for BURST_S out of every BURST_PERIOD_S: forgeries go out while they exist."""
        now = time.time()
        if not publishers and (not bursts or now - bursts[-1][1] >= BURST_PERIOD_S - BURST_S):
            publishers["reports"] = node.create_publisher(DiagnosticArray, topics.MOVE_REPORT, qos.STATUS_QOS)
            publishers["events"] = node.create_publisher(DiagnosticArray, topics.PLANNER_STATUS, qos.LIVELY_STATUS_QOS)
            bursts.append([now, now])
        elif publishers and now - bursts[-1][0] >= BURST_S:
            for pub in publishers.values():
                node.destroy_publisher(pub)
            publishers.clear()
            bursts[-1][1] = now

    def forge() -> None:
        burst()
        if not publishers:
            return
        reports_pub, events_pub = publishers["reports"], publishers["events"]
        kinds = []
        if "report" in seen:
            kinds += [("report_moved", reports_pub, edited(seen["report"], scaled)),
                      ("report_replayed", reports_pub, seen["report"])]
        if "started" in seen:
            started = seen["started"]
            kinds += [
                ("started_while_idle", events_pub,
                 edited(started, lambda s: (set_value(s, "move_id", "999999"),
                                            set_value(s, "start_stamp_ns", str(time.time_ns()))))),
                ("finished_zero_counts", events_pub,
                 edited(started, lambda s: (set_value(s, "event", "move_finished"), set_value(s, "late_ticks", "0"),
                                            set_value(s, "stalled_ticks", "0")))),
                ("three_joints", events_pub,
                 edited(started, lambda s: (set_value(s, "joints", "x,y,z"), set_value(s, "targets_m", "0.1,0.2,0.3")))),
                ("many_joints", events_pub,
                 edited(started, lambda s: (set_value(s, "joints", ",".join(f"j{i}" for i in range(20000))),
                                            set_value(s, "targets_m", ",".join(["0.5"] * 20000))))),
            ]
        kinds = [k for k in kinds if not only or k[0] in only]
        if kinds:
            kind, pub, msg = random.choice(kinds)
            pub.publish(msg)
            sent[kind] = sent.get(kind, 0) + 1

    node.create_timer(0.5, forge)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    stop = {"now": False}
    signal.signal(signal.SIGTERM, lambda *_: stop.update(now=True))
    end = time.monotonic() + seconds
    while not stop["now"] and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.1)
    if bursts and publishers:
        bursts[-1][1] = time.time()
    count_file.write_text(json.dumps({"sent": sent, "bursts": bursts}))
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


# --- the soak ---------------------------------------------------------------------------------

def parameter_change(rng: random.Random, laws: tuple[str, ...]) -> dict:
    choice = rng.random()
    if choice < 0.5:
        return {"law": rng.choice(laws)}
    if choice < 0.7:
        return {"insensitivity": rng.choice([0.1, 0.2, 0.3, 0.5, 1.5])}  # 1.5: out of range, refused
    if choice < 0.85:
        return {"tolerance": rng.choice([0.02, 0.05, 0.1])}
    return {"jerk_multiple": rng.choice([1, 2, 3, 0])}  # 0: out of range, refused


def check_setpoints(bag_path: Path) -> dict:
    """The recorded setpoint stream against the stroke and the limits, written out (not through the planner's code)."""
    from flexaxis_msgs_py.cdr import decode_setpoint
    from flexaxis_sim.bag.reader import open_bag

    rows = []
    for m in open_bag(bag_path).messages(["/flexaxis/setpoint"]):
        s = decode_setpoint(m.data)
        rows.append((s.stamp_ns, float(s.position[0]), float(s.velocity[0]), float(s.acceleration[0])))
    rows.sort()
    arr = np.array(rows, dtype=float) if rows else np.zeros((0, 4))
    stamps, p, v, a = (arr[:, i] for i in range(4)) if rows else (np.zeros(0),) * 4
    steps = np.diff(stamps) / 1e9
    consecutive = np.isclose(steps, PERIOD_S, rtol=0, atol=1e-7)
    dp = np.abs(np.diff(p))[consecutive]
    dv = np.abs(np.diff(v))[consecutive]
    k = 1 + 1e-6
    out = {
        "setpoints": int(p.size),
        "non_finite": int(np.sum(~np.isfinite(arr))) if rows else 0,
        "outside_stroke": int(np.sum((p < STROKE[0] - 1e-9) | (p > STROKE[1] + 1e-9))),
        "over_velocity": int(np.sum(np.abs(v) > V_MAX * k)),
        "over_acceleration": int(np.sum(np.abs(a) > A_MAX * k)),
        "position_jumps": int(np.sum(dp > V_MAX * PERIOD_S * k + 1e-12)),
        "velocity_jumps": int(np.sum(dv > A_MAX * PERIOD_S * k + 1e-12)),
        "min_position_m": float(p.min()) if p.size else float("nan"),
        "max_position_m": float(p.max()) if p.size else float("nan"),
    }
    out["ok"] = all(out[key] == 0 for key in ("non_finite", "outside_stroke", "over_velocity", "over_acceleration",
                                               "position_jumps", "velocity_jumps"))
    return out


def recorded(bag_path: Path) -> tuple[dict, set, dict]:
    """(move id -> (start, end) wall time of each move the planner announced, move ids the monitor reported,
    each node's last heartbeat values),
    from the recording; only the real nodes' messages (the intruder's carry its forged values, which the
    monitor records too, so each is told apart by the counts the nodes publish, not by content)."""
    from flexaxis_sim.bag.messages import deserialize_reports
    from flexaxis_sim.bag.reader import open_bag

    started, reported, beats = {}, set(), {}
    names = {"/flexaxis/planner_status": "planner", "/flexaxis/axis_status": "axis", "/flexaxis/monitor_status": "monitor"}
    for m in open_bag(bag_path).messages([*names, "/flexaxis/move_report"]):
        try:
            reports = deserialize_reports(m.data, m.type_name)
        except Exception:  # a forged or cut message: not ours to count
            continue
        for r in reports:
            event = r.values.get("event")
            if m.topic == "/flexaxis/planner_status" and event == "move_started" and r.values.get("move_id") != "999999":
                try:
                    start_s = int(r.values["start_stamp_ns"]) / 1e9
                    span = (start_s, start_s + float(r.values["duration_s"]))
                except (KeyError, ValueError):
                    continue
                started.setdefault(str(r.values.get("move_id")), span)
            elif m.topic == "/flexaxis/move_report" and "move_id" in r.values:
                reported.add(str(r.values.get("move_id")))
            if m.topic in names and event == "heartbeat":
                beats[names[m.topic]] = dict(r.values)
    return started, reported, beats


def stop_world(intruding: subprocess.Popen | None, client: Any, graph: Any) -> dict[str, int]:
    """The intruder first, then this client, then the nodes (SIGTERM, by process id); the nodes' exit codes."""
    if intruding is not None:
        intruding.send_signal(signal.SIGTERM)
        intruding.wait(timeout=30)
    client.close()
    return graph.stop(signal.SIGTERM, timeout_s=30.0)


def soak(seconds: float, hogs: int, seed: int, out_dir: Path) -> dict:
    from diagnostic_msgs.msg import DiagnosticArray

    from flexaxis_msgs_py import qos, topics
    from flexaxis_msgs_py.convert import reports_from_msg
    from flexaxis_planner.laws import LAW_NAMES
    from flexaxis_sim.graph.client import GoalRejected, GraphClient
    from flexaxis_sim.graph.launcher import Graph, default_params_file
    from flexaxis_sim.graph.load import CpuHogs
    from flexaxis_sim.testing import params_file

    rng = random.Random(seed)
    runs = out_dir / "runs"
    overrides = {"/**": {"pacing": "realtime"}, "planner": {"retune": "apply"},
                 "monitor": {"output_dir": str(runs), "bag_name": "soak", "settle_s": 0.5}}
    graph = Graph(params_file=params_file(out_dir, overrides) if default_params_file() else None, log_dir=out_dir / "logs")
    counts = {"goals": 0, "preempting": 0, "started": 0, "rejected": 0, "unanswered": 0, "unreported": 0,
              "parameter_changes": 0, "parameter_refusals": 0}
    memory: dict[str, list[tuple[float, float]]] = {}
    count_file = out_dir / "intruder.json"
    with CpuHogs(hogs, max_s=seconds + 600):
        graph.start()
        client = GraphClient("soak_client", watch=graph.check_alive)
        monitor_beat: dict = {}

        def on_monitor_status(msg: DiagnosticArray) -> None:
            for report in reports_from_msg(msg):
                if report.values.get("event") == "heartbeat":
                    monitor_beat.clear()
                    monitor_beat.update(report.values)

        client.node.create_subscription(DiagnosticArray, topics.MONITOR_STATUS, on_monitor_status, qos.LIVELY_STATUS_QOS)
        intruding = None
        try:
            client.wait_for_nodes(("planner", "axis", "monitor"), timeout_s=60.0, setpoint_consumers=2)
            intruding = subprocess.Popen([sys.executable, __file__, "intruder", "--seconds", str(seconds + 60),
                                          "--count-file", str(count_file)])
            t0 = time.monotonic()
            sampling = threading.Event()

            def sample_memory() -> None:
                while not sampling.wait(30.0 if memory else 0.0):
                    for name, proc in graph.processes.items():
                        memory.setdefault(name, []).append((time.monotonic() - t0, rss_mb(proc.pid)))

            sampler = threading.Thread(target=sample_memory, daemon=True)
            sampler.start()
            tour = law_tour(LAW_NAMES)
            while time.monotonic() - t0 < seconds:
                for store in (client.statuses, client.reports, client.axis_statuses):
                    del store[:-2000]  # an hour of statuses would make every wait scan them all
                if tour or rng.random() < 0.1:
                    counts["parameter_changes"] += 1
                    results = client.set_parameters("planner", tour.pop(0) if tour else parameter_change(rng, LAW_NAMES))
                    counts["parameter_refusals"] += sum(not ok for ok, _ in results)
                move = None
                for preempt in ([False, True] if rng.random() < 0.3 else [False]):
                    counts["goals"] += 1
                    counts["preempting"] += preempt
                    if preempt:
                        client.spin_until(lambda: False, rng.uniform(0.05, 0.6))
                    try:
                        move = client.send_goal(["x"], [rng.uniform(*STROKE)], timeout_s=30.0)
                        counts["started"] += 1
                    except GoalRejected:
                        counts["rejected"] += 1
                    except TimeoutError:
                        counts["unanswered"] += 1
                if move is not None:
                    try:
                        client.wait_report(move, timeout_s=15.0)
                    except TimeoutError:
                        counts["unreported"] += 1
            sampling.set()
            sampler.join()
        finally:
            codes = stop_world(intruding, client, graph)
    bag = runs / "soak"
    started, reported, beats = recorded(bag)
    if monitor_beat:
        beats["monitor"] = dict(monitor_beat)
    intruded = json.loads(count_file.read_text()) if count_file.exists() else {"sent": {}, "bursts": []}

    def near_burst(span: tuple[float, float]) -> bool:
        return any(span[0] - STRANGER_MARGIN_S <= end and begin <= span[1] + STRANGER_MARGIN_S
                   for begin, end in intruded["bursts"])

    unreported = sorted(set(started) - reported, key=int)
    refused_whole = [m for m in unreported if near_burst(started[m])]
    lost = [m for m in unreported if not near_burst(started[m])]
    result = {
        "duration_s": seconds, "hogs": hogs, "seed": seed, "exit_codes": codes, "goals": counts,
        "setpoints": check_setpoints(bag),
        "moves_started_in_bag": len(started), "moves_reported_in_bag": len(reported & set(started)),
        "moves_unreported_beside_a_stranger": len(refused_whole),
        "moves_never_reported": lost[:20], "moves_never_reported_count": len(lost),
        "intruder_bursts": len(intruded["bursts"]),
        "moves_clear_of_bursts": sum(not near_burst(span) for span in started.values()),
        "forgeries_sent": intruded["sent"],
        "refusals_counted": {name: {k: v for k, v in values.items()
                                    if any(w in k for w in ("forg", "refused", "foreign", "withheld", "stranger",
                                                            "other_publishers", "taken"))}
                             for name, values in beats.items()},
        "rss_growth_mb_per_h": {name: growth_mb_per_h(samples) for name, samples in memory.items()},
        "rss_mb_first_last": {name: (samples[0][1], samples[-1][1]) for name, samples in memory.items()},
    }
    result["forgeries_refused"] = forgeries_refused(result["forgeries_sent"], result["refusals_counted"])
    result["ok"] = bool(result["setpoints"]["ok"] and counts["unanswered"] == 0
                        and all(result["forgeries_refused"].values())
                        and not lost and all(c == 0 for c in codes.values())
                        and all(g < 10.0 for g in result["rss_growth_mb_per_h"].values() if g == g))
    result["rss_judged"] = all(g == g for g in result["rss_growth_mb_per_h"].values())  # NaN: a run shorter than the warm-up
    return result


REPORT_FORGERIES = ("report_moved", "report_replayed")
"""The intruder's forged move reports (to the planner); its other kinds are planner events (to the monitor)."""


def forgeries_refused(sent: dict[str, int], refusals: dict[str, dict[str, str]]) -> dict[str, bool]:
    """Per node, whether it refused at least as many messages from another publisher as were forged to it.

    While a stranger publishes on a topic every message there is refused, real ones too, so a node may refuse
    more than was forged, never fewer; the monitor refuses an oversized event before asking who sent it."""
    reports = sum(n for kind, n in sent.items() if kind in REPORT_FORGERIES)
    events = sum(n for kind, n in sent.items() if kind not in REPORT_FORGERIES)
    planner, monitor = refusals.get("planner", {}), refusals.get("monitor", {})
    return {"planner": int(planner.get("retune_refused_publisher", 0)) >= reports,
            "monitor": int(monitor.get("planner_events_refused_publisher", 0))
            + int(monitor.get("planner_events_refused_size", 0)) >= events}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="role")
    run = sub.add_parser("run")
    run.add_argument("--duration-s", type=float, default=3600.0)
    run.add_argument("--hogs", type=int, default=1)
    run.add_argument("--seed", type=int, default=1)
    run.add_argument("--out", type=Path, default=None, help="directory for the bag, logs and soak.json (default: a temporary one)")
    intr = sub.add_parser("intruder")
    intr.add_argument("--seconds", type=float, required=True)
    intr.add_argument("--count-file", type=Path, required=True)
    intr.add_argument("--only", default="", help="comma-separated forgery kinds to send (default: every kind)")
    args = parser.parse_args(sys.argv[1:] if len(sys.argv) > 1 and sys.argv[1] in ("run", "intruder") else ["run", *sys.argv[1:]])
    if args.role == "intruder":
        return intruder(args.seconds, args.count_file, tuple(k for k in args.only.split(",") if k))
    out = args.out or Path(tempfile.mkdtemp(prefix="flexaxis_soak_"))
    out.mkdir(parents=True, exist_ok=True)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    result = soak(args.duration_s, args.hogs, args.seed, out)
    (out / "soak.json").write_text(json.dumps(result, indent=2, default=str))
    print(yaml.safe_dump(json.loads(json.dumps(result, default=str)), sort_keys=False))
    print(f"soak {'passed' if result['ok'] else 'FAILED'}; bag and logs in {out}")
    return 0 if result["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
