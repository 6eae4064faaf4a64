"""Every closed form against a numerical simulation of the same case (eq. (1) simulated with scipy)."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
import ruckig
from planner_reference import law_residual

from flexaxis_planner import theory
from flexaxis_planner.bases.bangbang import size_bangbang
from flexaxis_planner.bases.smooth import SMOOTH_LAWS
from flexaxis_planner.filters import Box
from flexaxis_planner.laws import plan
from flexaxis_planner.machine import Limits, Mode

F = 9.8
DT = 1e-4
BIG_V = 100.0  # velocity limit that never binds

# Tolerances of every closed form against the simulation. The simulated reference (planner_reference) is exact
# for the samples joined linearly, up to round-off of about 1e-13 of the move; joining the samples linearly
# carries the mode at sinc²(ωΔt/2) of the continuous law (1 − 3.2e-6 at 9.8 Hz and 0.1 ms: `sampled`), and a
# knot between two samples (a step of the acceleration or the jerk) adds at most ω·|Δa|·Δt³/12 ≈ 2e-11 m. So
# each closed form, times sinc², holds to 1e-6 relative, or to 1e-10 m where it is at (or near) an exact zero.
REL = 1e-6
ABS_M = 1e-10


def sampled(closed: float, frequency_hz: float = F) -> float:
    """The closed form's residual as the samples joined linearly carry it: × sinc²(ωΔt/2)."""
    x = math.pi * frequency_hz * DT
    return closed * (math.sin(x) / x) ** 2


@pytest.mark.parametrize("distance", [0.05, 0.3, 0.9, 2.0])
def test_bangbang_sinc_squared(distance):
    tr = plan("bangbang", 0.0, distance, Limits(BIG_V, 4.0), dt=DT)
    sim = law_residual(tr.position, DT, tr.duration_s, F) / distance
    assert sim == pytest.approx(sampled(theory.bangbang_residual_ratio(tr.duration_s, F)), rel=REL, abs=ABS_M / distance)


@pytest.mark.parametrize("distance, v_max", [(0.9, 1.0), (0.9, 1.5), (2.0, 0.7)])
def test_trapezoid_residual_amplitude(distance, v_max):
    tr = plan("bangbang", 0.0, distance, Limits(v_max, 4.0), dt=DT)
    base = size_bangbang(distance, v_max, 4.0)
    sim = law_residual(tr.position, DT, tr.duration_s, F)
    closed = theory.trapezoid_residual_amplitude(4.0, base.plateau_s, base.coast_s, F)
    assert sim == pytest.approx(sampled(closed), rel=REL, abs=ABS_M)


def _smooth_with_duration(law: str, tau: float, distance: float = 0.5):
    """Plan ``law`` so that its duration is tau mode periods (the acceleration limit binds)."""
    duration = tau / F
    a = SMOOTH_LAWS[law].peak_acceleration * distance / duration**2
    return plan(law, 0.0, distance, Limits(BIG_V, a), dt=DT)


@pytest.mark.parametrize("law, formula", [("sine", theory.sine_law_residual_ratio),
                                          ("square_sine", theory.square_sine_residual_ratio),
                                          ("minjerk", theory.minjerk_residual_ratio)])
@pytest.mark.parametrize("tau", [0.6, 1.0, 1.5, 2.0, 2.7, 4.3])
def test_smooth_law_closed_forms(law, formula, tau):
    tr = _smooth_with_duration(law, tau)
    assert tr.duration_s * F == pytest.approx(tau, rel=1e-12)
    sim = law_residual(tr.position, DT, tr.duration_s, F) / 0.5
    assert sim == pytest.approx(sampled(formula(tr.duration_s, F)), rel=REL, abs=ABS_M / 0.5)


def test_printed_eq2_is_wrong_where_the_corrected_form_holds():
    tau = 1.0 + 1e-6
    printed = abs(math.sin(math.pi * tau / 2) / (math.pi * tau * (tau**2 - 1)))
    tr = _smooth_with_duration("sine", 1.0)
    sim = law_residual(tr.position, DT, tr.duration_s, F) / 0.5
    assert sim == pytest.approx(sampled(0.5), rel=REL)
    assert printed > 1e4 * sim


@pytest.mark.parametrize("kv, kfv", [(None, 0.0), (14.0, 0.0), (14.0, 7.0), (40.0, 20.0)])
@pytest.mark.parametrize("distance, tj_scale", [(0.9, 0.8), (0.9, 1.3), (0.04, 0.8), (0.3, 1.6)])
def test_eq5_jerk_law_in_the_servo_loop(kv, kfv, distance, tj_scale):
    """Eq. (5) with the closed-loop factor of eq. (1), against eq. (1) simulated, mistuned T_j."""
    tj = tj_scale / F
    tr = plan("jerk", 0.0, distance, Limits(2.0, 4.0), Mode(F), DT, jerk_time_s=tj)
    ta, tv, acc = theory.jerk_law_phases(distance, 2.0, 4.0, tj)
    assert tr.duration_s == pytest.approx(theory.jerk_law_cycle_time(tj, ta, tv), rel=1e-12)
    sim = law_residual(tr.position, DT, tr.duration_s, F, 0.0, kv, kfv)
    closed = theory.jerk_law_residual_amplitude(acc, tj, ta, tv, F, math.inf if kv is None else kv, kfv)
    # (0.3 m, 1.6/F: a residual of 1e-6 of the move, held to 1e-6 of itself: the reference's round-off is 1e-13.)
    assert sim == pytest.approx(sampled(closed), rel=REL, abs=ABS_M)


@pytest.mark.parametrize("tj_scale", [0.5, 0.9, 1.0, 1.4, 2.0, 2.5])
def test_jerk_law_follows_sinc_relative_to_its_base(tj_scale):
    tj = tj_scale / F
    tr = plan("jerk", 0.0, 0.9, Limits(2.0, 4.0), Mode(F), DT, jerk_time_s=tj)
    base = size_bangbang(0.9, 2.0, 4.0, tj).profile(0.0)
    t = np.arange(int(math.ceil(base.end_time / DT)) + 1) * DT
    r_base = law_residual(base.derivative(t, 0), DT, base.end_time, F)
    r = law_residual(tr.position, DT, tr.duration_s, F)
    x = 2 * math.pi * F * tj / 2
    # both sampled alike (sinc² cancels); the jerk steps between samples: ω·|Δa|·Δt³/12 ≈ 2e-11 m of r ≥ 2e-5 m
    assert r / r_base == pytest.approx(abs(math.sin(x) / x), abs=1e-6)
    assert abs(Box(tj).transfer(2j * math.pi * F)) == pytest.approx(abs(math.sin(x) / x), abs=1e-14)


def _paper_zv(a, w, w1, t):
    phi = math.pi * w / w1
    return a / (2 + 2 * t * t * w * w) * math.sqrt((1 + math.cos(phi) - t * w * math.sin(phi)) ** 2
                                                 + (t * w + t * w * math.cos(phi) + math.sin(phi)) ** 2)


def _paper_zvd(a, w, w1, t):
    phi = math.pi * w / w1
    c, s = math.cos(phi), math.sin(phi)
    return a / (2 + 2 * t * t * w * w) * math.sqrt((t * w + t * w * c + c * s + s) ** 2
                                                 + (1 + c + t * w * s + t * w * c * s) ** 2)


@pytest.mark.parametrize("name, closed", [("zv", theory.zv_closed_loop_residual), ("zvd", theory.zvd_closed_loop_residual)])
@pytest.mark.parametrize("ratio", [0.7, 0.9, 1.15, 1.6])
@pytest.mark.parametrize("kv, kfv", [(14.0, 0.0), (14.0, 7.0)])
def test_zv_zvd_closed_loop_formulas(name, closed, ratio, kv, kfv):
    """A·|ZV(jω)|·|L(jω)| and A·|ZVD(jω)|·|L(jω)| against eq. (1) simulated; A from the bang-bang base."""
    f_true = F * ratio
    tr = plan(name, 0.0, 0.9, Limits(BIG_V, 4.0), Mode(F), DT)
    base = size_bangbang(0.9, BIG_V, 4.0)
    unshaped = theory.trapezoid_residual_amplitude(4.0, base.plateau_s, base.coast_s, f_true)
    sim = law_residual(tr.position, DT, tr.duration_s, f_true, 0.0, kv, kfv)
    assert sim == pytest.approx(sampled(closed(unshaped, f_true, F, kv, kfv), f_true), rel=REL, abs=ABS_M)


@pytest.mark.parametrize("ratio", [0.7, 0.9, 1.15, 1.6])
def test_paper_zv_formula_agrees_and_paper_zvd_formula_does_not(ratio):
    w, w1, t = 2 * math.pi * F * ratio, 2 * math.pi * F, 1 / 14.0
    ours_zv = theory.zv_closed_loop_residual(1.0, F * ratio, F, kv=14.0)
    assert _paper_zv(1.0, w, w1, t) == pytest.approx(ours_zv, rel=1e-12)
    ours_zvd = theory.zvd_closed_loop_residual(1.0, F * ratio, F, kv=14.0)
    assert abs(_paper_zvd(1.0, w, w1, t) - ours_zvd) > 0.02 * ours_zvd


@pytest.mark.parametrize("w, kv, kfv", [(61.6, 14.0, 0.0), (61.6, 14.0, 7.0), (10.0, 40.0, 25.0)])
def test_closed_loop_factor_against_python_control(w, kv, kfv):
    servo = control.tf([kfv / kv, 1.0], [1.0 / kv, 1.0])
    assert theory.closed_loop_factor(w / (2 * math.pi), kv, kfv) == pytest.approx(abs(servo(1j * w)), rel=1e-12)


def _reached(tr) -> float:
    """Instant after which the sampled reference sits on the target (the reference stops)."""
    off = np.abs(tr.position - tr.position[-1]) > 1e-12
    return tr.t[np.flatnonzero(off)[-1] + 1]


@pytest.mark.parametrize("distance", [0.05, 0.3, 0.9])
@pytest.mark.parametrize("zeta", [0.0, 0.0132])
def test_cycle_times(distance, zeta):
    lim = Limits(BIG_V, 4.0)
    otg, inp, traj = ruckig.Ruckig(1), ruckig.InputParameter(1), ruckig.Trajectory(1)
    inp.current_position, inp.target_position = [0.0], [distance]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [BIG_V], [4.0], [math.inf]
    otg.calculate(inp, traj)
    assert theory.bangbang_cycle_time(distance, 4.0) == pytest.approx(traj.duration, rel=1e-9)
    for name, formula in (("zv", theory.zv_cycle_time), ("zvd", theory.zvd_cycle_time)):
        tr = plan(name, 0.0, distance, lim, Mode(F, zeta), 1e-5)
        assert formula(distance, 4.0, F, zeta) == pytest.approx(_reached(tr), abs=1.5e-5)  # the 1e-5 s grid
    t1 = 0.5 / (F * math.sqrt(1 - zeta**2))
    printed_zv = 0.5 * (math.sqrt(16 * distance / 4.0) - t1)
    assert abs(printed_zv - theory.zv_cycle_time(distance, 4.0, F, zeta)) > 0.04


def test_jerk_cycle_time_and_eq6_against_ruckig():
    tj = 1 / F
    otg, inp, traj = ruckig.Ruckig(1), ruckig.InputParameter(1), ruckig.Trajectory(1)
    inp.current_position, inp.target_position = [0.0], [0.9]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [2.0], [4.0], [theory.jerk_of_law(4.0, tj)]
    otg.calculate(inp, traj)
    ta, tv, acc = theory.jerk_law_phases(0.9, 2.0, 4.0, tj)
    assert acc == 4.0
    assert theory.jerk_law_cycle_time(tj, ta, tv) == pytest.approx(traj.duration, rel=1e-9)
    assert theory.jerk_of_law(4.0, tj) == pytest.approx(4.0 * F)
    tr = plan("jerk", 0.0, 0.9, Limits(2.0, 4.0), Mode(F), 1e-3)
    assert np.max(np.abs(tr.jerk)) == pytest.approx(theory.jerk_of_law(4.0, tj), rel=1e-12)
