"""A realtime move report waits for its planner's move_finished (the late ticks it carries).

The planner's statuses are reliable: one lost on the way comes again at the writer's next heartbeat (3 s in
Fast DDS), after the move's window may have closed. On the last CI run a report went out without the late
ticks of its move. The monitor core now holds the report until the move_finished is taken, a later planner
status says the planner stands still (statuses come in order: the move_finished, sent before, cannot come any
more), or REPORT_HOLD_NS have passed.
"""

from __future__ import annotations

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.serialization import deserialize_message, serialize_message

from flexaxis_msgs_py.convert import Report, reports_from_msg, reports_to_msg
from flexaxis_msgs_py.moves import MOVE_FINISHED, PLANNER_STATUS_NAME, MoveStart
from flexaxis_sim.measure.monitor_core import REPORT_HOLD_NS, MonitorCore, MonitorSettings
from flexaxis_sim.measure.move_tracker import MoveResult

S = 1_000_000_000


def started(move_id: int) -> MoveStart:
    return MoveStart(move_id, "zv", move_id * 10 * S, 0.5, ("x",), np.full(1, 0.5), "", 9.8, 0.0132,
                     extra={k: "2.0" for k in ("max_velocity", "max_acceleration")})


def status(**values: str) -> Report:
    return Report(PLANNER_STATUS_NAME, "status", "ok", "", values)


def finished(move_id: int, late: int, moving: str = "false") -> Report:
    return status(event=MOVE_FINISHED, finished_move_id=str(move_id), late_ticks=str(late), stalled_ticks="0",
                  worst_lateness_s="0.001", moving=moving, move_id=str(move_id))


def result(move: MoveStart) -> MoveResult:
    return MoveResult(move, "x", {"move_id": move.move_id, "residual_vibration_m": 1e-6, "settled": True,
                                  "cycle_time_s": 0.6})


class Planner:
    """Feeds a core the planner's statuses as the node does (bytes, decoded by the core's caller)."""

    def __init__(self, pacing: str = "realtime") -> None:
        self.core = MonitorCore(MonitorSettings(joints=("x",), pacing=pacing))

    def send(self, *reports: Report) -> None:
        data = serialize_message(reports_to_msg(list(reports), 0))
        self.core.planner_status(data, lambda raw: reports_from_msg(deserialize_message(raw, DiagnosticArray)))


def test_a_report_waits_for_its_late_move_finished_and_carries_its_late_ticks():
    planner = Planner()
    move = started(1)
    planner.send(move.to_report())
    assert planner.core.reports([result(move)], now_ns=0) == []  # the move_finished has not come
    assert planner.core.holding
    assert planner.core.reports([], now_ns=REPORT_HOLD_NS - 1) == []
    planner.send(finished(1, late=7))  # resent by the writer, after the window closed
    (report,) = planner.core.reports([], now_ns=REPORT_HOLD_NS - 1)
    assert report.values["late_ticks"] == "7" and report.values["worst_lateness_s"] == "0.001"
    assert not planner.core.holding and planner.core.events.counts["finished_other_move"] == 0


def test_a_later_status_of_a_planner_standing_still_releases_the_report_at_once():
    planner = Planner()
    move = started(3)
    planner.send(status(event="heartbeat", moving="false", move_id="3"))  # before the move: says nothing of it
    planner.send(move.to_report())
    assert planner.core.reports([result(move)], now_ns=0) == []
    planner.send(status(event="heartbeat", moving="true", move_id="3"))
    assert planner.core.reports([], now_ns=1) == []
    planner.send(status(event="heartbeat", moving="false", move_id="3"))  # after it: its move_finished was lost
    (report,) = planner.core.reports([], now_ns=2)
    assert report.values["move_id"] == 3 and "late_ticks" not in report.values


def test_without_any_word_from_the_planner_the_reports_go_out_after_the_hold_in_order():
    planner = Planner()
    moves = [started(1), started(2)]
    planner.send(moves[0].to_report())
    assert planner.core.reports([result(moves[0])], now_ns=0) == []
    planner.send(moves[1].to_report())
    planner.send(finished(2, late=0, moving="true"))  # as when a third move preempts it
    # move 2 is complete, but does not overtake move 1
    assert planner.core.reports([result(moves[1])], now_ns=S) == []
    due = planner.core.reports([], now_ns=REPORT_HOLD_NS)
    assert [r.values["move_id"] for r in due] == [1, 2]
    assert "late_ticks" not in due[0].values and due[1].values["late_ticks"] == "0"


def test_a_preempted_moves_move_finished_after_the_next_move_started_is_taken():
    planner = Planner()
    first, second = started(4), started(5)
    planner.send(first.to_report())
    planner.send(second.to_report())  # the preemption is announced before the old move is finished
    assert planner.core.reports([result(first)], now_ns=0) == []
    planner.send(finished(4, late=2, moving="true"))
    (report,) = planner.core.reports([], now_ns=1)
    assert report.values["move_id"] == 4 and report.values["late_ticks"] == "2"
    planner.send(finished(4, late=99))  # a second one, forged or repeated, is refused
    assert planner.core.events.counts["finished_other_move"] == 1  # move 4 is no longer awaited


def test_the_end_of_the_run_sends_what_is_held_and_lockstep_never_holds():
    planner = Planner()
    move = started(1)
    planner.send(move.to_report())
    assert planner.core.reports([result(move)], now_ns=0) == []
    assert len(planner.core.reports([], now_ns=1, flush=True)) == 1
    lockstep = Planner("lockstep")
    lockstep.send(move.to_report())
    (report,) = lockstep.core.reports([result(move)], now_ns=0)
    assert "late_ticks" not in report.values
