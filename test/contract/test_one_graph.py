"""One graph per domain, the pure decision: which publishers of a node's own topics are foreign, named once each."""

from __future__ import annotations

import pytest

from flexaxis_msgs_py.runtime.one_graph import (
    EVENT_ARRIVED,
    EVENT_LEFT,
    PARTICIPANT_BYTES,
    UNNAMED_LOOKS,
    OwnTopicsGuard,
    Publisher,
    PublisherWatch,
)

ME = bytes(range(1, 13))  # this process's participant
OTHER = bytes(range(101, 113))
SETPOINT, STATUS = "/flexaxis/setpoint", "/flexaxis/planner_status"


def pub(node: str, participant: bytes, entity: int) -> Publisher:
    return Publisher(node, participant + bytes([0, 0, 0, entity]))


def watch(own_participant: bytes | None = ME) -> PublisherWatch:
    return PublisherWatch("/planner", own_participant, (SETPOINT, STATUS))


def test_alone_on_its_topics_nothing_is_foreign():
    w = watch()
    assert w.update(SETPOINT, [pub("/planner", ME, 3)]) == []
    assert w.update(STATUS, []) == []  # not listed yet: nothing to say either
    assert w.count == 0


def test_a_node_of_the_same_name_in_another_process_is_foreign():
    """The second graph's planner is /planner too: only the participant tells it apart."""
    w = watch()
    (change,) = w.update(SETPOINT, [pub("/planner", ME, 3), pub("/planner", OTHER, 3)])
    assert change.arrived and change.topic == SETPOINT and change.publisher.participant == OTHER
    assert change.event == EVENT_ARRIVED and change.level == "error"
    assert change.values()["other_node"] == "/planner" and change.values()["other_publishers"] == 1
    assert "another publisher of /flexaxis/setpoint: node /planner" in change.message()


def test_another_node_name_is_foreign_even_in_this_process():
    (change,) = watch().update(SETPOINT, [pub("/planner", ME, 3), pub("/forger", ME, 9)])
    assert change.publisher.node == "/forger" and change.arrived


def test_each_newcomer_is_named_once_and_its_departure_once():
    w = watch()
    first = w.update(SETPOINT, [pub("/planner", ME, 3), pub("/planner", OTHER, 3)])
    assert len(first) == 1
    assert w.update(SETPOINT, [pub("/planner", OTHER, 3), pub("/planner", ME, 3)]) == []  # seen again: silent
    second = w.update(SETPOINT, [pub("/planner", ME, 3), pub("/planner", OTHER, 3), pub("/gantry/planner", OTHER, 7)])
    assert [(c.publisher.node, c.arrived) for c in second] == [("/gantry/planner", True)]
    (gone,) = w.update(SETPOINT, [pub("/planner", ME, 3), pub("/gantry/planner", OTHER, 7)])
    assert not gone.arrived and gone.event == EVENT_LEFT and gone.publisher.node == "/planner"
    assert gone.level == "error" and gone.remaining == 1  # another one is still there
    (last,) = w.update(SETPOINT, [pub("/planner", ME, 3)])
    assert last.level == "ok" and last.remaining == 0 and "left" in last.message()
    assert w.update(SETPOINT, [pub("/planner", ME, 3)]) == []


def test_counts_span_every_watched_topic():
    w = watch()
    w.update(SETPOINT, [pub("/planner", OTHER, 3)])
    (change,) = w.update(STATUS, [pub("/planner", OTHER, 4)])
    assert change.remaining == 2 and w.count == 2
    assert w.foreign() == {SETPOINT: (pub("/planner", OTHER, 3),), STATUS: (pub("/planner", OTHER, 4),)}


def test_without_its_participant_a_node_of_the_same_name_counts_as_itself():
    w = watch(None)
    assert w.update(SETPOINT, [pub("/planner", ME, 3), pub("/planner", OTHER, 3)]) == []
    (change,) = w.update(SETPOINT, [pub("/planner", ME, 3), pub("/axis", OTHER, 3)])
    assert change.publisher.node == "/axis"


def test_bad_inputs_are_named():
    with pytest.raises(ValueError, match=f"own_participant must hold {PARTICIPANT_BYTES} bytes, got 3"):
        PublisherWatch("/planner", b"abc", (SETPOINT,))
    with pytest.raises(ValueError, match="topic must be one of"):
        watch().update("/flexaxis/goal", [])


class _Info:
    def __init__(self, name: str, namespace: str, gid: bytes) -> None:
        self.node_name, self.node_namespace, self.endpoint_gid = name, namespace, list(gid)


class _Logger:
    def __init__(self) -> None:
        self.lines: list[tuple[str, str]] = []

    def error(self, text: str) -> None:
        self.lines.append(("error", text))

    def warning(self, text: str) -> None:
        self.lines.append(("warning", text))


class _FakeNode:
    """What OwnTopicsGuard uses of an rclpy node: the graph's endpoint lists, a probe publisher, a logger."""

    def __init__(self) -> None:
        self.graph: dict[str, list[_Info]] = {}
        self.logger = _Logger()

    def get_fully_qualified_name(self) -> str:
        return "/gantry/planner"

    def create_publisher(self, _type: type, topic: str, _depth: int) -> str:
        self.graph[topic] = [_Info("planner", "/gantry", ME + bytes([0, 0, 0, 1]))]
        return topic

    def destroy_publisher(self, topic: str) -> None:
        del self.graph[topic]

    def get_publishers_info_by_topic(self, topic: str) -> list[_Info]:
        return list(self.graph.get(topic, []))

    def get_logger(self) -> _Logger:
        return self.logger


def test_the_guard_learns_its_participant_reports_and_logs_each_change():
    node = _FakeNode()
    reported = []
    guard = OwnTopicsGuard(node, [SETPOINT, SETPOINT], object, reported.append)
    assert guard.watch.own_participant == ME and guard.watch.topics == (SETPOINT,) and node.graph == {}
    node.graph[SETPOINT] = [_Info("planner", "/gantry", ME + bytes(4)), _Info("planner", "/gantry", OTHER + bytes(4))]
    assert len(guard.check()) == 1 and guard.values() == {"other_publishers": 1}
    assert reported[0].publisher.node == "/gantry/planner" and node.logger.lines[0][0] == "error"
    assert guard.check() == [] and len(reported) == 1
    node.graph[SETPOINT] = node.graph[SETPOINT][:1]
    guard.check()
    assert [c.arrived for c in reported] == [True, False] and node.logger.lines[1][0] == "warning"


def test_a_publisher_is_named_once_the_graph_knows_its_node_or_reported_unnamed():
    """Discovery lists a remote endpoint before its node's name: wait for the name, a few looks at most."""
    w = watch()
    unnamed = Publisher("_NODE_NAMESPACE_UNKNOWN_/_NODE_NAME_UNKNOWN_", OTHER + bytes(4))
    assert w.update(SETPOINT, [pub("/planner", ME, 3), unnamed]) == []
    (change,) = w.update(SETPOINT, [pub("/planner", ME, 3), pub("/planner", OTHER, 0)])  # same gid, now named
    assert change.publisher.node == "/planner" and change.arrived
    stranger = Publisher(unnamed.node, bytes(range(50, 66)))
    found = [w.update(STATUS, [stranger]) for _ in range(UNNAMED_LOOKS)]
    assert found[:-1] == [[]] * (UNNAMED_LOOKS - 1) and found[-1][0].publisher == stranger
