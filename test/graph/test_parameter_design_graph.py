"""A parameter change whose design takes time (law si: a second or more) never holds the servo ticks for it in
realtime pacing: the change is checked on set by the rules that take no time, designed in a worker and applied
from the next move; a goal from rest sent while it is designed waits for it. Judged on what the planner reports
(its worst tick lateness in the heartbeat, the design's duration in ``parameters_applied``), not on timings
measured here."""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.graph

HELD_FRACTION = 0.5
"""The worst tick lateness around the changes stays under this fraction of the shortest design. A design on the
tick path holds the ticks for all of it (the planner's worst lateness then exceeds the design time, 0.6-1 s in
the issue, 1.1-4 s on this machine); in the worker the design only shares the interpreter with the ticks (HiGHS
and numpy hold it in long calls: ticks late by 0.2-0.75 s measured on 2 loaded cores, the design then 6-7 s)."""


def beats(client) -> list:
    return [r for r in client.statuses if r.values.get("event") == "heartbeat"]


def events(client, event: str, since: int) -> list:
    return [r for r in client.statuses[since:] if r.values.get("event") == event]


def heartbeat_after(client, since: int):
    """The first heartbeat published after status ``since``."""
    assert client.spin_until(lambda: any(r.values.get("event") == "heartbeat" for r in client.statuses[since:]), 10.0)
    return next(r for r in client.statuses[since:] if r.values.get("event") == "heartbeat")


def test_an_si_design_mid_run_stalls_no_tick_and_applies_from_the_next_move(start_graph):
    _, client = start_graph(nodes=("axis", "planner"))  # the shipped pacing: realtime
    before = heartbeat_after(client, len(client.statuses))
    jerk = client.send_goal(["x"], [0.5])
    mark = len(client.statuses)
    ((ok, reason),) = client.set_parameters("planner", {"law": "si"})  # mid-move: designed while it runs
    assert ok, reason
    assert client.spin_until(lambda: events(client, "parameters_applied", mark), 60.0), "the SI law was never applied"
    assert jerk.law == "jerk" and not events(client, "parameter_rejected", mark)
    si = client.send_goal(["x"], [0.1], timeout_s=30.0)
    assert si.law == "si"
    assert client.spin_until(lambda: any(r.values.get("finished_move_id") == str(si.move_id)
                                         for r in events(client, "move_finished", mark)), 30.0)
    mark = len(client.statuses)
    ((ok, reason),) = client.set_parameters("planner", {"insensitivity": 0.35})  # idle: a new SI design
    assert ok, reason
    wider = client.send_goal(["x"], [0.6], timeout_s=30.0)  # sent while designed: it waits for the design
    assert wider.law == "si" and events(client, "parameters_applied", mark)
    applied = client.statuses.index(events(client, "parameters_applied", mark)[0])
    started = next(i for i, r in enumerate(client.statuses) if r.values.get("event") == "move_started"
                   and r.values.get("move_id") == str(wider.move_id))
    assert applied < started, "the goal sent during the design began before the design was applied"
    assert client.spin_until(lambda: any(r.values.get("finished_move_id") == str(wider.move_id)
                                         for r in events(client, "move_finished", mark)), 30.0)
    after = heartbeat_after(client, len(client.statuses))
    added = {key: int(after.values[key]) - int(before.values[key]) for key in ("stalled_ticks", "late_ticks")}
    designs = [float(r.values["design_s"]) for r in client.statuses if r.values.get("event") == "parameters_applied"]
    worst, worst_before = float(after.values["worst_lateness_s"]), float(before.values["worst_lateness_s"])
    print(f"ticks added over the two SI designs ({designs} s) and three moves: {added}; worst lateness "
          f"{worst * 1e3:.1f} ms (before: {worst_before * 1e3:.1f} ms)")
    assert len(designs) == 2 and worst <= max(worst_before, HELD_FRACTION * min(designs)), (worst, designs)
