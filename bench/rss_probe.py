"""RSS probe: a reduced soak, minutes long, that samples each node's resident memory and fits its growth.

The soak (``bench/soak.py``) needs an hour to judge memory; this probe runs a chosen part of its world
for ``--duration-s`` (default 420 s) and prints, per node, the least-squares slope of VmRSS and of
RssAnon (``/proc/PID/smaps_rollup``) after ``--warm-up-s`` (default 120 s), in MB/h. Every part can be
switched off to bisect: the goals (``--no-goals``: the graph idles), the intruder (``--no-intruder``),
the CPU hog (``--hogs 0``), the pacing, the nodes started (``--nodes axis,planner``), node parameters
(``--param monitor:name:=value``), the laws the parameter changes pick from (``--laws jerk,zv``), the
first tour of them, one move each inside the warm-up as in the soak (``soak.law_tour``; ``--no-tour``:
none) and the nodes' environment (``--env MALLOC_ARENA_MAX=2``).

Run: nice -n 5 .venv/bin/python bench/rss_probe.py [--duration-s 420] [--hogs 1] [--no-intruder] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
from soak import STROKE, law_tour, parameter_change, stop_world  # noqa: E402


def memory_mb(pid: int) -> tuple[float, float]:
    """(VmRSS, RssAnon) of a process, MB (NaN once it is gone)."""
    rss = anon = float("nan")
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                rss = int(line.split()[1]) / 1024.0
            elif line.startswith("RssAnon:"):
                anon = int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return rss, anon


def slope_mb_per_h(samples: list[tuple[float, float]], warm_up_s: float) -> float:
    """Least-squares slope of (t_s, mb) after the warm-up, MB/h (NaN with fewer than 3 samples)."""
    late = [(t, m) for t, m in samples if t >= warm_up_s and m == m]
    if len(late) < 3:
        return float("nan")
    t, m = np.array(late).T
    return float(np.polyfit(t, m, 1)[0] * 3600.0)


def probe(args: argparse.Namespace, out_dir: Path) -> dict:
    from flexaxis_planner.laws import LAW_NAMES
    from flexaxis_sim.graph.client import GoalRejected, GraphClient
    from flexaxis_sim.graph.launcher import Graph, default_params_file
    from flexaxis_sim.graph.load import CpuHogs
    from flexaxis_sim.testing import params_file

    rng = random.Random(args.seed)
    laws = tuple(args.laws.split(",")) if args.laws else LAW_NAMES
    unknown = sorted(set(laws) - set(LAW_NAMES))
    if unknown:
        raise SystemExit(f"--laws: unknown law(s) {', '.join(unknown)}; the laws are {', '.join(LAW_NAMES)}")
    nodes = tuple(args.nodes.split(","))
    overrides: dict = {"/**": {"pacing": args.pacing}, "planner": {"retune": "apply"},
                       "monitor": {"output_dir": str(out_dir / "runs"), "bag_name": "probe", "settle_s": 0.5}}
    for item in args.param:
        node, assignment = item.split(":", 1)
        name, value = assignment.split(":=", 1)
        overrides.setdefault(node, {})[name] = yaml.safe_load(value)  # a YAML value, as `ros2 run ... -p` reads it
    env = dict(os.environ)
    for item in args.env:
        key, value = item.split("=", 1)
        env[key] = value
    graph = Graph(params_file=params_file(out_dir, overrides) if default_params_file() else None,
                  log_dir=out_dir / "logs", nodes=nodes, env=env)
    samples: dict[str, dict[str, list[tuple[float, float]]]] = {}
    hogs = CpuHogs(args.hogs, max_s=args.duration_s + 600) if args.hogs > 0 else None
    if hogs is not None:
        hogs.start()
    intruding = None
    try:
        graph.start()
        client = GraphClient("probe_client", watch=graph.check_alive)
        try:
            client.wait_for_nodes(nodes, timeout_s=60.0, setpoint_consumers=sum(n in nodes for n in ("axis", "monitor")))
            if args.intruder:
                intruding = subprocess.Popen([sys.executable, str(Path(__file__).parent / "soak.py"), "intruder",
                                              "--seconds", str(args.duration_s + 60), "--count-file",
                                              str(out_dir / "intruder.json"), "--only", args.intruder_only])
            t0 = time.monotonic()
            done = threading.Event()

            def sample() -> None:
                while True:
                    for name, proc in graph.processes.items():
                        rss, anon = memory_mb(proc.pid)
                        now = time.monotonic() - t0
                        samples.setdefault(name, {"rss": [], "anon": []})
                        samples[name]["rss"].append((now, rss))
                        samples[name]["anon"].append((now, anon))
                    if done.wait(args.sample_s):
                        return

            sampler = threading.Thread(target=sample, daemon=True)
            sampler.start()
            tour = law_tour(laws) if args.tour and args.parameter_changes else []
            while time.monotonic() - t0 < args.duration_s:
                for store in (client.statuses, client.reports, client.axis_statuses):
                    del store[:-2000]
                if not args.goals or "planner" not in nodes:
                    client.spin_until(lambda: False, 1.0)
                    continue
                if tour or (args.parameter_changes and rng.random() < 0.1):
                    client.set_parameters("planner", tour.pop(0) if tour else parameter_change(rng, laws))
                move = None
                for preempt in ([False, True] if rng.random() < 0.3 else [False]):
                    if preempt:
                        client.spin_until(lambda: False, rng.uniform(0.05, 0.6))
                    try:
                        move = client.send_goal(["x"], [rng.uniform(*STROKE)], timeout_s=30.0)
                    except (GoalRejected, TimeoutError):
                        pass
                if move is not None:
                    if "monitor" in nodes:
                        try:
                            client.wait_report(move, timeout_s=15.0)
                        except TimeoutError:
                            pass
                    else:
                        client.spin_until(lambda: False, 2.0)
            done.set()
            sampler.join()
        finally:
            codes = stop_world(intruding, client, graph)
    finally:
        if hogs is not None:
            hogs.stop()
    result = {"settings": {k: v for k, v in vars(args).items() if k != "json"}, "exit_codes": codes, "slopes_mb_per_h": {},
              "first_last_mb": {}}
    for name, series in samples.items():
        result["slopes_mb_per_h"][name] = {kind: round(slope_mb_per_h(s, args.warm_up_s), 1) for kind, s in series.items()}
        result["first_last_mb"][name] = {kind: (round(s[0][1], 1), round(s[-1][1], 1)) for kind, s in series.items()}
    result["samples"] = samples
    return result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration-s", type=float, default=420.0)
    parser.add_argument("--warm-up-s", type=float, default=120.0)
    parser.add_argument("--sample-s", type=float, default=10.0)
    parser.add_argument("--hogs", type=int, default=1)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--pacing", choices=("realtime", "lockstep"), default="realtime")
    parser.add_argument("--nodes", default="planner,axis,monitor")
    parser.add_argument("--no-intruder", dest="intruder", action="store_false")
    parser.add_argument("--intruder-only", default="", help="the intruder's forgery kinds, comma-separated (soak.py)")
    parser.add_argument("--no-goals", dest="goals", action="store_false")
    parser.add_argument("--laws", default="", help="the laws the parameter changes pick from, comma-separated "
                        "(default: every law); with --param planner:law:=NAME, the law the graph starts with")
    parser.add_argument("--no-tour", dest="tour", action="store_false",
                        help="no first tour of the laws (soak.law_tour): their first moves fall after the warm-up")
    parser.add_argument("--no-parameter-changes", dest="parameter_changes", action="store_false")
    parser.add_argument("--param", action="append", default=[], help="NODE:NAME:=VALUE, a node parameter")
    parser.add_argument("--env", action="append", default=[], help="KEY=VALUE in every node's environment")
    parser.add_argument("--json", type=Path, default=None, help="write the result (with every sample) here")
    args = parser.parse_args()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    out = Path(tempfile.mkdtemp(prefix="flexaxis_rss_"))
    result = probe(args, out)
    if args.json is not None:
        args.json.write_text(json.dumps(result, indent=1))
    print(json.dumps({k: v for k, v in result.items() if k != "samples"}, indent=1))
    print(f"logs in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
