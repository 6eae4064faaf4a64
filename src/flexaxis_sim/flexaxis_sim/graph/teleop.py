"""A teleop stand-in: positions from a JSON file published as ``std_msgs/Float64MultiArray`` at a fixed period.

``python -m flexaxis_sim.graph.teleop TOPIC VALUES_JSON SENT_JSON PERIOD_S HOLD_M``: publishes HOLD_M (where the
axis holds: the planner's output does not move) every PERIOD_S until the planner's status counts a command
received (``stream_received``: its reader has matched this writer; a best-effort stream loses what is sent before,
and the writer's side of the match comes first), then each value (one joint) every PERIOD_S on the monotonic
clock, and writes their publish times (the system clock, s: the clock of the planner's stamps) to SENT_JSON, whole
or not at all. A process of its
own, so no other Python thread holds its interpreter while it keeps the pace (the demo's analysis runs beside it).
"""

from __future__ import annotations

import json
import os
import sys
import time

MATCH_TIMEOUT_S = 20.0


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 5:
        print("usage: python -m flexaxis_sim.graph.teleop TOPIC VALUES_JSON SENT_JSON PERIOD_S HOLD_M", file=sys.stderr)
        return 2
    topic, values_path, sent_path, period_text, hold_text = args
    period, hold = float(period_text), float(hold_text)
    if not period > 0.0:
        print(f"PERIOD_S must be > 0 s, got {period_text}", file=sys.stderr)
        return 2
    with open(values_path, encoding="utf-8") as f:
        values = [float(v) for v in json.load(f)]

    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from std_msgs.msg import Float64MultiArray

    from flexaxis_msgs_py import qos, topics

    rclpy.init()
    node = rclpy.create_node("flexaxis_teleop")
    heard = []

    def on_status(msg: DiagnosticArray) -> None:
        for status in msg.status:
            received = next((kv.value for kv in status.values if kv.key == "stream_received"), "0")
            if received.isdigit() and int(received) > 0:
                heard.append(True)

    try:
        publisher = node.create_publisher(Float64MultiArray, topic, 10)
        node.create_subscription(DiagnosticArray, topics.PLANNER_STATUS, on_status, qos.STATUS_QOS)
        deadline = time.monotonic() + MATCH_TIMEOUT_S
        while not heard:  # the hold position until the planner has taken one: the match is complete
            if time.monotonic() > deadline:
                print(f"the planner counted no command on {topic} within {MATCH_TIMEOUT_S:g} s", file=sys.stderr)
                return 1
            publisher.publish(Float64MultiArray(data=[hold]))
            rclpy.spin_once(node, timeout_sec=period)
        sent, t0 = [], time.monotonic()
        for n, value in enumerate(values):
            time.sleep(max(0.0, t0 + n * period - time.monotonic()))  # a publisher's pace, not a wait on a state
            publisher.publish(Float64MultiArray(data=[value]))
            sent.append(time.time())  # the system clock: the planner's stamps are on it
        with open(sent_path + ".part", "w", encoding="utf-8") as f:
            json.dump(sent, f)
        os.replace(sent_path + ".part", sent_path)
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
