"""One graph per domain: the other publishers of the topics a node owns, named once each.

On one flexaxis graph each topic has one owner: the planner publishes the setpoints, its
status and its ros2_control outputs, the axis the joint states and its status, the monitor
the move reports and its status. Another publisher of one of them is a second graph on the
same ROS domain (or a forger): every subscriber then takes two streams as one.

:class:`PublisherWatch` decides, from the list of a topic's publishers as the graph gives it
(``get_publishers_info_by_topic``: node name and endpoint gid), which are foreign and what
changed since the last look: each newcomer once, and its departure once. A publisher is this
node's own when it has this node's fully-qualified name *and* this process's DDS participant
(the first :data:`PARTICIPANT_BYTES` bytes of its gid, the participant's GUID prefix; one
participant per ROS context), so a second node started with the same name in another process
is foreign too. Without the participant (:func:`own_participant` could not tell it), a node of
the same name counts as this one. The graph lists a remote endpoint before it knows its node's name
(``_NODE_NAME_UNKNOWN_``): such a publisher is named once its name is known, or after
:data:`UNNAMED_LOOKS` looks as an unnamed one. Pure: no rclpy (the node hands the endpoint lists in).

:class:`OwnTopicsGuard` is the node's side: it reads the endpoint lists (duck-typed: any
object with ``get_publishers_info_by_topic``), logs each change and hands it to the node's
status; the node calls :meth:`OwnTopicsGuard.check` from its heartbeat.
"""

from __future__ import annotations

import os
import time
import uuid
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

from flexaxis_msgs_py.trust import PARTICIPANT_BYTES, UNKNOWN_NODE

PROBE_WAIT_S = 0.5
"""How long :func:`own_participant` looks for its probe publisher in the graph."""
UNNAMED_LOOKS = 4
"""Looks a foreign publisher may stay without a node name before it is reported unnamed."""
EVENT_ARRIVED = "another_publisher"
"""Status event: a foreign publisher of an owned topic appeared (level error)."""
EVENT_LEFT = "another_publisher_gone"
"""Status event: that publisher left (level warn while others remain, else ok)."""


@dataclass(frozen=True)
class Publisher:
    """One publisher endpoint of a topic: its node's fully-qualified name and its gid."""

    node: str
    gid: bytes

    @property
    def participant(self) -> bytes:
        return self.gid[:PARTICIPANT_BYTES]

    @property
    def named(self) -> bool:
        return UNKNOWN_NODE not in self.node

    def label(self) -> str:
        """The node name and the participant's short id (two nodes of one name are told apart)."""
        return f"{self.node} (participant {self.participant.hex() or '?'})"


@dataclass(frozen=True)
class PublisherChange:
    """A foreign publisher of ``topic`` arrived (``arrived``) or left."""

    topic: str
    publisher: Publisher
    arrived: bool
    remaining: int  # foreign publishers of every watched topic after this change

    @property
    def event(self) -> str:
        return EVENT_ARRIVED if self.arrived else EVENT_LEFT

    @property
    def level(self) -> str:
        return "error" if self.arrived or self.remaining else "ok"

    def message(self) -> str:
        if self.arrived:
            return (f"another publisher of {self.topic}: node {self.publisher.label()}; "
                    "a second graph on this ROS domain? (one graph per domain)")
        return f"the other publisher of {self.topic} left: node {self.publisher.label()}"

    def values(self) -> dict[str, Any]:
        """Status key-values: the event, the other node, the topic, and how many foreign publishers remain."""
        return {"event": self.event, "other_node": self.publisher.node, "other_gid": self.publisher.gid.hex(),
                "topic": self.topic, "other_publishers": self.remaining}


@dataclass
class PublisherWatch:
    """The foreign publishers of a node's own topics, and the changes between two looks."""

    own_node: str
    own_participant: bytes | None
    topics: Sequence[str]
    _foreign: dict[str, dict[bytes, Publisher]] = field(default_factory=dict)
    _unnamed: dict[str, dict[bytes, int]] = field(default_factory=dict)  # topic -> gid -> looks listed unnamed

    def __post_init__(self) -> None:
        if self.own_participant is not None and len(self.own_participant) != PARTICIPANT_BYTES:
            raise ValueError(f"own_participant must hold {PARTICIPANT_BYTES} bytes, got {len(self.own_participant)}")
        self._foreign = {topic: {} for topic in self.topics}
        self._unnamed = {topic: {} for topic in self.topics}

    def is_own(self, publisher: Publisher) -> bool:
        if publisher.node != self.own_node:
            return False
        return self.own_participant is None or publisher.participant == self.own_participant

    def update(self, topic: str, publishers: Iterable[Publisher]) -> list[PublisherChange]:
        """The changes on ``topic`` since the last look: newcomers first, then departures, each once."""
        if topic not in self._foreign:
            raise ValueError(f"topic must be one of {list(self._foreign)}, got {topic!r}")
        before, unnamed = self._foreign[topic], self._unnamed[topic]
        now: dict[bytes, Publisher] = {}
        waiting: dict[bytes, int] = {}
        for p in publishers:
            if self.is_own(p):
                continue
            if not p.named and p.gid not in before and unnamed.get(p.gid, 0) + 1 < UNNAMED_LOOKS:
                waiting[p.gid] = unnamed.get(p.gid, 0) + 1  # its node's name is likely on its way
                continue
            now[p.gid] = p
        self._foreign[topic], self._unnamed[topic] = now, waiting
        arrived = [p for gid, p in now.items() if gid not in before]
        left = [p for gid, p in before.items() if gid not in now]
        remaining = self.count
        return ([PublisherChange(topic, p, True, remaining) for p in arrived]
                + [PublisherChange(topic, p, False, remaining) for p in left])

    @property
    def count(self) -> int:
        """Foreign publishers over every watched topic, as of the last looks."""
        return sum(len(found) for found in self._foreign.values())

    def foreign(self) -> dict[str, tuple[Publisher, ...]]:
        """Each watched topic's foreign publishers, as of the last look."""
        return {topic: tuple(found.values()) for topic, found in self._foreign.items()}


def publishers_of(node: Any, topic: str) -> list[Publisher]:
    """``topic``'s publishers as the node's graph lists them (rclpy ``TopicEndpointInfo``)."""
    found = []
    for info in node.get_publishers_info_by_topic(topic):
        namespace = info.node_namespace.rstrip("/")
        found.append(Publisher(f"{namespace}/{info.node_name}", bytes(info.endpoint_gid)))
    return found


def own_participant(node: Any, message_type: type, wait_s: float = PROBE_WAIT_S) -> bytes | None:
    """This process's DDS participant, from the gid of a publisher made for the purpose and gone at once.

    Its topic is hidden (``_``) and unique to this call, so no other endpoint shares it. The graph lists a
    new local publisher a little later (measured: from at once to a few ms, more beside CPU hogs): it is
    looked for until ``wait_s``. None when it is not listed by then (the guard tries again at its next check).
    """
    topic = f"/_flexaxis_participant_{os.getpid()}_{uuid.uuid4().hex[:12]}"
    probe = node.create_publisher(message_type, topic, 1)
    deadline = time.monotonic() + wait_s
    try:
        while True:
            found = publishers_of(node, topic)
            if found or time.monotonic() >= deadline:
                break
            time.sleep(0.005)
    finally:
        node.destroy_publisher(probe)
    return found[0].participant if len(found) == 1 and len(found[0].gid) >= PARTICIPANT_BYTES else None


class OwnTopicsGuard:
    """A node's watch on the topics it publishes: :meth:`check` (from the heartbeat) reports each change."""

    def __init__(self, node: Any, topics: Sequence[str], message_type: type,
                 report: Callable[[PublisherChange], None]) -> None:
        self.node = node
        self.report = report
        self.message_type = message_type
        self.watch = PublisherWatch(node.get_fully_qualified_name(), own_participant(node, message_type),
                                    tuple(dict.fromkeys(topics)))

    def check(self) -> list[PublisherChange]:
        """Look at every owned topic once; log each change and hand it to ``report``. Never raises: a graph
        query that fails (the context shutting down) is logged and the next look tries again."""
        changes: list[PublisherChange] = []
        logger = self.node.get_logger()
        try:
            if self.watch.own_participant is None:  # not learnt at start: a node of this name is taken for this one
                self.watch.own_participant = own_participant(self.node, self.message_type, wait_s=0.0)
            for topic in self.watch.topics:
                changes += self.watch.update(topic, publishers_of(self.node, topic))
        except Exception as exc:  # e.g. rclpy's RCLError
            logger.warning(f"the publishers of the owned topics could not be listed: {exc}")
            return changes
        for change in changes:
            if change.arrived:  # one severity per call site (rclpy's logger insists)
                logger.error(change.message())
            else:
                logger.warning(change.message())
            self.report(change)
        return changes

    def values(self) -> dict[str, int]:
        """Heartbeat key: the foreign publishers of the owned topics seen at the last check."""
        return {"other_publishers": self.watch.count}
