"""Watching a node this process did not start, through its lively status topic (rclpy side of
:mod:`flexaxis_sim.graph.liveness`): ``flexaxis move`` watches the planner and the monitor,
``flexaxis replay`` the monitor it replays into.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.event_handler import QoSLivelinessChangedInfo, SubscriptionEventCallbacks
from rclpy.node import Node

from flexaxis_msgs_py import qos, topics
from flexaxis_msgs_py.trust import UNKNOWN_NODE
from flexaxis_sim.graph.liveness import Liveness, NodeGone, fastdds_pid16, process_state

STATUS_TOPICS = {"planner": topics.PLANNER_STATUS, "monitor": topics.MONITOR_STATUS}
"""The lively status topic (heartbeat and liveliness lease) of each node that can be watched."""


class PeerWatch:
    """``watch()`` raises :class:`NodeGone` once the node is gone; spin ``node`` meanwhile.

    A late node (:meth:`Liveness.late`) is said once through ``on_late`` each time it falls late.
    """

    def __init__(self, node: Node, name: str, on_late: Callable[[str], None] | None = None, **options: float) -> None:
        self.liveness = Liveness(name, **options)
        self.name = name
        self.on_late = on_late
        self._node = node
        self._topic = STATUS_TOPICS[name]
        self._pids: set[int] = set()  # low 16 bits of the pid of each status writer of the node, on this host
        self._said_late = False
        self.subscription = node.create_subscription(
            DiagnosticArray, self._topic, self._on_status, qos.LIVELINESS_WATCH_QOS, raw=True,
            event_callbacks=SubscriptionEventCallbacks(liveliness=self._on_liveliness),
        )

    def _on_status(self, _data: bytes) -> None:
        if not self._pids:
            self._learn_pids()
        self.liveness.heard(time.monotonic())
        self._said_late = False

    def _on_liveliness(self, info: QoSLivelinessChangedInfo) -> None:
        self.liveness.liveliness(info.alive_count > 0, time.monotonic())

    def _learn_pids(self) -> None:
        """The pids (low 16 bits) of the node's status writers, from their Fast DDS gids (none elsewhere).

        A writer whose node the graph does not name yet (its discovery lags on a busy machine) counts as the node's:
        another program's pid only makes a dead node look late, never a live one gone."""
        own = [bytes(i.endpoint_gid) for i in self._node.get_subscriptions_info_by_topic(self._topic)
               if i.node_name == self._node.get_name()]
        for info in self._node.get_publishers_info_by_topic(self._topic):
            if info.node_name in (self.name, UNKNOWN_NODE) and own:
                pid = fastdds_pid16(bytes(info.endpoint_gid), own[0], os.getpid())
                if pid is not None:
                    self._pids.add(pid)

    def process(self) -> str | None:
        """The state of the node's process on this host ("running", "stopped", "exited"), None if unknown."""
        if not self._pids:
            self._learn_pids()  # the first heartbeat came before the graph named its writer
        if not self._pids:
            return None
        states = {process_state(pid, own_pid=os.getpid()) for pid in self._pids}
        return next((s for s in ("stopped", "running") if s in states), "exited")

    @property
    def heard(self) -> bool:
        return self.liveness.last_heard is not None

    def __call__(self) -> None:
        now = time.monotonic()
        process = self.process() if self.liveness.lapsed_at is not None else None
        reason = self.liveness.verdict(now, process)
        if reason is not None:
            raise NodeGone(reason)
        late = self.liveness.late(now, process)
        if late is not None and not self._said_late:
            self._said_late = True
            if self.on_late is not None:
                self.on_late(late)
