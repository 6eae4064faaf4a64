"""`flexaxis replay BAG [--rate R] [--topics ...]`: republish a recording for a running monitor.

With a live monitor on the graph, every move report it publishes is compared with the
recorded one (:mod:`flexaxis_sim.replay.verify`). Exit status: 0 when every message was
sent and every recorded move came back the same, 1 when a move differs, came out NaN,
lost samples or got no live report (each is named), when the monitor replayed into dies
(named within a second), when the bag is damaged (what could be read was sent) or the replay
was stopped, 2 with a one-line error for a bad input. A monitor that publishes its progress
paces the replay: ``--fast`` slows down to what it can take (:mod:`flexaxis_sim.replay.player`).
The monitor replayed into takes planner events only from its ``planner_node``: start it with
``planner_node:=flexaxis_replay`` (:data:`REPLAY_NODE`), the player's node.
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from flexaxis_sim.verbs._common import report_damage, report_error

if TYPE_CHECKING:
    from flexaxis_sim.bag import BagReader
    from flexaxis_sim.replay.plan import ReplayTopic

REPLAY_NODE = "flexaxis_replay"
"""The player's node name: the ``planner_node`` of a monitor replayed into."""

DESCRIPTION = (
    "Republish a recording's setpoints, measured positions and planner events with their original "
    "timing (or faster), so that a running monitor measures the moves again, as `ros2 bag play` would."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", type=Path, help="bag directory (metadata.yaml + .mcap files) or one .mcap file")
    parser.add_argument("--rate", type=float, default=1.0, metavar="R",
                        help="speed factor: 1 original timing, 2 twice as fast, 0 as fast as possible (default 1)")
    parser.add_argument("--fast", action="store_true", help="as fast as possible (same as --rate 0)")
    parser.add_argument("--topics", nargs="+", default=None, metavar="TOPIC",
                        help="topics to replay, as recorded or by their end (default: flexaxis/setpoint, the "
                             "measured load_states or joint_states, and planner_status)")
    parser.add_argument("--pacing", choices=("realtime", "lockstep"), default=None,
                        help="QoS of the servo topics (default: the pacing the bag records, else realtime)")
    parser.add_argument("--wait-s", type=float, default=10.0,
                        help="wait this long for subscribers on every replayed topic before starting (default 10)")
    parser.add_argument("--delay-s", type=float, default=0.5,
                        help="pause after the subscribers are matched, s (default 0.5)")
    parser.add_argument("--event-gap-s", type=float, default=0.01,
                        help="with --rate 0: pause around each status message, s (default 0.01)")
    parser.add_argument("--report-timeout-s", type=float, default=10.0,
                        help="at each move the recorded monitor reported, wait at most this long for the live "
                             "monitor's report of it (0: never wait; default 10)")
    parser.epilog = (
        "A monitor in realtime pacing subscribes best-effort: a fast replay keeps within a window of the progress "
        "it publishes, so it drops none; one in lockstep pacing loses none either. Do not replay into a graph whose planner or axis is running. "
        "Arguments after --ros-args go to rclpy, e.g. --ros-args -r /flexaxis/setpoint:=/other/setpoint."
    )


def main(args: argparse.Namespace) -> int:
    import math

    from mcap.exceptions import McapError

    from flexaxis_sim.bag import bag_custom_data, declared_topics, find_topics, open_bag
    from flexaxis_sim.replay.plan import check_rate, replay_topics

    try:
        rate = 0.0 if args.fast else check_rate(args.rate)
        for name in ("wait_s", "delay_s", "event_gap_s", "report_timeout_s"):
            value = getattr(args, name)
            if not (math.isfinite(value) and 0 <= value <= 3600):
                raise ValueError(f"--{name.replace('_', '-')} must be in [0, 3600] s, got {value}")
        bag = open_bag(args.bag)
        recorded = declared_topics(bag)
        custom = bag_custom_data(bag)
        measure = "encoder" if custom.get("monitor.measure") == "encoder" else "load"
        chosen = replay_topics(recorded, args.topics, measure)
        report_topic = find_topics(recorded).move_report if args.report_timeout_s > 0 else None
    except (ValueError, OSError, McapError) as exc:  # BagError is a ValueError
        return report_error("replay", str(exc))
    pacing = args.pacing or custom.get("monitor.pacing", "realtime")
    if pacing not in ("realtime", "lockstep"):
        pacing = "realtime"
    return _play(args, bag, chosen, rate, pacing, report_topic)


def _play(args: argparse.Namespace, bag: BagReader, chosen: list[ReplayTopic], rate: float, pacing: str,
          report_topic: str | None) -> int:
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions

    from flexaxis_sim.replay.player import PROGRESS_NUDGE_S, PROGRESS_STALL_S, PROGRESS_WINDOW_S, BagPlayer
    from flexaxis_sim.replay.verify import replay_differences, too_fast_warning

    stop = {"now": False}
    previous = signal.signal(signal.SIGTERM, lambda *_: stop.update(now=True))
    context = Context()
    rclpy.init(args=["flexaxis_replay", "--ros-args", *args.ros_args], context=context,
               signal_handler_options=SignalHandlerOptions.NO)
    node = player = None
    try:
        node = Node(REPLAY_NODE, context=context)
        player = BagPlayer(node, bag, chosen, rate=rate, pacing=pacing, event_gap_s=args.event_gap_s,
                           report_topic=report_topic, report_timeout_s=args.report_timeout_s)
        speed = "as fast as possible" if rate == 0 else f"at rate {rate:g}"
        print(f"flexaxis replay: {args.bag}: {', '.join(t.name for t in chosen)} {speed} ({pacing} QoS)", flush=True)
        missing = player.wait_for_subscribers(args.wait_s)
        if missing:
            print(f"flexaxis replay: no subscriber after {args.wait_s:g} s on {', '.join(missing)}; starting anyway",
                  file=sys.stderr, flush=True)
        player.settle(args.delay_s)
        warning = too_fast_warning(rate, pacing, player.monitor_paces())
        if warning:
            print(f"flexaxis replay: warning: {warning}", file=sys.stderr, flush=True)
        checked = report_topic is not None and player.monitor_present()
        if report_topic is not None and not checked:
            print(f"flexaxis replay: no monitor publishes {report_topic}; not waiting for reports, comparing none",
                  flush=True)
        try:
            result = player.play(stop=lambda: stop["now"])
        except KeyboardInterrupt:
            stop["now"] = True
            print("flexaxis replay: interrupted", file=sys.stderr)
            return 130
        acked = player.drain(5.0)
        counts = ", ".join(f"{topic} {n}" for topic, n in result.published.items())
        print(f"flexaxis replay: published {result.total} messages in {result.wall_s:.3f} s ({counts})")
        if result.reports_awaited:
            print(f"flexaxis replay: waited {result.waited_s:.3f} s for {result.reports_awaited} live monitor reports"
                  + (f", {result.report_timeouts} timed out" if result.report_timeouts else ""))
        if result.paced:
            print(f"flexaxis replay: paced on the monitor's progress (at most {PROGRESS_WINDOW_S:g} s ahead), "
                  f"waited {result.paced_s:.3f} s for it"
                  + (f"; went on {result.nudges} time(s) when it stood still {PROGRESS_NUDGE_S:g} s" if result.nudges else ""))
        if result.pacing_stalled:
            print(f"flexaxis replay: the monitor's progress stood still for {PROGRESS_STALL_S:g} s; the rest went out "
                  "unpaced", file=sys.stderr)
        if not acked:
            print("flexaxis replay: some reliable subscribers did not acknowledge every message", file=sys.stderr)
        if stop["now"]:
            print("flexaxis replay: stopped before the end", file=sys.stderr)
            return 1
        if checked:
            differences = replay_differences(player.recorded, player.live)
            for line in differences:
                print(f"differs: {line}", file=sys.stderr)
            moves = len({(r.values.get("move_id"), r.hardware_id) for r in player.recorded})
            if differences:
                print(f"flexaxis replay: {len(differences)} problem(s) in {moves} recorded move report(s)", file=sys.stderr)
                return 1
            print(f"flexaxis replay: the live monitor reproduced all {moves} recorded move report(s)")
        if bag.problems:
            return report_damage("replay", args.bag, bag.problems, "what could be read was published")
        return 0
    finally:
        if player is not None:
            player.close()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
        signal.signal(signal.SIGTERM, previous)
