"""Fixtures for graph tests: real node processes over real DDS, and a client node."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import pytest
import yaml

from flexaxis_sim.graph.client import GraphClient
from flexaxis_sim.graph.launcher import Graph, default_params_file

pytestmark = pytest.mark.graph


def params_file(tmp_path: Path, overrides: Mapping[str, Mapping[str, Any]]) -> Path:
    """The shipped parameter file with per-node overrides, written to tmp_path."""
    data = yaml.safe_load(default_params_file().read_text())
    for node, values in overrides.items():
        data.setdefault(node, {"ros__parameters": {}})["ros__parameters"].update(values)
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture
def start_graph(tmp_path: Path) -> Iterator[Any]:
    """start_graph(overrides, nodes=...) -> (Graph, GraphClient); stopped at teardown."""
    started: list[tuple[Graph, GraphClient]] = []

    def start(overrides: Mapping[str, Mapping[str, Any]] | None = None, nodes=("axis", "planner", "monitor")):
        overrides = {"monitor": {"output_dir": str(tmp_path / "runs"), "bag_name": "bag"}, **(overrides or {})}
        if "monitor" in overrides and "output_dir" not in overrides["monitor"]:
            overrides["monitor"] = {"output_dir": str(tmp_path / "runs"), "bag_name": "bag", **overrides["monitor"]}
        graph = Graph(params_file=params_file(tmp_path, overrides), nodes=nodes, log_dir=tmp_path / "logs").start()
        client = GraphClient("test_client", watch=graph.check_alive)  # a node that dies fails the wait at once
        started.append((graph, client))
        try:
            client.wait_for_nodes(nodes, timeout_s=30.0)
        except TimeoutError:
            graph.check_alive()
            raise
        return graph, client

    yield start
    for graph, client in started:
        client.close()
        graph.stop()


@pytest.fixture
def bag_path(tmp_path: Path) -> Path:
    return tmp_path / "runs" / "bag"
