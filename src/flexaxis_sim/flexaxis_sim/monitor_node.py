"""The monitor node (placeholder until the graph issue lands)."""

from __future__ import annotations

from flexaxis_msgs_py.runtime import run_node


def main(argv: list[str] | None = None) -> int:
    def make():
        import rclpy.node

        return rclpy.node.Node("monitor")

    return run_node(make, prog="monitor", description="flexaxis monitor node", argv=argv)
