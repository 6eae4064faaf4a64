"""A pytest plugin for integration tests against the flexaxis nodes (entry point ``flexaxis``).

The fixture ``flexaxis_graph`` is a factory: ``flexaxis_graph(overrides, nodes=...)`` starts planner,
axis and monitor (or the named subset) as processes with the shipped parameter file plus per-node
overrides, in a ROS domain of their own, waits until their streams reach each other, and returns a
:class:`RunningGraph`: send goals, wait for move reports, set parameters, read the recording. Every
graph it started is stopped at teardown, whether the test passed or not.

The domain is ``--flexaxis-domain`` or ``FLEXAXIS_TEST_DOMAIN``, else one derived from the process id
(100..199, clear of the usual 0); discovery stays on this host (``ROS_AUTOMATIC_DISCOVERY_RANGE``
LOCALHOST) unless the environment says otherwise.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pytest
import yaml

from flexaxis_sim.bag.reader import BagMessage, open_bag
from flexaxis_sim.graph.launcher import Graph, default_params_file, dump_params

if TYPE_CHECKING:  # rclpy only once a graph starts, not when pytest loads the plugin
    from flexaxis_msgs_py.convert import Report
    from flexaxis_msgs_py.moves import MoveStart
    from flexaxis_sim.graph.client import GraphClient

NODES = ("axis", "planner", "monitor")
START_TIMEOUT_S = 30.0


def params_file(directory: Path, overrides: Mapping[str, Mapping[str, Any]]) -> Path:
    """The shipped parameter file with per-node overrides, written to ``directory``."""
    data = yaml.safe_load(default_params_file().read_text())
    for node, values in overrides.items():
        data.setdefault(node, {"ros__parameters": {}})["ros__parameters"].update(values)
    path = directory / "params.yaml"
    path.write_text(dump_params(data))  # strings rcl would take for booleans or numbers quoted
    return path


def controller_consumers(overrides: Mapping[str, Mapping[str, Any]], nodes: Sequence[str]) -> int:
    """Subscriptions the least-read ros2_control output of the planner has once the graph is up.

    The monitor records every topic it discovers; the axis reads the output its ``input`` names. 1 without one.
    """
    outputs = [o for o in overrides.get("planner", {}).get("outputs", ["flexaxis"]) if o != "flexaxis"]
    axis_input = overrides.get("axis", {}).get("input", "flexaxis") if "axis" in nodes else None
    if not outputs:
        return 1
    return max(1, min(("monitor" in nodes) + (output == axis_input) for output in outputs))


def test_domain(config: pytest.Config) -> int:
    """The ROS domain of this test session (option, environment, or from the process id)."""
    chosen = config.getoption("flexaxis_domain") or os.environ.get("FLEXAXIS_TEST_DOMAIN")
    return int(chosen) if chosen not in (None, "") else 100 + os.getpid() % 100


test_domain.__test__ = False  # not a test, whatever pytest's name rules say


@dataclass
class RunningGraph:
    """Started nodes and a client node talking to them."""

    graph: Graph
    client: GraphClient
    nodes: tuple[str, ...]
    bag_path: Path
    joints: tuple[str, ...]
    stopped: bool = False

    def move(self, targets: Sequence[float], joints: Sequence[str] | None = None, timeout_s: float = 10.0) -> MoveStart:
        """Send a goal; the move the planner started (GoalRejected with its reason otherwise)."""
        return self.client.send_goal(tuple(joints or self.joints), targets, timeout_s=timeout_s)

    def wait_report(self, move: MoveStart, timeout_s: float = 60.0) -> list[Report]:
        """The monitor's reports of ``move``, one per joint."""
        return self.client.wait_report(move, timeout_s=timeout_s)

    def set_parameters(self, node: str, values: Mapping[str, Any]) -> list[tuple[bool, str]]:
        """Set parameters of a node; (successful, reason) per parameter."""
        return self.client.set_parameters(node, values)

    def spin(self, seconds: float) -> None:
        """Let the client receive for ``seconds``."""
        self.client.spin_until(lambda: False, seconds)

    def stop(self) -> dict[str, int]:
        """Stop the nodes (the monitor last, finishing its bag); their exit codes. Idempotent."""
        if not self.stopped:
            self.stopped = True
            self.client.close()
        return self.graph.stop()

    def recording(self, topics: Sequence[str] | None = None) -> list[BagMessage]:
        """What the monitor recorded (stops the graph first so the bag is finished)."""
        self.stop()
        return list(open_bag(self.bag_path).messages(topics))


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--flexaxis-domain", dest="flexaxis_domain", default=None,
                     help="ROS_DOMAIN_ID of the graphs the flexaxis_graph fixture starts")


@pytest.fixture
def flexaxis_graph(tmp_path: Path, request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> Iterator[Any]:
    """flexaxis_graph(overrides=None, nodes=NODES, graph_class=Graph) -> RunningGraph; everything stopped at teardown."""
    monkeypatch.setenv("ROS_DOMAIN_ID", str(test_domain(request.config)))
    if not os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE"):
        monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    started: list[RunningGraph] = []

    def start(overrides: Mapping[str, Mapping[str, Any]] | None = None, nodes: Sequence[str] = NODES,
              graph_class: type[Graph] = Graph) -> RunningGraph:
        index = len(started)
        directory = tmp_path / (f"graph{index}" if index else "")
        directory.mkdir(parents=True, exist_ok=True)
        overrides = {name: dict(values) for name, values in (overrides or {}).items()}
        bag_name = f"bag{index}" if index else "bag"  # every graph's bag under tmp_path/runs
        overrides["monitor"] = {"output_dir": str(tmp_path / "runs"), "bag_name": bag_name, **overrides.get("monitor", {})}
        monitor = overrides["monitor"]
        graph = graph_class(params_file=params_file(directory, overrides), nodes=tuple(nodes), log_dir=directory / "logs")
        from flexaxis_sim.graph.client import GraphClient

        running = None
        try:
            graph.start()
            client = GraphClient("flexaxis_test_client", watch=graph.check_alive)
            joints = tuple(overrides.get("planner", {}).get("joints", ("x",)))
            running = RunningGraph(graph, client, tuple(nodes), Path(monitor["output_dir"]) / monitor["bag_name"], joints)
            started.append(running)
            axis_streams = "axis" in nodes and overrides.get("axis", {}).get("input", "flexaxis") == "flexaxis"
            reads_setpoints = ("monitor" in nodes) + axis_streams
            client.wait_for_nodes(tuple(nodes), timeout_s=START_TIMEOUT_S, setpoint_consumers=reads_setpoints,
                                  controller_consumers=controller_consumers(overrides, nodes), axis_answers=axis_streams)
        except TimeoutError:
            graph.check_alive()  # a node that died says why
            raise
        except BaseException:
            if running is None:
                graph.stop()
            raise
        return running

    yield start
    for running in started:
        try:
            running.stop()
        finally:
            running.graph.stop()
