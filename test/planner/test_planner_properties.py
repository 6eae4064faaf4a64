"""Property tests: every sampled law holds its promised limits, ends at rest on target, has no NaN."""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from flexaxis_planner.laws import JERK_LAWS, LAW_NAMES, plan
from flexaxis_planner.machine import Limits, Mode
from flexaxis_planner.streamer import SetpointStreamer

REL = 1e-9
FAST_LAWS = [n for n in LAW_NAMES if n != "si"]

distances = st.one_of(st.floats(-2.0, 2.0), st.floats(-1e-3, 1e-3))
limits = st.builds(
    Limits,
    max_velocity=st.floats(0.05, 5.0),
    max_acceleration=st.floats(0.1, 50.0),
    max_jerk=st.one_of(st.none(), st.floats(1.0, 2000.0)),
)
modes = st.builds(Mode, frequency_hz=st.floats(0.5, 60.0), damping_ratio=st.floats(0.0, 0.3))
steps = st.sampled_from([2e-3, 1e-3, 5e-4])


def check_limits(tr, lim: Limits, law: str) -> None:
    promises = tr.metadata["promises"]
    for name, arr, bound in (("velocity", tr.velocity, lim.max_velocity),
                             ("acceleration", tr.acceleration, lim.max_acceleration),
                             ("jerk", tr.jerk, lim.max_jerk)):
        if name in promises and bound is not None:
            assert np.all(np.max(np.abs(arr), axis=0) <= np.asarray(bound) * (1 + REL)), (law, name)
    if law in JERK_LAWS:
        assert np.all(np.max(np.abs(tr.jerk), axis=0) <= np.array(tr.metadata["design_jerk"]) * (1 + REL))


def check_end(tr, target) -> None:
    for arr in (tr.position, tr.velocity, tr.acceleration, tr.jerk):
        assert np.all(np.isfinite(arr))
    np.testing.assert_array_equal(tr.position[-1], target)
    assert np.all(tr.velocity[-1] == 0) and np.all(tr.acceleration[-1] == 0) and np.all(tr.jerk[-1] == 0)
    assert np.array_equal(tr.t, np.arange(tr.t.size) * tr.dt)


@settings(max_examples=300, deadline=None)
@given(law=st.sampled_from(FAST_LAWS), start=st.floats(-1.0, 1.0), distance=distances, lim=limits, mode=modes, dt=steps)
def test_every_law_holds_its_limits_and_ends_at_rest(law, start, distance, lim, mode, dt):
    target = start + distance
    assume(abs(distance) / lim.max_velocity < 20.0)  # keep the sample count modest
    if law == "3hump_ei" and mode.damping_ratio > 0.25:  # in the standard residual its design ends near ζ = 0.27
        try:
            tr = plan(law, start, target, lim, mode, dt)
        except ValueError as err:  # the refusal names the law and the damping ratio
            assert "3hump_ei: no design found for damping_ratio" in str(err)
            return
    else:
        tr = plan(law, start, target, lim, mode, dt)
    check_end(tr, target)
    check_limits(tr, lim, law)


@settings(max_examples=6, deadline=None)
@given(distance=distances, lim=limits, freq=st.floats(2.0, 30.0), zeta=st.floats(0.0, 0.2),
       fraction=st.floats(0.05, 0.3))
def test_si_law_holds_its_limits(distance, lim, freq, zeta, fraction):
    tr = plan("si", 0.0, distance, lim, Mode(freq, zeta), 1e-3, band_fraction=fraction)
    check_end(tr, distance)
    check_limits(tr, lim, "si")


@settings(max_examples=80, deadline=None)
@given(law=st.sampled_from(FAST_LAWS), data=st.data(), mode=modes)
def test_multi_joint_moves_hold_per_joint_limits_and_finish_together(law, data, mode):
    j = data.draw(st.integers(2, 4))
    start = np.array(data.draw(st.lists(st.floats(-1, 1), min_size=j, max_size=j)))
    target = start + np.array(data.draw(st.lists(distances, min_size=j, max_size=j)))
    v = np.array(data.draw(st.lists(st.floats(0.1, 3.0), min_size=j, max_size=j)))
    a = np.array(data.draw(st.lists(st.floats(0.5, 20.0), min_size=j, max_size=j)))
    jerk = data.draw(st.one_of(st.none(), st.lists(st.floats(5.0, 500.0), min_size=j, max_size=j)))
    lim = Limits(v, a, None if jerk is None else np.array(jerk))
    assume(not (law == "3hump_ei" and mode.damping_ratio > 0.25))  # its refusal there: the test above
    tr = plan(law, start, target, lim, mode, 1e-3)
    assert tr.position.shape == (tr.t.size, j)
    check_end(tr, target)
    check_limits(tr, lim, law)


@settings(max_examples=150, deadline=None)
@given(law=st.sampled_from(FAST_LAWS), first=st.floats(-1.0, 1.0), second=st.floats(-1.0, 1.0),
       when=st.floats(0.0, 1.2), mode=modes,
       lim=st.builds(Limits, st.floats(0.2, 3.0), st.floats(1.0, 20.0), st.one_of(st.none(), st.floats(20.0, 500.0))))
def test_streamer_preemption_holds_limits_and_ends_at_rest(law, first, second, when, mode, lim):
    assume(not (law == "3hump_ei" and mode.damping_ratio > 0.25))  # its refusal there: the first test
    s = SetpointStreamer(law, 0.0, lim, mode, 1e-3)
    info = s.set_goal(first)
    samples = []
    for _ in range(int(when * (info.end_tick + 1))):
        samples.append(s.step())
    s.set_goal(second)
    while s.is_moving:
        samples.append(s.step())
    samples.append(s.step())
    p = np.array([x[0][0] for x in samples])
    v = np.array([x[1][0] for x in samples])
    a = np.array([x[2][0] for x in samples])
    assert np.all(np.isfinite(p)) and np.all(np.isfinite(v)) and np.all(np.isfinite(a))
    assert p[-1] == second and v[-1] == 0.0 and a[-1] == 0.0
    if law != "um_zv":
        assert np.max(np.abs(v)) <= lim.max_velocity * (1 + REL)
        assert np.max(np.abs(a)) <= lim.max_acceleration * (1 + REL)
        promised = plan(law, 0.0, first, lim, mode, 1e-3).metadata["promises"]
        if lim.max_jerk is not None and "jerk" in promised and a.size > 1:
            assert np.max(np.abs(np.diff(a))) <= lim.max_jerk * 1e-3 * (1 + REL)
