"""Planner on one host, axis and monitor on another: DDS across a veth pair between two namespaces.

Both namespaces are made by the test (:mod:`hosts_apart`), discovery is SUBNET (not LOCALHOST) and
Fast-DDS uses UDP only, so every setpoint crosses the pair. 10 s of the 1 kHz stream in lockstep
pacing (reliable, the monitor's back-pressure crossing the pair too): the axis loses no setpoint and
every move is reported. (Realtime pacing on this 2-core machine under load fell more than the 1 s
writer history behind and lost setpoints: a loaded host, not the network; see the README.) Skipped with its reason where namespaces
are not allowed; the namespaces go even when the test fails.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hosts_apart import namespaces_unavailable, network_environment, two_hosts

from flexaxis_msgs_py import topics
from flexaxis_sim.bag.messages import deserialize_reports
from flexaxis_sim.bag.reader import open_bag
from flexaxis_sim.graph.launcher import Graph
from flexaxis_sim.testing import params_file, test_domain

pytestmark = pytest.mark.graph

RUN_S = 10.0
TARGETS = (0.4, 0.0, 0.3, 0.0)
DISCOVERY_S = 20.0
"""How long the planner may take to discover the axis across the pair."""


def test_planner_and_drive_on_two_hosts(tmp_path: Path, request: pytest.FixtureRequest) -> None:
    reason = namespaces_unavailable()
    if reason:
        pytest.skip(reason)
    env = network_environment(test_domain(request.config))
    params = params_file(tmp_path, {"/**": {"pacing": "lockstep"}, "planner": {"law": "zv"},
                                    "monitor": {"output_dir": str(tmp_path / "runs"), "bag_name": "bag", "settle_s": 1.0}})
    flexaxis = str(Path(sys.executable).parent / "flexaxis")
    with two_hosts() as (industrial_pc, drive_host):
        drive = Graph(params_file=params, nodes=("axis", "monitor"), env=env, log_dir=tmp_path / "logs",
                      command_prefix=drive_host.command([]))
        planner = Graph(params_file=params, nodes=("planner",), env=env, log_dir=tmp_path / "logs",
                        command_prefix=industrial_pc.command([]))
        try:
            drive.start()
            planner.start()
            before = drive_host.counters()
            started = time.monotonic()
            moves = []
            discovered_by = time.monotonic() + DISCOVERY_S
            for target in TARGETS:  # the client runs on the drive's host, as an operator panel would
                while True:
                    out = subprocess.run(drive_host.command([flexaxis, "move", str(target), "--joints", "x", "--json",
                                                             "--timeout", "30"]),
                                         env=env, capture_output=True, text=True, timeout=60)
                    drive.check_alive()
                    planner.check_alive()
                    # until discovery has crossed the pair the lockstep planner refuses: no axis yet
                    if "no axis subscribes" not in out.stderr or time.monotonic() > discovered_by:
                        break
                    time.sleep(0.5)
                assert out.returncode == 0, out.stderr[-2000:]
                moves.append(json.loads(out.stdout))
            time.sleep(max(0.0, RUN_S - (time.monotonic() - started)))  # idle: holding ticks at the servo rate
            crossed = drive_host.counters()["rx"] - before["rx"]
        finally:
            planner.stop()
            drive.stop()
    assert len(moves) == len(TARGETS)
    assert crossed > RUN_S * 1000 * 100, f"only {crossed} bytes crossed the pair"  # ≥ 100 B per setpoint
    reports = [r for m in open_bag(tmp_path / "runs" / "bag").messages([f"/{topics.AXIS_STATUS}"])
               for r in deserialize_reports(m.data, "diagnostic_msgs/msg/DiagnosticArray")]
    last = reports[-1].values
    assert int(last["received"]) >= RUN_S * 1000 and int(last["lost"]) == 0, last
    move_reports = [r for m in open_bag(tmp_path / "runs" / "bag").messages([f"/{topics.MOVE_REPORT}"])
                    for r in deserialize_reports(m.data, "diagnostic_msgs/msg/DiagnosticArray")]
    assert {r.values["move_id"] for r in move_reports} >= {str(i) for i in range(1, len(TARGETS) + 1)}
