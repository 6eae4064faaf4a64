"""The axis's declaration (issue 22, item 3): its round trip through a status, and the planner's one-line refusal."""

from __future__ import annotations

import pytest

from flexaxis_msgs_py.axis_declaration import AxisDeclaration, limits_beyond
from flexaxis_msgs_py.checks import ContractError

AXIS = AxisDeclaration(("x",), (0.0,), (1.0,), (2.0,), (4.0,), None, (0.2414,))


def planner(**values):
    base = {"min_position": [0.0], "max_position": [1.0], "max_velocity": [2.0], "max_acceleration": [4.0],
            "max_jerk": [100.0]}
    return {**base, **values}


def test_the_declaration_round_trips_through_a_status():
    assert AxisDeclaration.from_report(AXIS.to_report()) == AXIS
    following = AxisDeclaration(("x", "y"), (0.0, -1.0), (1.0, 1.0), (2.0, 1.0), (4.0, 2.0), (50.0, 60.0), None)
    assert AxisDeclaration.from_report(following.to_report()) == following


def test_a_stroke_and_limits_beyond_the_axis_are_refused_with_one_line():
    line = limits_beyond(AXIS, ["x"], planner(min_position=[-1000.0], max_position=[1000.0], max_velocity=[1e3]))
    assert line == ("min_position of joint 'x' is -1000 m, beyond the axis's stroke: allowed [0, 1] m "
                    "(the axis's min_position/max_position)")
    line = limits_beyond(AXIS, ["x"], planner(max_velocity=[1e3]))
    assert line == "max_velocity of joint 'x' is 1000 m/s, beyond what the axis declares: allowed (0, 2] m/s"
    assert limits_beyond(AXIS, ["x"], planner()) is None
    assert limits_beyond(AXIS, ["x"], planner(max_velocity=[1.0], min_position=[0.2])) is None  # inside is fine
    jerk_axis = AxisDeclaration(("x",), (0.0,), (1.0,), (2.0,), (4.0,), (50.0,), None)
    assert "allowed (0, 50] m/s^3" in limits_beyond(jerk_axis, ["x"], planner(max_jerk=[0.0]))
    assert "not one the axis declares" in limits_beyond(AXIS, ["z"], planner())


def test_a_malformed_declaration_names_its_key():
    report = AXIS.to_report()
    with pytest.raises(ContractError, match="max_velocity"):
        AxisDeclaration.from_report(type(report)(report.name, "", "ok", "x", {**report.values, "max_velocity": "nan"}))
