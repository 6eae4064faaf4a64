"""The planner's outputs parameter, and the remainder of a move as JTC points."""

from __future__ import annotations

import numpy as np
import pytest

from flexaxis_planner.laws import build_motion
from flexaxis_planner.machine import Limits, Mode
from flexaxis_planner.outputs.jtc import trajectory_points
from flexaxis_planner.outputs.names import check_outputs


def test_outputs_are_checked_with_a_reason():
    assert check_outputs(["flexaxis", "joint_trajectory"]) == ("flexaxis", "joint_trajectory")
    for bad in ([], ["flexaxis", "flexaxis"], ["ethercat"]):
        with pytest.raises(ValueError, match="outputs must be a non-empty list of distinct names"):
            check_outputs(bad)


def test_the_remainder_from_a_tick_is_the_move_shifted_to_its_own_zero():
    motion = build_motion("zv", np.array([0.0]), np.array([0.4]), [Limits(2.0, 4.0, 100.0)], [Mode(9.8, 0.0132)], {})
    rest = trajectory_points(motion, 100.0, from_s=0.123)
    assert rest.times[0] == 0.0 and rest.times[-1] == pytest.approx(motion.duration_s - 0.123, abs=1e-15)
    p, v, a, _ = motion.at_time(rest.times + 0.123)
    np.testing.assert_array_equal(rest.positions[:, 0], p[:, 0])
    np.testing.assert_array_equal(rest.velocities[-1], [0.0])
    with pytest.raises(ValueError, match="from_s must be before T_f"):
        trajectory_points(motion, 100.0, from_s=motion.duration_s)
