"""A planner node in this process with its publishers captured: what the node tests drive tick by tick."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from typing import Any


def planner_nodes(context: Any, base: Mapping[str, Any]) -> Iterator[Callable[..., tuple[Any, list, list]]]:
    """A fixture body: yields ``make(overrides=None) -> (node, sent setpoints, statuses)``, the node built with
    ``base`` and the overrides; every node made is closed and destroyed afterwards."""
    from rclpy.parameter import Parameter

    from flexaxis_msgs_py.convert import reports_from_msg
    from flexaxis_planner.ros.node import PlannerNode

    made = []

    def make(overrides: Mapping[str, Any] | None = None) -> tuple[Any, list, list]:
        node = PlannerNode(context=context,
                           parameter_overrides=[Parameter(k, value=v) for k, v in {**base, **(overrides or {})}.items()])
        sent: list = []
        statuses: list = []
        node.setpoint_pub.publish = sent.append
        node.status_pub.publish = lambda msg: statuses.extend(reports_from_msg(msg))
        made.append(node)
        return node, sent, statuses

    yield make
    for node in made:
        node.close()
        node.destroy_node()
