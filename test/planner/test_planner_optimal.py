"""The time-optimal laws ``optimal`` (zero residual at the modes) and ``optimal_robust`` (the residual within a
tolerance over a band around every mode) against independent references.

- the bound: programmes formulated apart (node values of a piecewise-linear velocity or
  acceleration, Gauss-Legendre residual integrals, plain bisection on feasibility,
  ``planner_reference.zero_vibration_bound`` and ``band_bound``), and the paper's move numbers of the issues;
- the residual: eq. (1) simulated with scipy (first-order hold) and fitted after T_f
  (``law_residual``), and the closed-form staircase residual of the held samples (``held_residual``,
  ``band_residual_reference`` over a band);
- the limits: sampled and knot values, over random moves and limits.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from planner_reference import band_bound, band_residual_reference, held_residual, law_residual, zero_vibration_bound

from flexaxis_planner.bases.optimal import plan_zero_vibration
from flexaxis_planner.joint_tuning import PerJoint
from flexaxis_planner.laws import plan
from flexaxis_planner.machine import Limits, Mode
from flexaxis_planner.streamer import SetpointStreamer

MODE = Mode(9.8, 0.0132)
PAPER = Limits(2.0, 4.0)
DT = 1e-3


@pytest.fixture(scope="module")
def bounds() -> dict[tuple[str, float | None], float]:
    out = {}
    for jerk in (None, 100.0):
        out[("optimal", jerk)] = zero_vibration_bound(0.9, 2.0, 4.0, jerk, [(9.8, 0.0132)], False,
                                                      lower=0.9, upper=1.2)
    return out


def test_independent_bound_matches_the_issue(bounds):
    assert bounds[("optimal", None)] == pytest.approx(0.951, abs=1e-3)


@pytest.mark.parametrize("law", ["optimal"])
@pytest.mark.parametrize("jerk", [None, 100.0])
def test_duration_within_half_a_percent_of_the_bound(bounds, law, jerk):
    traj = plan(law, 0.0, 0.9, Limits(2.0, 4.0, jerk), MODE, dt=DT)
    assert "fallback" not in traj.metadata
    bound = bounds[(law, jerk)]
    assert bound * (1 - 1e-3) <= traj.duration_s <= bound * 1.005
    assert traj.duration_s >= traj.metadata["lower_bound_s"]


@pytest.mark.parametrize("law", ["optimal"])
@pytest.mark.parametrize("jerk", [None, 100.0])
def test_residual_in_simulation_is_zero_at_the_design_mode(law, jerk):
    lim = Limits(2.0, 4.0, jerk)
    bang = plan("bangbang", 0.0, 0.9, PAPER, dt=DT)
    traj = plan(law, 0.0, 0.9, lim, MODE, dt=DT)
    for kv, kfv in ((None, 0.0), (14.0, 1.0)):
        ref = law_residual(bang.position, DT, bang.duration_s, 9.8, 0.0132, kv, kfv)
        ours = law_residual(traj.position, DT, traj.duration_s, 9.8, 0.0132, kv, kfv)
        assert ours < 1e-6 * ref
    assert held_residual(traj.position, DT, 9.8, 0.0132) < 1e-6 * held_residual(bang.position, DT, 9.8, 0.0132)


def _band(fraction: float = 0.2, mode: Mode = MODE) -> list[tuple[float, float, float]]:
    return [(mode.frequency_hz * (1 - fraction), mode.frequency_hz * (1 + fraction), mode.damping_ratio)]


def _worst(position: np.ndarray, bands: list[tuple[float, float, float]], a_max: float, count: int = 241) -> float:
    """The independent staircase residual over each band, ``count`` uniform frequencies (edges included)."""
    return max(float(np.max(band_residual_reference(position, DT, np.linspace(lo, hi, count), z, a_max)))
               for lo, hi, z in bands)


def test_the_plain_optimal_law_is_fragile_off_its_mode():
    """What ``optimal``'s docs say: zero residual at the mode, and 5 % off it more than ZV leaves (the issue's table)."""
    plain = plan("optimal", 0.0, 0.9, PAPER, MODE, dt=DT)
    zv = plan("zv", 0.0, 0.9, PAPER, MODE, dt=DT)
    assert _worst(plain.position, _band(0.05), 4.0) > 5 * _worst(zv.position, _band(0.05), 4.0)


@pytest.mark.parametrize("jerk", [None, 100.0])
@pytest.mark.parametrize("options", [{}, {"tolerance": 0.134}, {"tolerance": 0.026, "band_fraction": 0.1}])
def test_robust_law_holds_the_tolerance_over_the_band_on_the_streamed_samples(jerk, options):
    """The issue's check: 241 frequencies across the band, each within the tolerance with 1e-3 slack, computed
    apart from the planner on the samples as streamed (fails on main: the option tolerance was unknown, and the
    zero-derivative law leaves 2.6 over ±20 %)."""
    lim = Limits(2.0, 4.0, jerk)
    traj = plan("optimal_robust", 0.0, 0.9, lim, MODE, dt=DT, **options)
    assert "fallback" not in traj.metadata
    tol = options.get("tolerance", 0.05)
    assert _worst(traj.position, _band(options.get("band_fraction", 0.2)), 4.0) <= tol * (1 + 1e-3)
    assert np.max(np.abs(traj.velocity)) <= 2.0 * (1 + 1e-9) and np.max(np.abs(traj.acceleration)) <= 4.0 * (1 + 1e-9)
    if jerk is not None:
        assert np.max(np.abs(np.diff(traj.acceleration))) <= jerk * DT * (1 + 1e-9)
    assert traj.position[-1] == 0.9 and traj.velocity[-1] == 0.0
    # the shortest move within the bound: shorter than SI and ZVD, longer than the zero-residual law
    assert traj.duration_s < plan("si", 0.0, 0.9, lim, MODE, dt=DT).duration_s
    assert traj.duration_s > plan("optimal", 0.0, 0.9, lim, MODE, dt=DT).duration_s


@pytest.mark.parametrize(("shaper", "fraction"), [("si", 0.2), ("ei", 0.2), ("zvd", 0.1)])
def test_at_a_shapers_own_band_residual_the_robust_law_is_five_percent_shorter(shaper, fraction):
    """The issue's numbers: SI's (EI's) worst residual over ±20 %, ZVD's over ±10 %: at least 5 % less time."""
    shaped = plan(shaper, 0.0, 0.9, PAPER, MODE, dt=DT)
    worst = _worst(shaped.position, _band(fraction), 4.0)
    ours = plan("optimal_robust", 0.0, 0.9, PAPER, MODE, dt=DT, tolerance=worst, band_fraction=fraction)
    assert _worst(ours.position, _band(fraction), 4.0) <= worst * (1 + 1e-3)
    assert ours.duration_s <= 0.95 * shaped.duration_s


def test_robust_law_is_within_half_a_percent_of_an_independent_bound():
    """``band_bound`` relaxes the circle to a 16-gon around it at 41 frequencies (a lower bound up to its own
    discretisation: 120 velocity nodes, 7.9 ms); the planner's ~70 intervals and its 1e-3 root bracket add less
    than 0.5 % (the issue's bound)."""
    ours = plan("optimal_robust", 0.0, 0.9, PAPER, MODE, dt=DT, tolerance=0.134)
    bound = band_bound(0.9, 2.0, 4.0, _band(0.2), 0.134, nodes=120, frequencies=41, sides=16, lower=0.95,
                       upper=1.1, relative_tolerance=1e-3)
    assert bound * 0.995 <= ours.duration_s <= bound * 1.005


def test_robust_law_options_are_checked_and_named():
    with pytest.raises(ValueError, match="tolerance"):
        plan("optimal_robust", 0.0, 0.9, PAPER, MODE, dt=DT, tolerance=1.5)
    with pytest.raises(ValueError, match="band_fraction"):
        plan("optimal_robust", 0.0, 0.9, PAPER, MODE, dt=DT, band_fraction=0.0)
    with pytest.raises(ValueError, match="band_hz"):
        plan("optimal_robust", 0.0, 0.9, PAPER, MODE, dt=DT, band_hz=(1.0, 2.0))
    with pytest.raises(ValueError, match="either band_hz or band_fraction"):
        plan("optimal_robust", 0.0, 0.9, PAPER, MODE, dt=DT, band_hz=(9.0, 11.0), band_fraction=0.1)
    with pytest.raises(ValueError, match="intervals"):
        plan("optimal", 0.0, 0.9, PAPER, MODE, dt=DT, tolerance=0.1)


def test_robust_law_band_hz_and_per_joint_tolerances_finish_together():
    modes = [MODE, Mode(15.0, 0.02)]
    traj = plan("optimal_robust", [0.0, 0.2], [0.9, -0.1], Limits([2.0, 1.0], [4.0, 3.0]), PerJoint(modes), dt=DT,
                tolerance=[0.1, 0.05])
    assert traj.position.shape[1] == 2 and "fallback" not in traj.metadata
    np.testing.assert_array_equal(traj.position[-1], [0.9, -0.1])
    alone = [plan("optimal_robust", s, g, Limits(v, a), m, dt=DT, tolerance=t).duration_s
             for s, g, v, a, m, t in ((0.0, 0.9, 2.0, 4.0, modes[0], 0.1), (0.2, -0.1, 1.0, 3.0, modes[1], 0.05))]
    assert traj.duration_s == pytest.approx(max(alone), abs=1.5 * DT)
    assert _worst(traj.position[:, 0], _band(0.2, modes[0]), 4.0) <= 0.1 * (1 + 1e-3)
    assert _worst(traj.position[:, 1], _band(0.2, modes[1]), 3.0) <= 0.05 * (1 + 1e-3)
    narrow = plan("optimal_robust", 0.0, 0.9, PAPER, MODE, dt=DT, band_hz=(9.3, 10.3))
    assert _worst(narrow.position, [(9.3, 10.3, 0.0132)], 4.0) <= 0.05 * (1 + 1e-3)
    assert narrow.duration_s < plan("optimal_robust", 0.0, 0.9, PAPER, MODE, dt=DT).duration_s


def test_multi_joint_moves_finish_together_each_without_residual():
    modes = [MODE, Mode(15.0, 0.02)]
    traj = plan("optimal", [0.0, 0.2, 0.5], [0.9, -0.1, 0.5], Limits([2.0, 1.0, 1.0], [4.0, 3.0, 3.0]), modes, dt=DT)
    single = [plan("optimal", s, g, Limits(v, a), modes, dt=DT).duration_s
              for s, g, v, a in ((0.0, 0.9, 2.0, 4.0), (0.2, -0.1, 1.0, 3.0))]
    assert traj.duration_s == pytest.approx(max(single), rel=1e-9)
    np.testing.assert_array_equal(traj.position[-1], [0.9, -0.1, 0.5])
    np.testing.assert_array_equal(traj.position[:, 2], 0.5)
    bang = plan("bangbang", 0.0, 0.9, PAPER, dt=DT)
    for j in range(2):
        for f, z in ((9.8, 0.0132), (15.0, 0.02)):
            assert held_residual(traj.position[:, j], DT, f, z) < 1e-6 * held_residual(bang.position, DT, f, z)


def _sampled(prof, dt: float) -> np.ndarray:
    """A base's positions sampled every ``dt`` up to its end."""
    t = np.arange(int(np.ceil(prof.duration_s / dt - 1e-9)) + 1) * dt
    return prof.profile(0.0).derivatives(np.minimum(t, prof.duration_s), 1)[0]


def test_modes_per_joint_each_joint_cancels_its_own_modes_and_they_finish_together():
    own = [[(9.8, 0.0132)], [(4.0, 0.05), (15.0, 0.02)]]
    lims = [Limits(2.0, 4.0), Limits(1.0, 3.0)]
    move = plan_zero_vibration([0.9, -0.3], lims, own, robust=False, intervals=60, sample_period_s=DT)
    assert move.failure is None
    assert [p.duration_s for p in move.profiles] == [move.duration_s] * 2
    bang = plan("bangbang", 0.0, 0.9, PAPER, dt=DT).position
    for prof, modes in zip(move.profiles, own):
        x = _sampled(prof, DT)
        assert x[-1] == pytest.approx(prof.distance, abs=1e-12)
        for f, z in modes:
            assert held_residual(x, DT, f, z) < 1e-6 * held_residual(bang, DT, f, z)
    # joint 0 alone at its own mode is the shortest: it leaves 4 Hz on joint 1 as it is
    alone = plan_zero_vibration([0.9], lims[:1], own[0], robust=False, intervals=60, sample_period_s=DT)
    assert move.duration_s >= alone.duration_s
    x0 = _sampled(move.profiles[0], DT)
    assert held_residual(x0, DT, 4.0, 0.05) > 1e-3 * held_residual(bang, DT, 4.0, 0.05)


def test_shared_modes_are_the_per_joint_form_with_the_same_list_bit_for_bit():
    shared = [(9.8, 0.0132), (15.0, 0.02)]
    lims = [Limits(2.0, 4.0), Limits(1.0, 3.0)]
    a = plan_zero_vibration([0.9, -0.3], lims, shared, robust=True, intervals=60, sample_period_s=DT)
    b = plan_zero_vibration([0.9, -0.3], lims, [shared, shared], robust=True, intervals=60, sample_period_s=DT)
    assert a.duration_s == b.duration_s
    for p, q in zip(a.profiles, b.profiles):
        np.testing.assert_array_equal(p.levels, q.levels)
        np.testing.assert_array_equal(p.edges, q.edges)


def test_modes_per_joint_must_match_the_joints():
    with pytest.raises(ValueError, match="one list of pairs per joint"):
        plan_zero_vibration([0.9, 0.1], [PAPER, PAPER], [[(9.8, 0.0)]], robust=False, intervals=60,
                            sample_period_s=None)
    with pytest.raises(ValueError, match=r"modes\[1\]"):
        plan_zero_vibration([0.9, 0.1], [PAPER, PAPER], [[(9.8, 0.0)], [9.8]], robust=False, intervals=60,
                            sample_period_s=None)


@settings(max_examples=25, deadline=None)
@given(distance=st.floats(0.001, 2.0), v=st.floats(0.2, 3.0), a=st.floats(0.5, 10.0),
       jerk=st.one_of(st.none(), st.floats(5.0, 500.0)), f=st.floats(2.0, 30.0), z=st.floats(0.0, 0.2),
       robust=st.booleans(), sign=st.sampled_from([-1.0, 1.0]))
@example(distance=1.0, v=1.0, a=0.5, jerk=None, f=18.0, z=0.125, robust=True, sign=-1.0)  # long against the period
@example(distance=2.0, v=0.2, a=0.5, jerk=None, f=30.0, z=0.0, robust=True, sign=1.0)  # the longest, fastest mode
@example(distance=2.0, v=0.2, a=10.0, jerk=5.0, f=30.0, z=0.2, robust=True, sign=1.0)
@example(distance=2.0, v=3.0, a=0.5, jerk=500.0, f=2.0, z=0.0, robust=True, sign=-1.0)
@example(distance=0.001, v=1.0, a=4.0, jerk=None, f=2.0, z=0.0, robust=True, sign=-1.0)  # short move, slow mode
@example(distance=1.9, v=0.2, a=2.44, jerk=304.0, f=2.0, z=0.0, robust=True, sign=1.0)  # bang-bang cancels: the floor alone
def test_never_breaks_a_limit_and_cancels_the_mode(distance, v, a, jerk, f, z, robust, sign):
    law = "optimal_robust" if robust else "optimal"
    lim = Limits(v, a, jerk)
    traj = plan(law, 0.1, 0.1 + sign * distance, lim, Mode(f, z), dt=DT)
    fallback = traj.metadata.get("fallback")
    if fallback is not None:  # only the documented limits of the programme (its size, its time budget)
        assert "intervals" in fallback["reason"] or "time_budget_s" in fallback["reason"], fallback
    assert np.max(np.abs(traj.velocity)) <= v * (1 + 1e-9)
    assert np.max(np.abs(traj.acceleration)) <= a * (1 + 1e-9)
    if jerk is not None:
        assert np.max(np.abs(traj.jerk)) <= jerk * (1 + 1e-9)
        assert np.max(np.abs(np.diff(traj.acceleration))) <= jerk * DT * (1 + 1e-9)
    assert traj.position[-1] == 0.1 + sign * distance and traj.velocity[-1] == 0.0
    if fallback is None and robust:  # within the tolerance over ±20 % on the streamed samples
        assert _worst(traj.position, _band(0.2, Mode(f, z)), a) <= 0.05 * (1 + 1e-3)
    elif fallback is None:  # a fallback law cancels the mode by its own design, tested with it
        bang = plan("bangbang", 0.1, 0.1 + sign * distance, Limits(v, a), dt=DT)
        floor = 128 * np.finfo(float).eps * end_position_terms(traj, jerk is not None)
        assert held_residual(traj.position, DT, f, z) <= 1e-6 * held_residual(bang.position, DT, f, z) + floor


def end_position_terms(traj, jerk_limited: bool) -> float:
    """Σ|Δj_k|(T−t_k)³/6 (or Σ|Δa_k|(T−t_k)²/2 without a jerk limit): the absolute terms of the end position of a
    profile made of knots, whose round-off sets the last sample's step (``KnotProfile.closed`` cancels it there).

    A long, jerk-limited move has terms 1e6 times its distance (1.9 m, 9.8 s, 304 m/s³: 1.9e6), so the held residual's
    floor is a few ulps of them (measured 0.15-4.8 eps·S); 128 eps·S is the sum's worst case over ~128 knots.
    With bang-bang cancelling the mode by itself (T_f a whole number of periods) only this floor is left."""
    t = np.arange(traj.position.size) * DT
    if jerk_limited:
        jumps, power = np.abs(np.diff(np.concatenate([[0.0], traj.jerk]))), 3
    else:
        jumps, power = np.abs(np.diff(np.concatenate([[0.0], traj.acceleration]))), 2
    return float(np.sum(jumps * (t[-1] - t) ** power) / math.factorial(power))


def test_falls_back_with_a_reason():
    slow = plan("optimal", 0.0, 0.9, PAPER, MODE, dt=DT, time_budget_s=1e-9)
    assert slow.metadata["fallback"]["law"] == "zv"
    assert "time_budget_s" in slow.metadata["fallback"]["reason"]
    assert slow.duration_s == pytest.approx(plan("zv", 0.0, 0.9, PAPER, MODE, dt=DT).duration_s)
    # a mode at the servo rate: every held sample looks the same to it (z = e^{-p·dt} = 1), so the
    # held residual is the distance itself and no profile cancels it at any duration
    none = plan("optimal", 0.0, 0.9, PAPER, Mode(1.0 / DT, 0.0), dt=DT)
    assert none.metadata["fallback"]["law"] == "zv"
    assert "no zero-vibration profile" in none.metadata["fallback"]["reason"]
    # the robust law falls back on SI with its own tolerance and band
    slow = plan("optimal_robust", 0.0, 0.9, PAPER, MODE, dt=DT, time_budget_s=1e-9, tolerance=0.1, band_fraction=0.3)
    assert slow.metadata["fallback"]["law"] == "si"
    si = plan("si", 0.0, 0.9, PAPER, MODE, dt=DT, tolerance=0.1, band_fraction=0.3)
    assert slow.duration_s == si.duration_s
    np.testing.assert_array_equal(slow.position, si.position)


def test_bad_options_are_named():
    with pytest.raises(ValueError, match="intervals"):
        plan("optimal", 0.0, 0.9, PAPER, MODE, intervals=2)
    with pytest.raises(ValueError, match="mode is required"):
        plan("optimal", 0.0, 0.9, PAPER)


@pytest.mark.parametrize("jerk", [None, 100.0])
def test_streams_like_plan_and_preempts_without_jumps(jerk):
    lim = Limits(2.0, 4.0, jerk)
    traj = plan("optimal", 0.0, 0.9, lim, MODE, dt=DT)
    streamer = SetpointStreamer("optimal", 0.0, lim, MODE, DT)
    streamer.set_goal([0.9])
    out = np.array([streamer.step() for _ in range(traj.t.size)])[:, :, 0]
    np.testing.assert_allclose(out[:, 0], traj.position, rtol=0, atol=1e-12)
    streamer = SetpointStreamer("optimal", 0.0, lim, MODE, DT)
    streamer.set_goal([0.9])
    first = [streamer.step() for _ in range(400)]
    streamer.set_goal([0.1])
    rest = [streamer.step() for _ in range(3000)]
    p, v, a = (np.array([s[r][0] for s in first + rest]) for r in range(3))
    assert p[-1] == 0.1
    assert np.max(np.abs(v)) <= 2.0 * (1 + 1e-9) and np.max(np.abs(a)) <= 4.0 * (1 + 1e-9)
    assert np.max(np.abs(np.diff(p))) <= 2.0 * DT * (1 + 1e-9)
    if jerk is not None:
        assert np.max(np.abs(np.diff(a))) <= jerk * DT * (1 + 1e-6)


def test_a_move_needing_a_huge_programme_falls_back_instead_of_filling_the_memory():
    """19 s at 0.1 m/s with j_max 1055 m/s^3 (velocity tightening: 1.9 ms intervals) would need a 4 GiB matrix."""
    import resource

    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    tr = plan("optimal", 0.0, 1.886, Limits(0.1005, 11.28, 1055.0), Mode(57.4, 0.0555), 1e-3)
    assert tr.metadata["fallback"]["law"] == "zv"
    assert "intervals" in tr.metadata["fallback"]["reason"] and "more than" in tr.metadata["fallback"]["reason"]
    assert (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) * 1024 < 500e6  # ru_maxrss in KiB
    assert np.all(np.isfinite(tr.position)) and tr.position[-1] == pytest.approx(1.886)


def test_a_vanishing_move_falls_back_with_a_reason():
    tr = plan("optimal_robust", 0.0, 2e-177, Limits(2.0, 4.0, 100.0), Mode(9.8, 0.0132), 1e-3)
    assert tr.metadata["fallback"] == {"law": "si", "reason": "a 2e-177 m move is too short for the programme's scaling"}
    assert np.all(np.isfinite(tr.position))


def test_robust_law_plans_a_move_from_its_inputs_alone():
    """The same move planned first, or after other moves of the same band, is the same to round-off (the LP's
    warm-start basis may pick its vertex through another path: ~1e-15 of the move; an earlier version carried
    cuts from move to move, which changed the move itself)."""
    from flexaxis_planner.bases import optimal

    def fresh(distance: float) -> np.ndarray:
        return plan("optimal_robust", 0.0, distance, PAPER, MODE, dt=DT).position

    optimal._band_limited.cache_clear()
    first = fresh(0.9)
    optimal._band_limited.cache_clear()
    for other in (0.7, 0.8, 0.85):
        fresh(other)
    optimal._band_limited.cache_clear()
    np.testing.assert_allclose(fresh(0.9), first, rtol=0, atol=1e-12)
