"""The axis node rings a joint's structural modes: the offline plant's numbers through the graph, the
planner's cascade on both modes against its filter on the drive's alone, a bad participation refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexaxis_msgs_py.mode_description import mode_params
from flexaxis_msgs_py.moves import MoveStart
from flexaxis_planner.laws import plan
from flexaxis_planner.machine import Limits, Mode
from flexaxis_sim.measure.move_tracker import measure_move
from flexaxis_sim.nodes.axis_params import AXIS_PARAMS, build_axis_model

pytestmark = pytest.mark.graph

DT = 1e-3
SETTLE_S = 1.0
AXIS_MODES = {"modes.x.frequency_hz": [9.8, 23.0], "modes.x.damping_ratio": [0.0132, 0.02], "modes.x.participation": [0.3]}


def offline_metrics(start: float, target: float, modes: list[Mode]) -> dict:
    """The library's answer: ZV on ``modes``, the node's own plant from its parameters, the monitor's window."""
    defaults = {p.name: p.default for p in (*AXIS_PARAMS, *mode_params(["x"]))}
    (axis,) = build_axis_model({**defaults, **AXIS_MODES}, ["x"])
    traj = plan("zv", start, target, Limits(2.0, 4.0, 100.0), modes, DT)
    n = round((traj.duration_s + SETTLE_S) / DT) + 1
    hold = n - traj.t.size
    position = np.concatenate([np.ravel(traj.position), np.full(hold, target)])
    velocity = np.concatenate([np.ravel(traj.velocity), np.zeros(hold)])
    acceleration = np.concatenate([np.ravel(traj.acceleration), np.zeros(hold)])
    reference = type("Ref", (), {"position": position - start, "velocity": velocity, "acceleration": acceleration})
    load = axis.simulate(reference, DT, output="load") + start  # the node steps a linear plant relative to its origin
    move = MoveStart(1, "zv", 0, traj.duration_s, ("x",), np.array([target]), frequency_hz=modes[0].frequency_hz,
                     damping_ratio=modes[0].damping_ratio)
    return measure_move(np.arange(n) * DT, position, load, move, 0, 2e-4, kv=14.0)


KEYS = ("residual_vibration_m", "max_error_after_m", "identified_frequency_hz", "identified_damping_ratio")


def assert_matches_offline(report, expected: dict) -> None:
    """Lockstep: the graph's numbers are the library's (same samples, same arithmetic)."""
    assert int(report.number("lost_setpoints")) == 0 and int(report.number("lost_encoder")) == 0
    for key in KEYS:
        assert math.isclose(report.number(key), float(expected[key]), rel_tol=1e-9, abs_tol=1e-12), key


def test_the_axis_rings_its_structural_mode_and_a_cascade_on_both_cancels_it(start_graph):
    _, client = start_graph({
        "/**": {"pacing": "lockstep"},
        "axis": AXIS_MODES,
        "planner": {"law": "zv"},  # tuned to the drive's 9.8 Hz only
        "monitor": {"settle_s": SETTLE_S},
    })
    drive = Mode(9.8, 0.0132)
    one = client.send_goal(["x"], [0.3])
    (report_one,) = client.wait_report(one, timeout_s=60)
    assert_matches_offline(report_one, offline_metrics(0.0, 0.3, [drive]))
    # What rings after a ZV on the drive's mode is the structure's: the monitor identifies 23 Hz, zeta 0.02
    # (ESPRIT on the noiseless free response: exact to its 1e-6 fit; 1e-3 is far below any other mode).
    assert report_one.number("identified_frequency_hz") == pytest.approx(23.0, rel=1e-3)
    assert report_one.number("identified_damping_ratio") == pytest.approx(0.02, rel=1e-2)

    results = client.set_parameters("planner", {"modes.x.frequency_hz": [9.8, 23.0], "modes.x.damping_ratio": [0.0132, 0.02]})
    assert all(ok for ok, _ in results), results
    client.reset_axis()  # from exact rest, as offline: the structure's tail would otherwise ring into the next move
    both = client.send_goal(["x"], [0.0])
    (report_both,) = client.wait_report(both, timeout_s=60)
    assert_matches_offline(report_both, offline_metrics(0.3, 0.0, [drive, Mode(23.0, 0.02)]))
    # The cascade cancels the structural mode: what is left is the drive's own remainder.
    assert report_both.number("identified_frequency_hz") == pytest.approx(9.8, rel=1e-2)

    # A participation out of range, or of the wrong count, is refused with its name; the axis keeps its plant.
    ((ok, reason),) = client.set_parameters("axis", {"modes.x.participation": [1.5]})
    assert not ok and "modes.x.participation" in reason and "1.5" in reason, reason
    ((ok, reason),) = client.set_parameters("axis", {"modes.x.participation": [0.2, 0.2]})
    assert not ok and "modes.x.participation must hold 1 or 1 values" in reason, reason
    client.reset_axis()
    again = client.send_goal(["x"], [0.3])
    (report_again,) = client.wait_report(again, timeout_s=60)
    assert_matches_offline(report_again, offline_metrics(0.0, 0.3, [drive, Mode(23.0, 0.02)]))
