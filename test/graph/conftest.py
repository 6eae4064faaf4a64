"""Fixtures for graph tests: real node processes over real DDS, started by the users' plugin."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from flexaxis_sim.graph.launcher import Graph

pytestmark = pytest.mark.graph


@pytest.fixture
def start_graph(flexaxis_graph: Any) -> Any:
    """start_graph(overrides, nodes=..., graph_class=Graph) -> (Graph, GraphClient), from :mod:`flexaxis_sim.testing`."""

    def start(overrides=None, nodes=("axis", "planner", "monitor"), graph_class: type[Graph] = Graph):
        running = flexaxis_graph(overrides, nodes, graph_class=graph_class)
        return running.graph, running.client

    return start


@pytest.fixture
def bag_path(tmp_path: Path) -> Path:
    return tmp_path / "runs" / "bag"
