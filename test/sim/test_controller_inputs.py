"""The sim axis's ros2_control stand-ins: forward commands differentiated, JTC trajectories replaced at their start."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicHermiteSpline

from flexaxis_planner.outputs.jtc import TrajectoryPoints
from flexaxis_sim.plant.controller_inputs import ForwardCommandInput, TrajectoryInput, trajectory_from_fields

DT = 1e-3


def test_forward_commands_give_backward_difference_feedforward():
    forward = ForwardCommandInput(("x",), DT)
    t = np.arange(6) * DT
    out = [forward.command([3.0 * s**2]) for s in t]  # p = 3 t², v = 6 t, a = 6
    np.testing.assert_allclose([o[1][0] for o in out[1:]], 3.0 * (t[1:] + t[:-1]), rtol=1e-9)  # (p_k − p_k−1)/dt
    np.testing.assert_allclose([o[2][0] for o in out[2:]], 6.0, rtol=1e-6)
    with pytest.raises(ValueError, match="commands.data"):
        forward.command([float("nan")])


def test_a_trajectory_is_matched_by_name_and_interpolated_as_jtc_does():
    # points without accelerations: JTC's cubic Hermite segments, checked against scipy's
    times, p, v = [0.0, 0.1, 0.25], [0.0, 0.2, 0.3], [0.0, 1.5, 0.0]
    traj = trajectory_from_fields(("x",), ("other", "x"), times, [[9.0, x] for x in p], [[0.0, x] for x in v],
                                  [[], [], []], start_ns=2_000_000_000)
    assert traj.interpolation == "cubic"
    follower = TrajectoryInput([0.0])
    follower.receive(traj)
    ticks = 2_000_000_000 + np.arange(0, 300) * 1_000_000
    commanded = np.array([follower.sample(int(k))[0][0] for k in ticks])
    expected = CubicHermiteSpline(times, p, v)(np.minimum((ticks - ticks[0]) * 1e-9, 0.25))
    np.testing.assert_allclose(commanded, expected, rtol=0, atol=1e-12)
    assert commanded[-1] == 0.3  # held after the last point


def test_a_later_trajectory_replaces_the_active_one_from_its_start():
    follower = TrajectoryInput([0.0])
    ramp = TrajectoryPoints(np.array([0.0, 1.0]), np.array([[0.0], [1.0]]), np.zeros((2, 1)), np.zeros((2, 1)))
    from flexaxis_sim.plant.controller_inputs import Trajectory

    follower.receive(Trajectory(0, ramp, "linear"))
    follower.receive(Trajectory(500_000_000, TrajectoryPoints(np.array([0.0]), np.array([[-1.0]]), np.zeros((1, 1)),
                                                             np.zeros((1, 1))), "linear"))
    assert follower.sample(250_000_000)[0][0] == pytest.approx(0.25)  # the first, before the second starts
    assert follower.sample(600_000_000)[0][0] == -1.0  # the second from its start on
    with pytest.raises(ValueError, match=r"lack joint\(s\) \['x'\]"):
        trajectory_from_fields(("x",), ("y",), [0.0], [[0.0]], [[]], [[]], 0)
