"""A small client of the flexaxis graph: set parameters, send goals, wait for reports.

Used by ``flexaxis move``, ``flexaxis demo`` and the graph tests. It talks to the
nodes only through their topics and parameter services. Given ``watch`` (e.g.
:meth:`~flexaxis_sim.graph.launcher.Graph.check_alive`), every wait calls it between
spins, so a node that died ends the wait at once with its own error, not a time-out.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.srv import SetParameters
from rclpy.context import Context
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from flexaxis_msgs_py import qos, topics
from flexaxis_msgs_py.convert import Goal, PathGoal, Report, goal_to_msg, path_to_msg, reports_from_msg
from flexaxis_msgs_py.moves import MoveStart, move_start_from_report
from flexaxis_msgs_py.stamps import from_ns
from flexaxis_sim.graph.liveness import LATE_S
from flexaxis_sim.graph.peer_watch import PeerWatch

SERVICE_ATTEMPTS = 3
"""Calls of an idempotent service before its silence is an error (a response can be lost while matching)."""


class GoalRejected(ValueError):
    """The planner refused a goal; the text is its reason."""


class GraphClient:
    """Owns one node in its own context; call :meth:`close` (or use ``with``)."""

    def __init__(self, name: str = "flexaxis_client", namespace: str = "", watch: Callable[[], None] | None = None,
                 domain_id: int | None = None) -> None:
        """``domain_id``: the ROS domain of the graph (default: ROS_DOMAIN_ID). Outside the main thread the
        client installs no signal handlers (Python allows them in the main thread only)."""
        from rclpy.signals import SignalHandlerOptions

        self.watch = watch
        self.on_late: Callable[[str], None] | None = None
        """Told (one line) when a watched node is late or was waited for (``flexaxis move`` prints it)."""
        self.context = Context()
        in_main = threading.current_thread() is threading.main_thread()
        rclpy.init(context=self.context, domain_id=domain_id,
                   signal_handler_options=None if in_main else SignalHandlerOptions.NO)
        self.node = Node(name, namespace=namespace, context=self.context)
        self.executor = EventsExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.statuses: list[Report] = []
        self.reports: list[Report] = []
        self.axis_statuses: list[Report] = []
        self.goal_pub = self.node.create_publisher(JointTrajectory, topics.GOAL, qos.GOAL_QOS)
        self._peers: dict[str, PeerWatch] = {}
        self._service_clients: dict[tuple[Any, str], Any] = {}
        for topic, store in (
            (topics.PLANNER_STATUS, self.statuses),
            (topics.MOVE_REPORT, self.reports),
            (topics.AXIS_STATUS, self.axis_statuses),
        ):
            self.node.create_subscription(
                DiagnosticArray, topic, lambda msg, store=store: self._store(store, msg), qos.STATUS_QOS
            )

    def _store(self, store: list[Report], msg: DiagnosticArray) -> None:
        reports = reports_from_msg(msg)
        store.extend(reports)

    def peer_watch(self, *names: str) -> Callable[[], None]:
        """A watch for a graph this client did not start: raises :class:`~flexaxis_sim.graph.liveness.NodeGone`
        once one of ``names`` (planner, monitor), heard before, is gone; a late one is said through
        :attr:`on_late` and waited for (:mod:`~flexaxis_sim.graph.peer_watch`)."""
        watches = [self._peer(name) for name in names]

        def watch() -> None:
            for peer in watches:
                peer()
        return watch

    def spin_until(self, condition: Callable[[], Any], timeout_s: float, extend: Callable[[], float] | None = None) -> Any:
        """Spin until ``condition()`` is truthy (returns it) or the timeout (returns None).

        ``extend()``: seconds added to the timeout as the wait goes (e.g. the time a watched node was late), at
        most ``timeout_s`` once more: a node starved for good ends the wait too, after twice the time-out.
        """
        start = time.monotonic()
        while time.monotonic() < start + timeout_s + (min(extend(), timeout_s) if extend is not None else 0.0):
            value = condition()
            if value:
                return value
            if self.watch is not None:
                self.watch()
            self.executor.spin_once(timeout_sec=0.02)
        if self.watch is not None:
            self.watch()
        return condition() or None

    def wait_for_nodes(self, names: Sequence[str] = ("planner", "axis", "monitor"), timeout_s: float = 20.0,
                       setpoint_consumers: int | None = None, controller_consumers: int = 1,
                       axis_answers: bool | None = None) -> None:
        """Wait until the nodes are on the graph and their streams reach each other.

        The planner's heartbeat says how many subscribers its setpoint publisher has matched,
        the axis's status how many its encoder and load publishers have (the monitor records
        both), so a node still starting or not yet discovered is never taken for one that is up.
        With ros2_control outputs and input, the planner's controller publishers must reach the axis
        and the axis's ``joint_states`` the monitor (its ``feedback_topic``) too.
        ``setpoint_consumers``: how many of them read ``flexaxis/setpoint`` (default: all but the planner;
        fewer when the axis takes a ros2_control input).
        ``controller_consumers``: how many subscriptions each of the planner's ros2_control publishers must
        have matched (the axis taking that input, and the monitor, which records every topic it discovers):
        the one-shot joint_trajectory message is lost to a subscriber its publisher has not matched yet.
        ``axis_answers``: a realtime planner must have heard an encoder answer (its heartbeat's ``axis_heard``;
        default: when the axis is started and reads ``flexaxis/setpoint``). A matched publisher is not yet a
        delivered message: on a busy host a goal sent on the match alone was streamed to an axis that never
        answered. A lockstep planner sends nothing at rest and waits for each answer in a move: nothing to hear.
        """
        consumers = len([n for n in names if n != "planner"]) if setpoint_consumers is None else setpoint_consumers
        answers = ("axis" in names and setpoint_consumers is None) if axis_answers is None else axis_answers

        def axis_ready() -> bool:
            if "axis" not in names:
                return True
            if not self.axis_statuses:
                return False
            needed = 1 if "monitor" in names else 0
            values = self.axis_statuses[-1].values
            keys = ("encoder_subscribers", "load_subscribers") + (("joint_states_subscribers",) if "joint_states_subscribers" in values else ())
            return all(int(values.get(key, 0)) >= needed for key in keys)

        def ready() -> bool:
            if not set(names) <= set(self.node.get_node_names()) or not axis_ready():
                return False
            if "planner" not in names:
                return True
            beats = [r for r in self.statuses if r.values.get("event") == "heartbeat"]
            if not beats or int(beats[-1].values["setpoint_subscribers"]) < consumers or self.goal_pub.get_subscription_count() == 0:
                return False
            if answers and beats[-1].values.get("pacing") == "realtime" and beats[-1].values.get("axis_heard") != "true":
                return False
            return "axis" not in names or int(beats[-1].values.get("controller_subscribers", controller_consumers)) >= controller_consumers

        start = time.monotonic()
        said: list[str] = []

        def ready_or_say() -> bool:
            if ready():
                return True
            if not said and time.monotonic() - start >= LATE_S:
                seen = set(self.node.get_node_names())
                absent = [n for n in names if n not in seen]
                what = f"not on the graph after {LATE_S:g} s" if absent else f"not ready after {LATE_S:g} s"
                said.extend(absent or names)
                for name in said:
                    self._late(f"node {name} is late: {what}; waiting up to {timeout_s:g} s")
            return False

        if not self.spin_until(ready_or_say, timeout_s):
            raise TimeoutError(f"nodes {list(names)} not ready after {timeout_s:.1f} s; seen {self.node.get_node_names()}")
        for name in said:
            self._late(f"node {name} was late: ready after {time.monotonic() - start:.1f} s")

    def _peer(self, name: str) -> PeerWatch:
        """The one watch of ``name`` (made on first use: each watch is a subscription of its own)."""
        if name not in self._peers:
            self._peers[name] = PeerWatch(self.node, name, on_late=self._late)
        return self._peers[name]

    def _late(self, text: str) -> None:
        if self.on_late is not None:
            self.on_late(text)

    def late_s(self) -> float:
        """Seconds the watched nodes were late so far (summed over them)."""
        now = time.monotonic()
        return sum(peer.liveness.late_so_far_s(now) for peer in self._peers.values())

    def lateness(self) -> list[str]:
        """One line per watched node that was late: how often and by how much at worst."""
        now = time.monotonic()
        lines = []
        for name, peer in self._peers.items():
            live = peer.liveness
            worst = max(live.worst_late_s, live.silent_s(now) if live.silent_s(now) >= live.late_s else 0.0)
            if worst > 0:
                lines.append(f"node {name} was late {max(live.late_times, 1)} time(s), by up to {worst:.1f} s without a "
                             "heartbeat, and was waited for")
        return lines

    def wait_heard(self, names: Sequence[str], timeout_s: float) -> None:
        """Wait until each of ``names`` (planner, monitor) was heard on its lively status topic: a peer never
        heard is never judged (:mod:`~flexaxis_sim.graph.liveness`), so one killed before would go unnoticed."""
        watches = [self._peer(name) for name in names]
        start = time.monotonic()
        said: set[str] = set()

        def heard() -> bool:
            for name, w in zip(names, watches):
                if not w.heard and name not in said and time.monotonic() - start >= LATE_S:
                    said.add(name)
                    self._late(f"node {name} is late: no heartbeat yet after {LATE_S:g} s; waiting up to {timeout_s:g} s")
            return all(w.heard for w in watches)

        if not self.spin_until(heard, timeout_s):
            missing = [name for name, w in zip(names, watches) if not w.heard]
            raise TimeoutError(f"no heartbeat from {', '.join(missing)} within {timeout_s:g} s: is it running?")
        for name in said:
            self._late(f"node {name} was late: its first heartbeat came after {time.monotonic() - start:.1f} s")

    def set_parameters(self, node_name: str, values: Mapping[str, Any], timeout_s: float = 5.0) -> list[tuple[bool, str]]:
        """Set parameters of a node; returns (successful, reason) per parameter."""
        request = SetParameters.Request()
        request.parameters = [Parameter(k, value=v).to_parameter_msg() for k, v in values.items()]
        response = self._call(SetParameters, f"/{node_name}/set_parameters", request, timeout_s)
        return [(r.successful, r.reason) for r in response.results]

    def reset_axis(self, timeout_s: float = 5.0) -> None:
        """The axis at rest at its last setpoint (``/axis/reset``); RuntimeError with its reason if it refuses."""
        response = self._call(Trigger, "/axis/reset", Trigger.Request(), timeout_s)
        if not response.success:
            raise RuntimeError(f"/axis/reset refused: {response.message}")

    def _call(self, service_type: Any, name: str, request: Any, timeout_s: float) -> Any:
        """Call an idempotent service: up to SERVICE_ATTEMPTS times, ``timeout_s`` each, watching the nodes.

        One client per service for the client's life: a client made for each call may lose its first
        response while the server has not yet matched the client's response reader (seen beside CPU
        hogs: "set_parameters did not answer"); a call is repeated if its response does not come.
        """
        key = (service_type, name)
        if key not in self._service_clients:
            self._service_clients[key] = self.node.create_client(service_type, name)
        client = self._service_clients[key]
        if not self._wait_for_service(client, timeout_s):
            raise TimeoutError(f"{name} not available")
        for _ in range(SERVICE_ATTEMPTS):
            future = client.call_async(request)
            if self.spin_until(future.done, timeout_s):
                return future.result()
            client.remove_pending_request(future)
        raise TimeoutError(f"{name} did not answer in {SERVICE_ATTEMPTS} calls of {timeout_s:g} s")

    def _wait_for_service(self, client: Any, timeout_s: float) -> bool:
        """wait_for_service in short slices, watching the nodes between them."""
        return bool(self.spin_until(lambda: client.wait_for_service(timeout_sec=0.05), timeout_s))

    def send_goal(self, joints: Sequence[str], targets: Sequence[float], timeout_s: float = 10.0) -> MoveStart:
        """Publish a point goal; returns the move the planner started, or raises GoalRejected."""
        return self.send_trajectory(goal_to_msg(Goal(tuple(joints), np.asarray(targets, dtype=float))), timeout_s)

    def send_path(self, path: PathGoal, timeout_s: float = 10.0) -> MoveStart:
        """Publish a timed path; returns the move the planner started, or raises GoalRejected."""
        return self.send_trajectory(path_to_msg(path), timeout_s)

    def send_trajectory(self, msg: JointTrajectory, timeout_s: float = 10.0) -> MoveStart:
        """Publish any goal message (stamped now); the move the planner started, or GoalRejected with its reason."""
        stamp = time.time_ns()  # the planner echoes it as goal_stamp_ns
        msg.header.stamp = from_ns(stamp)
        self.goal_pub.publish(msg)

        def answer() -> MoveStart | Report | None:
            for report in self.statuses:
                if report.values.get("goal_stamp_ns") != str(stamp):
                    continue
                move = move_start_from_report(report)
                if move is not None:
                    return move
                if report.values.get("event") == "goal_rejected":
                    return report
            return None

        result = self.spin_until(answer, timeout_s, extend=self.late_s)
        if result is None:
            raise TimeoutError(f"the planner did not answer the goal within {timeout_s:.1f} s")
        if isinstance(result, Report):
            raise GoalRejected(str(result.values.get("reason", result.message)))
        return result

    def wait_report(self, move: MoveStart, timeout_s: float = 60.0) -> list[Report]:
        """The move reports (one per joint) of ``move``."""
        key = (str(move.move_id), str(move.start_ns))

        def found() -> list[Report]:
            return [r for r in self.reports if (r.values.get("move_id"), r.values.get("start_stamp_ns")) == key]

        result = self.spin_until(found, timeout_s, extend=self.late_s)
        if not result:
            late = min(self.late_s(), timeout_s)
            more = f" (and {late:.1f} s while a watched node was late)" if late > 0 else ""
            raise TimeoutError(f"no move report for move {move.move_id} within {timeout_s:.1f} s{more}")
        return result

    def close(self) -> None:
        """Stop the executor, then destroy the node: its entities (and their event handlers) are taken out
        of the executor first, so that none is still in use when it is destroyed."""
        self.executor.remove_node(self.node)
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    def __enter__(self) -> GraphClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
