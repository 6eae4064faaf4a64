"""No setpoint outside the stroke or the limits, whatever sequence of goals and preemptions led to it.

The checks here are written out on the streamed arrays (not through ``Envelope``): positions inside
[min_position, max_position], |v| ≤ v_max, |a| ≤ a_max, and consecutive setpoints within
|Δp| ≤ v_max·dt, |Δv| ≤ a_max·dt (mean value theorem). The allowances are round-off scale: the
laws meet their limits exactly up to the filters' sums (~1e-15 relative) and the linear
programme's feasibility tolerance of the time-optimal laws (~1e-9 relative), so 1e-6 relative
on the limits and 1e-9 m on the stroke leave three orders of magnitude.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flexaxis_planner.envelope import Envelope
from flexaxis_planner.laws import LAW_NAMES
from flexaxis_planner.ros.planner_params import PLANNER_PARAMS, build_streamer
from flexaxis_planner.safe_stream import SafeStream
from flexaxis_planner.streamer import SetpointStreamer

DEFAULTS = {p.name: p.default for p in PLANNER_PARAMS}
V_MAX, A_MAX, DT = 2.0, 4.0, 1e-3  # the shipped settings
LOW, HIGH = 0.0, 1.0


def streamer_for(law: str, **overrides):
    return build_streamer({**DEFAULTS, "law": law, **overrides})


def assert_inside(out: np.ndarray, low=LOW, high=HIGH, v_max=V_MAX, a_max=A_MAX) -> None:
    """``out`` (n, 3, J) of consecutive setpoints, starting at rest."""
    p, v, a = out[:, 0], out[:, 1], out[:, 2]
    assert np.all(np.isfinite(out))
    assert p.min() >= low - 1e-9 and p.max() <= high + 1e-9, (p.min(), p.max())
    assert np.abs(v).max() <= v_max * (1 + 1e-6)
    assert np.abs(a).max() <= a_max * (1 + 1e-6)
    assert np.abs(np.diff(p, axis=0)).max() <= v_max * DT * (1 + 1e-6) + 1e-12
    assert np.abs(np.diff(v, axis=0)).max() <= a_max * DT * (1 + 1e-6) + 1e-12


def run(streamer, goals: list[tuple[int, float]], tail: int = 6000) -> tuple[np.ndarray, float | None, int]:
    """Step, sending goal g after ``wait`` ticks for each (wait, g); then to rest.

    Returns the setpoints, the last goal accepted and the number refused.
    """
    out, accepted, refused = [], None, 0
    for wait, goal in goals:
        for _ in range(wait):
            out.append(np.stack(streamer.step()))
        try:
            streamer.set_goal([goal])
            accepted = goal
        except ValueError as exc:
            assert "envelope" in str(exc)
            refused += 1
    for _ in range(tail):
        out.append(np.stack(streamer.step()))
        if not streamer.is_moving:
            break
    assert not streamer.is_moving
    return np.array(out), accepted, refused


@pytest.mark.parametrize("law", ["jerk", "damped_jerk"])
@pytest.mark.parametrize("start,first,then", [(0.0, 1.0, 0.95), (1.0, 0.0, 0.05)])
def test_a_preempted_jerk_move_stays_in_the_stroke(law, start, first, then):
    """The counterexample: at full speed near the end, a goal just short of it. Planned as a coast and a
    half-acceleration stop, it overran the stroke by about 0.49 m (1.494 m on a 0..1 m stroke); the old move
    now runs to its end, then the new one goes."""
    streamer = streamer_for(law, initial_position=[start])
    out, accepted, refused = run(streamer, [(0, first), (500, then)])
    assert_inside(out)
    assert accepted == then and refused == 0
    assert out[-1, 0, 0] == then and out[-1, 1, 0] == 0.0
    extreme = out[:, 0, 0].max() if first > start else out[:, 0, 0].min()
    assert extreme == pytest.approx(first, abs=1e-9)  # it stopped at the old move's end, inside


GOALS = st.lists(st.tuples(st.integers(1, 900), st.floats(LOW, HIGH)), min_size=2, max_size=6)


@pytest.mark.slow
@pytest.mark.parametrize("law", LAW_NAMES)
@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(goals=GOALS, start=st.floats(LOW, HIGH))
def test_random_preemptions_of_every_law_stay_inside(law, goals, start):
    streamer = streamer_for(law, initial_position=[start])
    out, accepted, refused = run(streamer, [(0, goals[0][1])] + goals[1:])
    assert_inside(np.concatenate([np.array([[[start], [0.0], [0.0]]]), out]))
    if accepted is not None:  # every goal taken is reached: refusing is not a way to stay inside
        assert out[-1, 0, 0] == pytest.approx(accepted, abs=1e-9)
    assert refused <= len(goals) // 2


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(goals=st.lists(st.tuples(st.integers(1, 700), st.floats(-0.2, 0.3), st.floats(0.0, 1.5)),
                      min_size=2, max_size=5))
def test_two_joints_with_their_own_strokes_stay_inside(goals):
    streamer = streamer_for("jerk", joints=["x", "z"], min_position=[0.0, -0.2], max_position=[1.0, 1.5],
                            max_velocity=[2.0, 1.0], max_acceleration=[4.0, 2.0], initial_position=[0.0, 0.0])
    out = []
    for wait, x, z in goals:
        for _ in range(wait):
            out.append(np.stack(streamer.step()))
        try:
            streamer.set_goal([min(x + 0.2, 1.0), z])
        except ValueError as exc:
            assert "envelope" in str(exc)
    while streamer.is_moving:
        out.append(np.stack(streamer.step()))
    out = np.array(out)
    for j, (low, high, v_max, a_max) in enumerate([(0.0, 1.0, 2.0, 4.0), (-0.2, 1.5, 1.0, 2.0)]):
        assert_inside(out[:, :, j:j + 1], low, high, v_max, a_max)


def test_a_move_from_rest_that_would_leave_the_stroke_is_refused_with_the_reason():
    """The streamer checks its own plans (the node checks the target first; the streamer does not rely on it)."""
    shipped = streamer_for("zv")
    streamer = SetpointStreamer("zv", 0.0, shipped.limits, shipped.modes, DT,
                                envelope=Envelope.of_limits(["x"], [0.0], [0.5], shipped.limits))
    with pytest.raises(ValueError, match="would leave the envelope.*above the stroke's end"):
        streamer.set_goal([0.9])
    assert not streamer.is_moving
    streamer.set_goal([0.4])
    out, _, _ = run(streamer, [])
    assert_inside(out, high=0.5)


class _Broken:
    """A streamer whose third setpoint jumps past the stroke (what a planning bug would send)."""

    def __init__(self, streamer):
        self.inner = streamer

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def step(self):
        p, v, a = self.inner.step()
        if self.inner.tick == 3:
            return p + 5.0, v, a
        return p, v, a


def test_the_last_check_withholds_a_bad_setpoint_and_stops_within_the_limits():
    streamer = streamer_for("jerk")
    broken = _Broken(streamer)
    safe = SafeStream(broken, streamer.envelope)  # type: ignore[arg-type]
    streamer.set_goal([0.9])
    out = [np.stack(safe.step()) for _ in range(3)]
    assert safe.trips_total == 1 and "above the stroke's end" in safe.trips[0].reason
    while streamer.is_moving:
        out.append(np.stack(safe.step()))
    out = np.array(out)
    assert_inside(np.concatenate([np.zeros((1, 3, 1)), out]))
    assert out[-1, 1, 0] == 0.0 and out[-1, 0, 0] < 0.9  # stopped short of the goal, at rest
    assert streamer.goal[0] == out[-1, 0, 0]


@settings(max_examples=300, deadline=None)
@given(values=st.lists(st.one_of(st.floats(-1.2, 1.2), st.sampled_from([np.nan, np.inf, -np.inf])), min_size=10, max_size=10))
def test_the_per_tick_check_agrees_with_the_plan_check(values):
    """The last check's plain-float rules and the plan check's numpy rules accept exactly the same setpoints
    (values scaled to straddle each bound: stroke 0..1 m, 2 m/s, 4 m/s², and the per-tick steps)."""
    envelope = streamer_for("zv", joints=["x", "z"], min_position=[0.0, 0.0], max_position=[1.0, 1.0],
                            max_velocity=[2.0, 2.0], max_acceleration=[4.0, 4.0], initial_position=[0.0, 0.0]).envelope
    p, v, a = [values[0] + 0.0, values[1] + 0.5], [2.0 * values[2], 2.0 * values[3]], [4.0 * values[4], 4.0 * values[5]]
    prior = ([p[0] - 2e-3 * values[6], p[1] - 2e-3 * values[7]], [v[0] - 4e-3 * values[8], v[1] - 4e-3 * values[9]])
    before = np.array([prior[0], prior[1], [0.0, 0.0]])
    sample = np.array([p, v, a])
    assert envelope.admits(p, v, a, prior, DT) == (envelope.violation(sample[None], DT, before) is None)


def test_a_stroke_that_excludes_where_the_axis_holds_is_refused():
    with pytest.raises(ValueError, match=r"min_position/max_position \[0.5, 1\] m of joint 'x' must contain initial_position"):
        streamer_for("zv", min_position=[0.5])
    with pytest.raises(ValueError, match="must contain the position held, 0.2 m"):
        build_streamer({**DEFAULTS, "min_position": [0.5]}, start=[0.2])


# -- timed paths (issue 29): the same invariant, whatever path, replacement or point goal came -------------------

PATH_LAWS_TRIED = ("zv", "zvd", "ei", "jerk", "damped_jerk")
_PATH = st.tuples(
    st.lists(st.floats(0.3, 1.2), min_size=2, max_size=5),  # the gaps between the points' times, s
    st.lists(st.floats(-0.05, 1.05), min_size=5, max_size=5),  # positions (some past the stroke)
    st.lists(st.floats(-0.4, 0.4), min_size=5, max_size=5),  # velocities at the points (the last one at rest)
    st.sampled_from((True, True, True, False)),  # cubic (p, v), or linear (p alone: its corners mostly refused)
)


def _points(drawn):
    from flexaxis_planner.bases.timed_path import PathPoints

    gaps, positions, velocities, cubic = drawn
    n = len(gaps)
    times = np.cumsum(gaps)
    p = np.array(positions[:n])[:, None]
    v = np.array(velocities[:n])[:, None]
    v[-1] = 0.0
    return PathPoints(times, p, v if cubic else None)


def _send(streamer, goal) -> bool:
    """A path or a point goal; refused (False) with a reason that names the path's point, the envelope or the law."""
    try:
        if isinstance(goal, float):
            streamer.set_goal([goal])
        else:
            streamer.set_path(_points(goal))
        return True
    except ValueError as exc:
        assert "timed path refused: point" in str(exc) or "envelope" in str(exc), str(exc)
        return False


@pytest.mark.parametrize("law", PATH_LAWS_TRIED)
@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(goals=st.lists(st.tuples(st.integers(0, 900), st.one_of(_PATH, st.floats(LOW, HIGH))), min_size=1, max_size=4))
def test_random_paths_replacements_and_point_goals_stay_inside(law, goals):
    """Paths (cubic or linear, some past the stroke or the limits), each replaced mid-way by another path or a
    point goal, through the last check: every setpoint inside, the last check never needed (each plan was
    checked), and the axis at rest where the last accepted goal ends."""
    streamer = streamer_for(law)
    gate = SafeStream(streamer, streamer.envelope)
    out = []
    for wait, goal in goals:
        for _ in range(wait):
            out.append(np.stack(gate.step()))
        _send(streamer, goal)
    while streamer.is_moving and len(out) < 60_000:
        out.append(np.stack(gate.step()))
    out += [np.stack(gate.step()) for _ in range(2)]  # at rest after it (two at least: every goal may be refused)
    assert not streamer.is_moving
    assert_inside(np.array(out))
    assert gate.trips_total == 0
