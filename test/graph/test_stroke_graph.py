"""Through the graph: a preempted jerk move stays in the stroke on every output the planner drives."""

from __future__ import annotations

import numpy as np
import pytest
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory

from flexaxis_msgs_py import qos, topics
from flexaxis_msgs_py.cdr import decode_setpoint

pytestmark = pytest.mark.graph
PERIOD_NS = 1_000_000


@pytest.mark.parametrize("pacing", ["realtime", "lockstep"])
def test_a_preempted_jerk_move_near_the_end_stays_in_the_stroke(start_graph, pacing):
    """Moving 0 -> 1 m at 1 m/s^2 (2.1 s, 1 m/s at mid-stroke), a goal of 0.95 m anywhere from 0.3 to 0.9 m:
    planned as a coast and a half-acceleration stop it ran to 1.3-1.5 m; now the old move runs to its end (1 m),
    then goes back to 0.95 m. The setpoint stream, the forward_command stream and every joint_trajectory point
    stay in [0, 1] m and within 1 m/s, 1 m/s^2."""
    def limits() -> dict:  # a copy for each node (a shared object would be a YAML alias, which rcl refuses)
        return {"max_velocity": [1.0], "max_acceleration": [1.0]}

    graph, client = start_graph({"/**": {"pacing": pacing}, "axis": limits(),
                                 "planner": {"law": "jerk", "outputs": ["flexaxis", "forward_command", "joint_trajectory"],
                                             **limits()}})
    setpoints, commands, trajectories = [], [], []
    client.node.create_subscription(JointTrajectory, topics.SETPOINT, setpoints.append, qos.SETPOINT_QOS, raw=True)
    client.node.create_subscription(Float64MultiArray, "forward_position_controller/commands",
                                    lambda m: commands.append(m.data[0]), qos.SETPOINT_QOS)
    client.node.create_subscription(JointTrajectory, "joint_trajectory_controller/joint_trajectory",
                                    trajectories.append, qos.GOAL_QOS)
    first = client.send_goal(["x"], [1.0])

    def under_way() -> bool:
        return bool(setpoints) and decode_setpoint(setpoints[-1]).position[0] > 0.3

    assert client.spin_until(under_way, 30.0)
    second = client.send_goal(["x"], [0.95])
    reports = client.wait_report(second, timeout_s=60.0)
    assert reports and first.move_id < second.move_id
    assert second.start_ns < first.start_ns + first.duration_s * 1e9, "the goal came after the move: nothing preempted"
    samples = [decode_setpoint(d) for d in setpoints]
    stamps = np.array([s.stamp_ns for s in samples])
    p = np.array([s.position[0] for s in samples])
    v = np.array([s.velocity[0] for s in samples])
    a = np.array([s.acceleration[0] for s in samples])
    assert p.min() >= -1e-9 and p.max() <= 1.0 + 1e-9, (p.min(), p.max())
    assert p.max() > 0.99  # it did reach the old move's end before turning back
    assert np.abs(v).max() <= 1.0 * (1 + 1e-6) and np.abs(a).max() <= 1.0 * (1 + 1e-6)
    consecutive = np.diff(stamps) == PERIOD_NS
    assert np.abs(np.diff(p))[consecutive].max() <= 1.0e-3 * (1 + 1e-6)
    assert p[-1] == pytest.approx(0.95, abs=1e-9)
    assert commands and min(commands) >= -1e-9 and max(commands) <= 1.0 + 1e-9
    assert trajectories
    for msg in trajectories:
        positions = np.array([pt.positions[0] for pt in msg.points])
        velocities = np.array([pt.velocities[0] for pt in msg.points])
        assert positions.min() >= -1e-9 and positions.max() <= 1.0 + 1e-9
        assert np.abs(velocities).max() <= 1.0 * (1 + 1e-6)
