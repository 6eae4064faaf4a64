"""The planner node (placeholder until the graph issue lands)."""

from __future__ import annotations

from flexaxis_msgs_py.runtime import run_node


def main(argv: list[str] | None = None) -> int:
    def make():
        import rclpy.node

        return rclpy.node.Node("planner")

    return run_node(make, prog="planner", description="flexaxis planner node", argv=argv)
