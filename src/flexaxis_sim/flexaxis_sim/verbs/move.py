"""`flexaxis move X [Y Z] [--law L] [--json]`: send a goal and wait for its move report.

``--json`` prints one object on stdout: the move (move_id, law, targets_m, duration_s) and
``reports``, one per joint with the report's values typed (numbers, booleans, NaN as null);
every other line goes to stderr.

Every wait is ``--timeout`` long (the planner on the graph, the first heartbeats of planner and
monitor, the planner's answer; the report: T_f and ``--timeout``), and grows by the time a watched
node was late, up to once more its own length (a node starved for good ends the wait too): a node without heartbeat whose process lives (stopped, starved on a busy machine) is
waited for and said to be late; it is called gone only once its DDS liveliness lapsed and its
process is not known to live (:mod:`~flexaxis_sim.graph.liveness`).
"""

from __future__ import annotations

import argparse
import sys

from flexaxis_msgs_py.json_rules import print_json
from flexaxis_msgs_py.moves import parse_report_values
from flexaxis_sim.graph.client import GoalRejected, GraphClient

DESCRIPTION = "Send a goal to the planner and print the move report the monitor publishes for it."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("targets", type=float, nargs="+", metavar="X", help="target positions, m (one per joint)")
    parser.add_argument("--joints", default="x,y,z", help="joint names, comma separated (default x,y,z: as many as targets)")
    parser.add_argument("--law", default=None, help="set the planner's law first (e.g. zvd, jerk, ei)")
    parser.add_argument("--timeout", type=float, default=60.0,
                        help="seconds each wait may take: for the nodes, their answer, the report after T_f (default 60); "
                             "a watched node's late time is added, up to as much again")
    parser.add_argument("--json", action="store_true", help="print the move and its reports as one JSON object")


def main(args: argparse.Namespace) -> int:
    joints = args.joints.split(",")[: len(args.targets)]
    info = sys.stderr if args.json else sys.stdout
    if len(joints) != len(args.targets):
        raise ValueError(f"--joints names {len(joints)} joints for {len(args.targets)} targets")
    if not args.timeout > 0:
        raise ValueError(f"--timeout must be > 0 s, got {args.timeout:g}")
    with GraphClient("flexaxis_move") as client:
        client.on_late = lambda text: print(f"flexaxis move: {text}", file=info, flush=True)
        client.wait_for_nodes(("planner",), timeout_s=args.timeout)
        # A planner (or, while the report is awaited, a monitor) that dies ends the wait within a second
        # (its liveliness lapses, its heartbeat stops, its process is gone), not the time-out.
        planner_watch, both_watch = client.peer_watch("planner"), client.peer_watch("planner", "monitor")
        client.wait_heard(("planner", "monitor"), timeout_s=args.timeout)  # the report comes from a monitor that is there
        client.watch = planner_watch
        if args.law is not None:
            ((ok, reason),) = client.set_parameters("planner", {"law": args.law})
            if not ok:
                print(f"flexaxis move: law refused: {reason}", file=sys.stderr)
                return 1
        try:
            move = client.send_goal(joints, args.targets, timeout_s=args.timeout)
        except GoalRejected as exc:
            print(f"flexaxis move: goal rejected: {exc}", file=sys.stderr)
            return 1
        targets = [round(float(x), 6) for x in move.targets]
        print(f"move {move.move_id}: {move.law} to {targets} m, T_f = {move.duration_s:.4f} s", file=info)
        client.watch = both_watch
        reports = client.wait_report(move, timeout_s=move.duration_s + args.timeout)
        for line in client.lateness():
            print(f"flexaxis move: {line}", file=info)
    if args.json:
        print_json({
            "move_id": move.move_id,
            "law": move.law,
            "targets_m": move.targets,
            "duration_s": move.duration_s,
            "reports": [{"joint": r.hardware_id, **parse_report_values(r.values)} for r in reports],
        })
        return 0
    for report in reports:
        print(report.message)
    return 0
