"""Issue 22, item 5: the monitor trusts only its planner. Its events are checked before any work: size (before
decoding), publisher, joints, and a move_finished only for the move being measured, once.

On main a 3-joint fake on a 1-joint graph raised an IndexError (and the next real move got no report), a
20 000-joint fake stalled the monitor 54 s, and a fake move_finished replaced the real late-tick counts."""

from __future__ import annotations

import numpy as np
import pytest
from dds_matching import wait_publishers
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.serialization import serialize_message

from flexaxis_msgs_py import topics
from flexaxis_msgs_py.convert import Report, reports_to_msg
from flexaxis_msgs_py.moves import MOVE_FINISHED, PLANNER_STATUS_NAME, MoveStart
from flexaxis_msgs_py.trust import Endpoint
from flexaxis_sim.measure.planner_events import EVENT_BYTES_PER_JOINT, PlannerEventGate, max_event_bytes

PLANNER = [Endpoint("planner", "/", (1,) * 16)]


def started(move_id: int = 1, joints=("x",), start_ns: int = 10**9, modes: int = 2) -> MoveStart:
    n = len(joints)
    return MoveStart(move_id, "zv", start_ns, 0.5, tuple(joints), np.full(n, 0.5), "",
                     9.8, 0.0132, extra={k: ",".join(["2.0"] * n) for k in ("max_velocity", "max_acceleration")},
                     joint_tunings=tuple(tuple((9.8 + k, 0.0132) for k in range(modes)) for _ in joints))


def finished(move_id: int, late: int = 0) -> Report:
    return Report(PLANNER_STATUS_NAME, "finished", "ok", "", {"event": MOVE_FINISHED, "finished_move_id": str(move_id),
                                                              "late_ticks": str(late), "stalled_ticks": "0",
                                                              "worst_lateness_s": "0.0"})


def wire(*reports: Report) -> bytes:
    return serialize_message(reports_to_msg(list(reports), 0))


def test_the_cap_holds_every_real_planner_status_with_room_and_no_20000_joint_fake():
    # a real move_started of 64-character joint names with 5 modes each stays under the per-joint allowance
    names = [("j%02d" % k).ljust(64, "_") for k in range(8)]
    real = len(wire(started(joints=names, modes=5).to_report()))
    assert real < max_event_bytes(len(names)) / 2, real
    per_joint = (len(wire(started(joints=names, modes=5).to_report())) - len(wire(started(joints=names[:1], modes=5).to_report()))) / 7
    assert per_joint < EVENT_BYTES_PER_JOINT / 2, per_joint
    fake = len(wire(started(joints=[f"joint{k}" for k in range(20_000)]).to_report()))
    assert fake > 100 * max_event_bytes(1)


def reason(refusal: tuple[str, str] | None) -> str:
    assert refusal is not None
    return refusal[1]


def test_a_move_started_of_other_joints_is_refused_and_the_setpoints_name_them():
    gate = PlannerEventGate()
    assert "before the monitor knows its joints" in reason(gate.start_refusal(started()))
    gate.saw_joints(("x",))
    gate.saw_joints(("a", "b"))  # the first stream seen names them
    assert gate.start_refusal(started()) is None
    assert "the monitor measures ['x']" in reason(gate.start_refusal(started(joints=("x", "y", "z"))))
    assert "the monitor measures ['x']" in reason(gate.start_refusal(started(joints=("y",))))
    assert PlannerEventGate(["y", "x"]).start_refusal(started(joints=("x", "y"))) is not None  # order counts


def test_a_move_started_must_start_on_a_tick_of_the_setpoint_stream():
    gate, period = PlannerEventGate(["x"]), 1_000_000
    last = 1_798_000_000_123_000_000  # the stream's grid is the planner's, any phase
    # any whole number of ticks away: a monitor stopped for a minute takes a real move long after its last setpoint
    for ticks in (0, 1, -1, 250, -3000, 60_000, 10**7):
        assert gate.start_refusal(started(start_ns=last + ticks * period), last, period) is None, ticks
    for offset in (1, period // 2, period - 1, 7 * period + 40_123):  # the soak's fake: the wall clock's ns
        code, text = gate.start_refusal(started(start_ns=last + offset), last, period)
        assert code == "off_stream" and "off the setpoint stream's 1000000 ns grid" in text
    assert gate.start_refusal(started(start_ns=last + 3), None, period) is None  # no stream yet: not judged


def test_a_move_finished_counts_once_and_only_for_the_move_being_measured():
    gate = PlannerEventGate(["x"])
    move = started(move_id=4)
    assert gate.finished_refusal({"finished_move_id": "4"}, [])[0] == "finished_other_move"  # idle
    assert gate.finished_refusal({"finished_move_id": "3"}, [move])[0] == "finished_other_move"
    assert gate.finished_refusal({"finished_move_id": "x" * 10_000}, [move])[0] == "finished_other_move"
    assert gate.finished_refusal({"finished_move_id": "4"}, [move]) is None
    code, reason = gate.finished_refusal({"finished_move_id": "4"}, [move])
    assert code == "finished_again" and "the first one's counts stay" in reason
    # a restarted planner's move 4 (another start) is a move of its own
    assert gate.finished_refusal({"finished_move_id": "4"}, [started(move_id=4, start_ns=5 * 10**9)]) is None


@pytest.fixture
def monitor(ros_context, tmp_path, monkeypatch):
    import rclpy

    from flexaxis_sim.nodes import monitor_node
    from flexaxis_sim.nodes.monitor_node import MonitorNode

    node = MonitorNode(context=ros_context, parameter_overrides=[
        rclpy.parameter.Parameter("output_dir", value=str(tmp_path)),
        rclpy.parameter.Parameter("joints", value=["x"]),
        rclpy.parameter.Parameter("pacing", value="realtime")])
    node._endpoints_of = lambda topic: PLANNER
    decoded = []
    real = monitor_node.deserialize_message
    monkeypatch.setattr(monitor_node, "deserialize_message", lambda data, kind: decoded.append(len(data)) or real(data, kind))
    node.decoded = decoded
    yield node
    node.close()
    node.destroy_node()


def test_an_oversized_planner_status_is_refused_before_it_is_decoded(monitor):
    fake = wire(started(joints=[f"joint{k}" for k in range(20_000)]).to_report())
    monitor._on_planner_status(fake)
    assert monitor.decoded == [] and monitor.core.events.counts["size"] == 1 and monitor.core.open_move is None
    assert "over the 18432 bytes of 1 joint(s): not decoded" in monitor.core.last_event_refusal
    monitor._on_planner_status(wire(started().to_report()))  # the real one is taken
    assert monitor.core.open_move is not None and monitor.core.open_move.move_id == 1


def test_a_three_joint_fake_on_a_one_joint_monitor_is_refused_before_the_tracker(monitor):
    monitor._on_planner_status(wire(started(joints=("x", "y", "z")).to_report()))
    assert monitor.core.events.counts["joints"] == 1 and monitor.core.open_move is None and monitor.rejected == 0


def test_events_while_another_node_publishes_planner_status_are_refused(monitor):
    monitor._endpoints_of = lambda topic: PLANNER + [Endpoint("intruder", "/", (2,) * 16)]
    monitor._on_planner_status(wire(started().to_report()))
    assert monitor.decoded == [] and monitor.core.events.counts["publisher"] == 1 and monitor.core.open_move is None
    assert "/intruder" in monitor.core.last_event_refusal
    monitor._heartbeat()  # the count is in the heartbeat (no exception on the way)


def test_events_while_a_publisher_the_graph_does_not_name_yet_is_matched_are_refused(monitor, ros_context):
    """Two real writers matched while the graph names the planner alone (a node that just joined)."""
    import rclpy

    from flexaxis_msgs_py import qos

    (subscription,) = [s for s in monitor.subscriptions if s.topic_name == f"/{topics.PLANNER_STATUS}"]
    writers = rclpy.create_node("writers", context=ros_context)
    try:
        first, second = (writers.create_publisher(DiagnosticArray, topics.PLANNER_STATUS, qos.STATUS_QOS) for _ in range(2))
        wait_publishers(subscription, 2)
        monitor._on_planner_status(wire(started().to_report()))
        assert monitor.core.events.counts["publisher"] == 1 and monitor.core.open_move is None
        assert "2 publishers matched, the graph names 1" in monitor.core.last_event_refusal
        writers.destroy_publisher(second)
        wait_publishers(subscription, 1)
        monitor._on_planner_status(wire(started().to_report()))  # the real one is taken
        assert monitor.core.open_move is not None
        writers.destroy_publisher(first)
    finally:
        writers.destroy_node()


def test_a_forged_move_finished_cannot_overwrite_the_real_counts(monitor):
    monitor._on_planner_status(wire(started(move_id=7).to_report()))
    monitor._on_planner_status(wire(finished(7, late=661)))
    monitor._on_planner_status(wire(finished(7, late=0)))  # a forgery after the real one
    monitor._on_planner_status(wire(finished(8, late=0)))  # of a move not being measured
    assert monitor.core._facts[7]["late_ticks"] == "661" and 8 not in monitor.core._facts
    assert monitor.core.events.counts["finished_again"] == 1 and monitor.core.events.counts["finished_other_move"] == 1


def test_a_flood_of_forgeries_costs_neither_decoding_nor_logging(monitor):
    """The work per refused message is bounded by what comes before any decoding: a size compare, or the graph's
    publisher list, and a counter (rclpy's throttled logger alone costs ~2 ms a call: it is not called)."""
    warnings = []

    class Logger:
        def warning(self, text, **_):
            warnings.append(text)

        info = error = warning

    monitor.get_logger = lambda: Logger()
    fake = wire(started(joints=[f"joint{k}" for k in range(20_000)]).to_report())
    for _ in range(100):
        monitor._on_planner_status(fake)
    assert monitor.core.events.counts["size"] == 100 and monitor.decoded == [] and len(warnings) == 1


def test_refusals_are_logged_once_a_period():
    from flexaxis_msgs_py.trust import Throttle

    throttle = Throttle(1.0)
    assert [throttle.due(t) for t in (0, 500_000_000, 999_999_999, 1_000_000_000, 1_500_000_000)] == \
        [True, False, False, True, False]


def test_a_move_started_stamped_off_the_stream_opens_no_move(monitor):
    """The soak's fake move_started while idle was stamped with the wall clock: a move that never happened."""
    from flexaxis_msgs_py.cdr import encode_setpoint

    last = 1_798_000_000_123_000_000
    monitor._on_setpoint(encode_setpoint(last, ("x",), [0.0], [0.0], [0.0]))
    monitor._on_planner_status(wire(started(move_id=999999, start_ns=last + 7_000_123).to_report()))
    assert monitor.core.events.counts["off_stream"] == 1 and monitor.core.open_move is None
    assert "off the setpoint stream's 1000000 ns grid" in monitor.core.last_event_refusal
    monitor._on_planner_status(wire(started(move_id=3, start_ns=last + 7_000_000).to_report()))
    assert monitor.core.open_move is not None and monitor.core.open_move.move_id == 3
    monitor._heartbeat()
