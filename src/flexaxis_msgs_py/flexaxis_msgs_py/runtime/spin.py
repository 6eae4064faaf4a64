"""Process runtime shared by every flexaxis node: argument handling, executor, clean stop.

rclpy's own signal handlers are replaced by ours so that SIGINT and SIGTERM both
end the spin loop the same way and every node gets to close its resources
(the monitor finishes its MCAP file). EventsExecutor is used for its low CPU
cost at 1 kHz; ``spin_once`` with a timeout keeps the stop flag responsive.
"""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Callable, Sequence
from typing import Any


def split_ros_args(argv: Sequence[str]) -> tuple[list[str], list[str]]:
    """Split argv into (our arguments, the --ros-args ... block for rclpy)."""
    ours: list[str] = []
    ros: list[str] = []
    in_ros = False
    for arg in argv:
        if arg == "--ros-args":
            in_ros = True
        elif arg == "--" and in_ros:
            in_ros = False
            continue
        (ros if in_ros else ours).append(arg)
    return ours, ros


def run_node(
    make_node: Callable[[], Any],
    prog: str,
    description: str,
    argv: Sequence[str] | None = None,
    parameters: Sequence[Any] = (),
) -> int:
    """Start one node built by ``make_node`` and spin it until SIGINT/SIGTERM or shutdown.

    ``parameters``: the node's :class:`~flexaxis_msgs_py.runtime.parameters.Param` table, which
    ``--help`` lists with defaults and ranges from the descriptors the node declares.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    ours, ros = split_ros_args(argv)
    epilog = "ROS arguments pass through to rclpy: --ros-args -p NAME:=VALUE --params-file FILE.yaml"
    if parameters and any(arg in ("-h", "--help") for arg in ours):
        from flexaxis_msgs_py.runtime.parameters import parameters_help

        epilog = f"{parameters_help(parameters)}\n\n{epilog}"
    parser = argparse.ArgumentParser(
        prog=prog,
        description=description,
        epilog=epilog,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.parse_args(ours)

    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.experimental import EventsExecutor
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(args=[prog, *ros], signal_handler_options=SignalHandlerOptions.NO)
    stop = {"requested": False}

    def request_stop(signum: int, _frame: object) -> None:
        stop["requested"] = True

    signal.signal(signal.SIGINT, request_stop)
    signal.signal(signal.SIGTERM, request_stop)
    try:
        node = make_node()
    except ValueError as exc:  # a parameter outside its range or of the wrong type, named by the message
        print(f"{prog}: error: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    executor = EventsExecutor()
    executor.add_node(node)
    try:
        while not stop["requested"] and rclpy.ok() and not getattr(node, "done", False):
            executor.spin_once(timeout_sec=0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        close = getattr(node, "close", None)
        if close is not None:
            close()
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.try_shutdown()
    return int(getattr(node, "exit_code", 0))
