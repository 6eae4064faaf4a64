"""What every graph of the demo shares: lockstep pacing with a deep window, its processes, its parameters."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from flexaxis_sim.graph.client import GraphClient
from flexaxis_sim.graph.launcher import Graph, default_params_file

LOCKSTEP_WINDOW = 1000
"""Setpoints the demo's planners send ahead of the encoder (lockstep): deep enough that the three processes
work side by side instead of waiting on each other's answers; the stream, and so every result, is the same."""


def part_graph(overrides: Sequence[str], run_dir: Path, name: str, domain_id: int | None,
               node_args: dict[str, Sequence[str]] | None = None) -> Graph:
    """A demo part's graph: its processes in ROS domain ``domain_id`` (None: the caller's), logs in ``run_dir/logs-<name>``;
    ``overrides`` for every node, ``node_args`` for one node each."""
    env = None if domain_id is None else {**os.environ, "ROS_DOMAIN_ID": str(domain_id)}
    return Graph(params_file=default_params_file(), ros_args=list(overrides), node_args=dict(node_args or {}),
                 log_dir=run_dir / f"logs-{name}", env=env)


def lockstep_overrides(joints: Sequence[str], bag_dir: Path, settle_s: float) -> list[str]:
    """The overrides every demo graph shares: lockstep pacing, the joints, where the monitor records, the window."""
    return ["-p", "pacing:=lockstep", "-p", f"lockstep_window:={LOCKSTEP_WINDOW}", "-p", f"joints:={list(joints)}",
            "-p", f"output_dir:={bag_dir.parent}", "-p", f"bag_name:={bag_dir.name}",
            "-p", f"settle_s:={settle_s}", "-p", f"lockstep_hold_s:={settle_s + 0.5}"]


def set_parameters(client: GraphClient, node: str, values: dict[str, Any]) -> None:
    """Set a node's parameters; RuntimeError names the first one refused and why."""
    for (ok, reason), name in zip(client.set_parameters(node, values), values):
        if not ok:
            raise RuntimeError(f"{node} refused {name}={values[name]!r}: {reason}")


def save_panel_figure(fig: Any, axes: Any, title: str, path: Path) -> Path:
    """A demo part's figure out: shared y label, the first panel's legend below the panels (over no data), title, PNG."""
    import matplotlib.pyplot as plt

    axes[0][0].set_ylabel("residual vibration after T_f (mm)")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=2, fontsize=8, frameon=False)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0.12, 1, 1))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
