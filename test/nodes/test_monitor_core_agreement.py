"""The monitor node and ``flexaxis analyze`` share one core: for every configuration the monitor supports, the
reports the node publishes are what analyze recomputes from the bag the node wrote.

The node is fed through its own subscription callbacks (record, then handle, as on the graph) with synthetic
streams: the flexaxis load or encoder stream, or a robot's ``joint_states`` on its own clock, joints in another
order, one more joint and one sample lost (``feedback_topic``), in realtime and lockstep pacing, one joint and three. On the code
before the core, analyze gave NaN for every feedback_topic case ("no measured positions topic in the bag").
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from rclpy.serialization import serialize_message

from flexaxis_msgs_py.cdr import encode_joint_state, encode_setpoint
from flexaxis_msgs_py.convert import Report, reports_from_msg, reports_to_msg
from flexaxis_msgs_py.moves import MoveStart, parse_report_values
from flexaxis_msgs_py.trust import Endpoint
from flexaxis_sim.analysis import analyze_bag, compare_values
from flexaxis_sim.measure.monitor_core import MonitorCore, MonitorSettings

PERIOD_NS = 1_000_000
T0_NS = 1_700_000_000_000_000_000
SETTLE_S = 0.6
FEEDBACK_OFFSET_NS = 370_000
"""The robot's JointState clock against the setpoint grid (joint_state_broadcaster stamps on its own)."""

CONFIGS = {
    "load": {"measure": "load"},
    "encoder": {"measure": "encoder"},
    "feedback": {"measure": "encoder", "feedback_topic": "joint_states"},
    "feedback_lockstep": {"measure": "encoder", "feedback_topic": "joint_states", "pacing": "lockstep"},
    "load_lockstep_xyz": {"measure": "load", "pacing": "lockstep", "joints": ["x", "y", "z"]},
    "feedback_xyz": {"measure": "encoder", "feedback_topic": "joint_states", "joints": ["x", "y", "z"]},
}


def stream(joints: tuple[str, ...], feedback: bool) -> list[tuple[str, bytes]]:
    """(contract topic, CDR) in arrival order: idle, two moves (the second preempts the first), idle."""
    n = len(joints)
    out: list[tuple[str, bytes]] = []
    moves = [MoveStart(1, "zv", T0_NS + 50 * PERIOD_NS, 0.4, joints, np.full(n, 0.3), "", 9.8, 0.0132),
             MoveStart(2, "jerk", T0_NS + 900 * PERIOD_NS, 0.5, joints, np.full(n, 0.1), "", 9.8, 0.0132)]
    starts = {m.start_ns: m for m in moves}
    position, error = np.zeros(n), np.zeros(n)
    move = None
    for k in range(2100):
        stamp = T0_NS + k * PERIOD_NS
        if stamp in starts:
            move, begin = starts[stamp], position.copy()
            out.append(("flexaxis/planner_status", serialize_message(reports_to_msg([move.to_report()], stamp))))
        if move is not None:
            s = min((stamp - move.start_ns) * 1e-9 / move.duration_s, 1.0)
            position = begin + (move.targets - begin) * (s - np.sin(2 * np.pi * s) / (2 * np.pi))
            tau = (stamp - move.start_ns) * 1e-9 - move.duration_s
            scale = 1e-3 * np.arange(1, n + 1)
            error = (scale * np.exp(-0.5 * tau) * np.cos(2 * np.pi * 9.8 * tau)) if tau > 0 else 2e-4 * np.sin(np.pi * s) * np.ones(n)
        measured = position - error
        out.append(("flexaxis/setpoint", encode_setpoint(stamp, joints, position, np.zeros(n), np.zeros(n))))
        if feedback:  # another clock, joints reversed and one more, one sample lost
            if k != 700:
                names = tuple(reversed(joints)) + ("gripper",)
                out.append(("joint_states", encode_joint_state(stamp + FEEDBACK_OFFSET_NS, names,
                                                                np.append(measured[::-1], 0.01))))
        else:
            out.append(("flexaxis/load_states", encode_joint_state(stamp, joints, measured)))
            out.append(("flexaxis/joint_states", encode_joint_state(stamp, joints, measured + 1e-5)))
        if k == 1000:
            bridged = Report("flexaxis/axis", "bridged", "ok", "", {"event": "move_bridged", "bridged_move_id": "2",
                                                                    "bridged_setpoints": "3", "model": "two_mass"})
            out.append(("flexaxis/axis_status", serialize_message(reports_to_msg([bridged], stamp))))
    return out


ARRIVAL_NS = 333_333
"""Between two messages' arrivals on the node's clock (three per servo period), whatever this machine's speed."""


def feed(ros_context, tmp_path, config: dict, messages: list[tuple[str, bytes]],
         arrival_ns: int = ARRIVAL_NS) -> list[Report]:
    """A monitor node fed ``messages`` through its subscription callbacks, one every ``arrival_ns`` of an arrival
    clock of its own; the move reports it published."""
    import rclpy

    from flexaxis_sim.nodes.monitor_node import MonitorNode

    node = MonitorNode(context=ros_context, parameter_overrides=[
        rclpy.parameter.Parameter("output_dir", value=str(tmp_path)), rclpy.parameter.Parameter("bag_name", value="bag"),
        *(rclpy.parameter.Parameter(k, value=v) for k, v in config.items())])
    node._endpoints_of = lambda topic: [Endpoint("planner", "/", (1,) * 16)]  # the graph: the planner alone
    clock = iter(range(T0_NS, T0_NS + arrival_ns * (len(messages) + 1), arrival_ns))
    node.arrival_clock = lambda: next(clock)
    published: list[Report] = []
    publish = node.report_pub.publish
    node.report_pub.publish = lambda msg: published.extend(reports_from_msg(msg)) or publish(msg)
    callbacks = {sub.topic_name: sub.callback for sub in node._recorders.values()}
    try:
        for topic, data in messages:
            callbacks[node.resolve_topic_name(topic)](data)
        assert node.rejected == 0
    finally:
        node.close()
        node.destroy_node()
    return published


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_the_node_reports_what_analyze_recomputes_from_its_bag(ros_context, tmp_path, name):
    config = {"settle_s": SETTLE_S, "pacing": "realtime", **CONFIGS[name]}
    joints = tuple(config.get("joints", ["x"]))
    published = feed(ros_context, tmp_path, config, stream(joints, "feedback_topic" in config))

    assert [(int(r.values["move_id"]), r.hardware_id) for r in published] == [(m, j) for m in (1, 2) for j in joints]
    analysis = analyze_bag(tmp_path / "bag")
    assert analysis.complete, analysis.problems
    assert [(m.values["move_id"], m.joint) for m in analysis.moves] == [(m, j) for m in (1, 2) for j in joints]
    for move, live in zip(analysis.moves, published):
        assert math.isfinite(move.values["residual_vibration_m"]), (name, move.values)
        assert move.matches_monitor is True, move.mismatches
        assert compare_values(move.values, parse_report_values(live.values)) == ()
    first = analysis.moves[0].values
    assert first["preempted"] is True and first["lost_encoder"] == 0  # the lost feedback sample is interpolated
    realtime = config["pacing"] == "realtime"
    assert ("bridged_setpoints" in published[-1].values) == realtime  # the axis's facts: realtime reports only
    for stream_name in ("setpoint", "measured"):
        counts = analysis.streams[stream_name]
        assert {k: counts["recomputed"][k] for k in counts["recorded"]} == counts["recorded"]


def test_settings_are_checked_once_with_the_name_and_range():
    with pytest.raises(ValueError, match="settle_s"):
        MonitorSettings(settle_s=0.0)
    with pytest.raises(ValueError, match="measure"):
        MonitorSettings(measure="motor")
    with pytest.raises(ValueError, match="joints"):
        MonitorSettings(joints=("x", ""))
    settings = MonitorSettings(joints=["x", "y"], feedback_topic="/joint_states")
    assert settings.joints == ("x", "y") and settings.recorded()["monitor.joints"] == "x,y"
    core = MonitorCore(settings)
    with pytest.raises(ValueError, match="feedback_topic"):
        core.configure(MonitorSettings(joints=["x", "y"]))


def test_recorded_settings_are_the_monitor_parameter_tables():
    from flexaxis_sim.nodes.monitor_params import MONITOR_PARAMS, RECORDED_SETTINGS

    recorded = MonitorSettings().recorded()
    assert list(recorded) == [f"monitor.{n}" for n in RECORDED_SETTINGS]
    assert "kfv" not in {p.name for p in MONITOR_PARAMS}  # the plant's, not the measurement's


def test_an_axis_gone_mid_move_is_reported_early_and_analyze_does_the_same(ros_context, tmp_path):
    """Measurements held back for 0.5 s of arrivals while setpoints flow (a starved axis), then delivered in a
    burst: the node reports the open move at once with what had arrived ("the axis is gone"), and analyze, which
    finds the late measurements in the bag, reports the same numbers (on the code before the rule moved into the
    core, analyze measured the whole window: the CI's lost_setpoints/lost_encoder mismatch)."""
    config = {"settle_s": SETTLE_S, "pacing": "realtime", "measure": "load"}
    messages = [(topic, data) for topic, data in stream(("x",), False) if topic != "flexaxis/joint_states"]
    measured = [i for i, (topic, _) in enumerate(messages) if topic == "flexaxis/load_states"]
    held = measured[300:800]  # ticks 300-799: their 500 setpoints arrive 0.5 s after the last measurement
    late = [messages[i] for i in held]
    kept = [m for i, m in enumerate(messages) if i not in set(held)]
    at = kept.index(messages[measured[800]])
    messages = kept[:at] + late + kept[at:]  # delivered in a burst before tick 800's
    published = feed(ros_context, tmp_path, config, messages, arrival_ns=1_000_000)  # one a servo period
    assert [int(r.values["move_id"]) for r in published] == [1, 2]
    first = parse_report_values(published[0].values)
    assert first["lost_encoder"] > 0 and first["preempted"] is False  # closed early, not by the second move
    analysis = analyze_bag(tmp_path / "bag")
    assert [m.values["move_id"] for m in analysis.moves] == [1, 2]
    for move, live in zip(analysis.moves, published):
        assert move.matches_monitor is True, move.mismatches
        assert compare_values(move.values, parse_report_values(live.values)) == ()

