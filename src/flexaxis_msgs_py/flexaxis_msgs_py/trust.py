"""Whom a node takes a message from: only the node it is configured to trust (pure, no rclpy).

Without SROS2 nothing on a DDS domain is authenticated (README, "What the domain can and cannot
guarantee"). rclpy (Jazzy, 7.1) hands a subscription callback no publisher identity: its message
info holds the source and reception timestamps and sequence numbers only, not the ``publisher_gid``
of ``rmw_message_info_t``. So a message is attributed through the graph: it is taken only while
every publisher of its topic is an endpoint of the configured node, and only one node of that name
publishes there (:func:`publisher_refusal`, fed by ``Node.get_publishers_info_by_topic``, which
names each endpoint's node and gid), and only while the receiving subscription has matched no more writers
than the graph names (a newcomer is matched, and delivers, a moment before the graph names it). While another
publisher is on the topic (a forger, a second
graph, a replayed bag) nothing on it is taken; once it has left, the trusted node's messages are
taken again. A publisher that sends and leaves before its message is handled, or one that takes
the trusted node's name, is not told apart: only DDS Security can do that.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass

from flexaxis_msgs_py.checks import ContractError

__all__ = ["Endpoint", "KnownParticipants", "Throttle", "check_node_name", "full_node_name", "publisher_refusal"]

UNKNOWN_NODE = "_NODE_NAME_UNKNOWN_"
"""The node name the graph gives an endpoint whose node's discovery info has not arrived yet."""
PARTICIPANT_BYTES = 12
"""Leading bytes of an endpoint gid that name its DDS participant (the RTPS GUID prefix)."""

_NAME = re.compile(r"/?([A-Za-z_][A-Za-z0-9_]*/)*[A-Za-z_][A-Za-z0-9_]*")


@dataclass(frozen=True)
class Endpoint:
    """One publisher of a topic as the graph names it (``TopicEndpointInfo``)."""

    node_name: str
    node_namespace: str
    gid: tuple[int, ...] = ()

    @property
    def node(self) -> str:
        return full_node_name(self.node_name, self.node_namespace)


def check_node_name(field: str, value: object) -> str:
    """``value`` as a node name, relative (``monitor``) or absolute (``/cell1/monitor``); ContractError otherwise."""
    if not isinstance(value, str) or not _NAME.fullmatch(value):
        raise ContractError(f"{field} must be a node name (letters, digits, '_', optionally /namespace/ before it), "
                            f"got {str(value)[:60]!r}")
    return value


def full_node_name(name: str, namespace: str) -> str:
    """``name`` in ``namespace`` (``/ns`` + ``monitor`` -> ``/ns/monitor``); an absolute name stays as it is."""
    if name.startswith("/"):
        return name
    return f"{namespace.rstrip('/')}/{name}"


class KnownParticipants:
    """The DDS participants (gid prefixes) each trusted node was seen publishing from, for :func:`publisher_refusal`.

    The graph lists an endpoint as ``_NODE_NAME_UNKNOWN_`` until its node's discovery info arrives: on a busy
    machine, after a SIGSTOP, that took minutes, and every planner event was refused meanwhile. An unnamed endpoint
    of a participant already seen as the trusted node is that node's (one participant per ROS context)."""

    def __init__(self) -> None:
        self._seen: dict[str, set[tuple[int, ...]]] = {}

    def named(self, endpoints: Iterable[Endpoint], trusted: str) -> list[Endpoint]:
        """``endpoints``, learning the trusted node's participants, its unnamed ones given its name."""
        endpoints = list(endpoints)
        seen = self._seen.setdefault(trusted, set())
        seen |= {e.gid[:PARTICIPANT_BYTES] for e in endpoints if e.node == trusted and len(e.gid) >= PARTICIPANT_BYTES}
        return [Endpoint(trusted, "", e.gid) if e.node_name == UNKNOWN_NODE and e.gid[:PARTICIPANT_BYTES] in seen
                else e for e in endpoints]


def publisher_refusal(endpoints: Iterable[Endpoint], trusted: str, known: KnownParticipants | None = None,
                      matched: int = 0) -> str | None:
    """Why a message on a topic with these publishers cannot be taken as the ``trusted`` node's, or None.

    ``trusted``: the full node name (:func:`full_node_name`); ``known``: the participants seen as it (an unnamed
    endpoint of one is its); ``matched``: the publishers the receiving subscription has matched. DDS delivers only
    from a matched writer, and the graph can name a new writer after it matched: more matched than named is a
    publisher not told apart yet.
    """
    endpoints = list(endpoints) if known is None else known.named(endpoints, trusted)
    if matched > len(endpoints):
        return (f"{matched} publishers matched, the graph names {len(endpoints)}: one not named yet (a node that just "
                "joined) cannot be told apart")
    others = sorted({e.node for e in endpoints if e.node != trusted})
    if others:
        listed = ", ".join(others[:3]) + (f" and {len(others) - 3} more" if len(others) > 3 else "")
        return f"the topic has publishers other than {trusted} ({listed}): its messages cannot be told apart"
    mine = {e.gid for e in endpoints}
    if not mine:
        return f"no publisher of {trusted} is on the topic (it left, or the message came from another node)"
    if len(mine) > 1:
        return (f"{len(mine)} publishers on the topic claim to be {trusted} (a second graph on the domain, or a "
                "forgery): its messages cannot be told apart")
    return None


class Throttle:
    """At most one ``due`` per ``period_s``: refusals are logged this way, so a flood of forgeries costs no
    logging (rclpy's own throttled logger inspects the caller's frame on every call, about 2 ms)."""

    def __init__(self, period_s: float = 1.0) -> None:
        self.period_ns = round(period_s * 1e9)
        self._last_ns: int | None = None

    def due(self, now_ns: int) -> bool:
        if self._last_ns is not None and now_ns - self._last_ns < self.period_ns:
            return False
        self._last_ns = now_ns
        return True
