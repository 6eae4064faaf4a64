"""`flexaxis launch`: planner, axis and monitor as three processes with one parameter file."""

from __future__ import annotations

import argparse
import signal
import time
from pathlib import Path

from flexaxis_sim.graph.launcher import Graph, default_params_file

DESCRIPTION = "Start planner, axis and monitor (three processes, one YAML parameter file); Ctrl-C stops all."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--params", type=Path, default=None, help="YAML parameter file (default: the shipped flexaxis.yaml)")
    parser.add_argument("--output-dir", type=Path, default=None, help="where the monitor writes its bag (default: runs/)")
    parser.epilog = "Arguments after --ros-args go to all three nodes, e.g. --ros-args -p pacing:=lockstep."


def main(args: argparse.Namespace) -> int:
    params = args.params or default_params_file()
    if not params.is_file():
        raise ValueError(f"--params must name a YAML file, {params} does not exist")
    ros_args = list(args.ros_args)
    node_args = {"monitor": ["-p", f"output_dir:={args.output_dir}"]} if args.output_dir else {}
    stop = {"now": False}
    # SIGINT and SIGTERM only raise a flag: one arriving while the nodes start (or in a shell whose
    # background jobs would ignore SIGINT's default) still stops every node through graph.stop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.update(now=True))
    graph = Graph(params_file=params, ros_args=ros_args, node_args=node_args).start()
    pids = ", ".join(f"{name} (pid {proc.pid})" for name, proc in graph.processes.items())
    print(f"flexaxis launch: {pids} running with {params}; Ctrl-C to stop", flush=True)
    try:
        while not stop["now"]:
            graph.check_alive()
            time.sleep(0.1)
    except RuntimeError as exc:  # NodeExited: the node, its exit status (and its log, when kept)
        print(f"flexaxis launch: {exc}; stopping the others", flush=True)
        graph.stop()
        return 1
    codes = graph.stop()
    print("flexaxis launch: stopped " + ", ".join(f"{k} ({v})" for k, v in codes.items()))
    return 0 if all(c == 0 for c in codes.values()) else 1
