"""One graph per domain: a second planner, axis or monitor started in another process on the same domain is
named in the first one's error status (and its departure too). Each waits on the statuses, never on a sleep."""

from __future__ import annotations

from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray

from flexaxis_msgs_py import qos, topics
from flexaxis_msgs_py.convert import reports_from_msg
from flexaxis_msgs_py.runtime.one_graph import EVENT_ARRIVED, EVENT_LEFT, PARTICIPANT_BYTES
from flexaxis_sim.graph.launcher import Graph
from flexaxis_sim.testing import params_file

WAIT_S = 60.0  # a second node's start beside the first graph on 2 shared cores; it names the other within 2 s


def participant_of(client, topic: str) -> str:
    """The DDS participant (hex) of the one publisher of ``topic`` (the first graph's node)."""
    (info,) = client.node.get_publishers_info_by_topic(topic)
    return bytes(info.endpoint_gid)[:PARTICIPANT_BYTES].hex()


def naming(reports, event: str, topic: str, not_participant: str) -> list:
    """The ``event`` statuses about ``topic`` that name a participant other than ``not_participant``."""
    return [r for r in reports if r.values.get("event") == event and r.values.get("topic") == topic
            and not r.values.get("other_gid", "").startswith(not_participant)]


def second(tmp_path: Path, node: str) -> Graph:
    """One more node of the shipped graph, in its own process, on the same domain (its bag elsewhere)."""
    directory = tmp_path / f"second_{node}"
    directory.mkdir()
    overrides = {"monitor": {"output_dir": str(directory / "runs"), "bag_name": "bag"}}
    return Graph(params_file=params_file(directory, overrides), nodes=(node,), log_dir=directory / "logs").start()


def watched(client, reports: list, node: str, topic: str, tmp_path: Path) -> None:
    """Start a second ``node``; the first one's status names it (error) on ``topic``, and its departure."""
    client.spin_until(lambda: len(client.node.get_publishers_info_by_topic(topic)) == 1, 10.0)
    first = participant_of(client, topic)
    extra = second(tmp_path, node)
    try:
        assert client.spin_until(lambda: naming(reports, EVENT_ARRIVED, topic, first), WAIT_S), (
            f"no {EVENT_ARRIVED} status about {topic}" + extra.log_tail(node))
        (named,) = naming(reports, EVENT_ARRIVED, topic, first)  # once, however many heartbeats pass
        assert named.level == "error" and named.values["other_node"] == f"/{node}"
        assert f"another publisher of {topic}: node /{node}" in named.message
        other = named.values["other_gid"][: 2 * PARTICIPANT_BYTES]  # the second node, by its participant
        assert other != first
        assert client.spin_until(lambda: other in {bytes(i.endpoint_gid)[:PARTICIPANT_BYTES].hex()
                                                   for i in client.node.get_publishers_info_by_topic(topic)}, WAIT_S)
    finally:
        extra.stop()
    assert client.spin_until(lambda: naming(reports, EVENT_LEFT, topic, first), WAIT_S), f"no {EVENT_LEFT} about {topic}"
    (gone,) = naming(reports, EVENT_LEFT, topic, first)
    assert gone.values["other_node"] == f"/{node}" and gone.values["other_gid"] == named.values["other_gid"]


def test_a_second_planner_is_named_by_the_first(start_graph, tmp_path):
    _, client = start_graph()
    watched(client, client.statuses, "planner", "/" + topics.SETPOINT, tmp_path)


def test_a_second_axis_is_named_by_the_first(start_graph, tmp_path):
    _, client = start_graph(nodes=("axis", "planner"))
    watched(client, client.axis_statuses, "axis", "/" + topics.JOINT_STATES, tmp_path)


def test_a_second_monitor_is_named_by_the_first(start_graph, tmp_path):
    _, client = start_graph()
    statuses: list = []
    client.node.create_subscription(DiagnosticArray, topics.MONITOR_STATUS,
                                    lambda msg: statuses.extend(reports_from_msg(msg)), qos.LIVELY_STATUS_QOS)
    watched(client, statuses, "monitor", "/" + topics.MOVE_REPORT, tmp_path)
