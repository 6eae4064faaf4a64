"""`flexaxis move X [Y Z] [--law L]`: send a goal and wait for its move report."""

from __future__ import annotations

import argparse
import json

from flexaxis_sim.graph.client import GoalRejected, GraphClient

DESCRIPTION = "Send a goal to the planner and print the move report the monitor publishes for it."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("targets", type=float, nargs="+", metavar="X", help="target positions, m (one per joint)")
    parser.add_argument("--joints", default="x,y,z", help="joint names, comma separated (default x,y,z: as many as targets)")
    parser.add_argument("--law", default=None, help="set the planner's law first (e.g. zvd, jerk, ei)")
    parser.add_argument("--timeout", type=float, default=60.0, help="seconds to wait for the report")
    parser.add_argument("--json", action="store_true", help="print the report values as JSON")


def main(args: argparse.Namespace) -> int:
    joints = args.joints.split(",")[: len(args.targets)]
    if len(joints) != len(args.targets):
        raise ValueError(f"--joints names {len(joints)} joints for {len(args.targets)} targets")
    with GraphClient("flexaxis_move") as client:
        client.wait_for_nodes(("planner",), timeout_s=10.0)
        client.watch = client.heartbeat_watch()  # a planner that dies ends the wait, not the time-out
        if args.law is not None:
            ((ok, reason),) = client.set_parameters("planner", {"law": args.law})
            if not ok:
                print(f"flexaxis move: law refused: {reason}")
                return 1
        try:
            move = client.send_goal(joints, args.targets)
        except GoalRejected as exc:
            print(f"flexaxis move: goal rejected: {exc}")
            return 1
        print(f"move {move.move_id}: {move.law} to {move.targets.tolist()} m, T_f = {move.duration_s:.4f} s")
        reports = client.wait_report(move, timeout_s=move.duration_s + args.timeout)
    for report in reports:
        if args.json:
            print(json.dumps({"joint": report.hardware_id, **report.values}))
        else:
            print(report.message)
    return 0
