"""TwoMassAxis: defaults, physics sanity, identification of its mode, batch vs streaming, options."""

from __future__ import annotations

import math
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
from sim_moves import trapezoid

import flexaxis_sim.plant.two_mass as two_mass
from flexaxis_sim.measure.identification import identify_mode
from flexaxis_sim.plant import (
    AxisParameters,
    ReducedModel,
    TwoMassAxis,
    TwoMassParameters,
    closed_loop_mode,
    tune_transmission,
)
from flexaxis_sim.plant.lti import ZohSystem, poles_with_round_off

DT = 1e-3


@pytest.fixture(scope="module")
def move():
    return trapezoid(0.9, 2.0, 4.0, DT, duration=5.0)


def test_default_closed_loop_mode_is_the_papers() -> None:
    nominal = AxisParameters()
    f, zeta = TwoMassAxis().closed_loop_mode()
    assert f == pytest.approx(nominal.frequency_hz, rel=1e-6)
    assert zeta == pytest.approx(nominal.damping_ratio, rel=1e-6)
    assert (nominal.kv, nominal.kfv) == (TwoMassParameters().kv, TwoMassParameters().kfv)


def test_tune_transmission_reproduces_defaults_and_other_modes() -> None:
    tuned = tune_transmission(9.8, 0.0132)
    defaults = TwoMassParameters()
    assert tuned.stiffness_n_per_m == pytest.approx(defaults.stiffness_n_per_m, rel=1e-8)
    assert tuned.damping_ns_per_m == pytest.approx(defaults.damping_ns_per_m, rel=1e-6)
    other = tune_transmission(14.0, 0.03)
    assert closed_loop_mode(other) == pytest.approx((14.0, 0.03), rel=1e-7)
    with pytest.raises(ValueError, match="damping_ratio"):
        tune_transmission(9.8, 0.001)  # the velocity loop alone already damps more


def test_tune_transmission_holds_against_the_poles_round_off(monkeypatch) -> None:
    """Another platform's rounding scatters the computed mode by about the pole's round-off (2.5e-13 relative for
    this loop, two_mass._pole_round_off): a valid request is still tuned, an invalid one still refused."""
    exact = two_mass.closed_loop_mode
    for seed in range(8):
        rng = np.random.default_rng(seed)

        def rounded(axis, stiffness_scale=1.0, rng=rng):
            f, z = exact(axis, stiffness_scale)
            e = rng.uniform(-1.0, 1.0, 2) * 2e-13
            return f * (1.0 + e[0]), z * (1.0 + e[1])

        monkeypatch.setattr(two_mass, "closed_loop_mode", rounded)
        for f, zeta in [(9.8, 0.0132), (14.0, 0.03), (6.0, 0.05)]:
            # 1e-8: the solver's 1e-9 on f/f0 − 1 and 10·(ζ − ζ0), far above the 2e-13 scatter
            assert exact(tune_transmission(f, zeta)) == pytest.approx((f, zeta), rel=1e-8)
        with pytest.raises(ValueError, match="damping_ratio 0.001 is below"):
            tune_transmission(9.8, 0.001)


def test_tune_transmission_accepts_the_loops_own_damping() -> None:
    """At the damping the velocity loop alone gives (c = 0), the computed c lands within round-off of 0 on either
    side: the configuration is valid and tuned with c = 0 (on either side of zero, not refused)."""
    undamped = replace(TwoMassParameters(), damping_ns_per_m=0.0)
    f, zeta = closed_loop_mode(undamped)
    tuned = tune_transmission(f, zeta)
    assert tuned.damping_ns_per_m == pytest.approx(0.0, abs=1e-6)  # N·s/m, of 26.6 at the defaults
    assert tuned.stiffness_n_per_m == pytest.approx(undamped.stiffness_n_per_m, rel=1e-8)


def test_poles_with_round_off_bound_what_rounding_moves() -> None:
    """The margin covers a pole's computed distance from where it is (an undamped pair on the imaginary axis, in a
    badly scaled similar matrix) and stays a round-off: far below the poles the checks must tell apart."""
    w = 2 * math.pi * 9.8
    scale = np.diag([1.0, 1e4, 1e-3, 1.0])
    a = scale @ np.array([[0, w, 0, 0], [-w, 0, 1.0, 0], [0, 0, -14.0, 0], [0, 0, 3.0, -40.0]]) @ np.linalg.inv(scale)
    poles, errors = poles_with_round_off(a)
    for p, e in zip(poles, errors):
        exact = min([1j * w, -1j * w, -14.0, -40.0], key=lambda q: abs(q - p))
        assert abs(p - exact) <= e <= 1e-12 * abs(exact)
    default = two_mass.closed_loop_matrices(TwoMassParameters(), TwoMassParameters().stiffness_n_per_m)[0]
    assert two_mass._pole_round_off(default) < 1e-12  # 2.5e-13: the margin tune_transmission allows is 100x this


@pytest.mark.parametrize("scale", [0.7, 1.0, 1.3])
@pytest.mark.parametrize("kfv", [0.0, 1.0])
def test_identification_on_simulated_move_finds_the_mode(move, scale: float, kfv: float) -> None:
    axis = TwoMassAxis(stiffness_scale=scale, kfv=kfv)
    f_true, zeta_true = axis.closed_loop_mode()
    motor = axis.simulate(move, DT)  # quantised encoder
    after = move.t >= move.final_time
    mode = identify_mode(move.t[after], move.position[after] - motor[after])
    assert mode.frequency_hz == pytest.approx(f_true, rel=0.02)
    assert mode.damping_ratio == pytest.approx(zeta_true, rel=0.20)
    if scale == 1.0:
        assert mode.frequency_hz == pytest.approx(9.8, rel=0.02)
        assert mode.damping_ratio == pytest.approx(0.0132, rel=0.20)
    assert mode.frequency_std_hz < 0.02 * f_true


def test_static_gain_is_one() -> None:
    axis = TwoMassAxis(encoder_counts_per_rev=0)
    system = axis.discrete_system(DT)
    gain = system.c @ np.linalg.solve(np.eye(system.n_states) - system.ad, system.bd[:, 0])
    np.testing.assert_allclose(gain, [1.0, 1.0], atol=1e-9)
    response = axis.simulate_outputs(np.full(30000, 0.1), DT, initial_position=0.0)
    assert response.motor_position[-1] == pytest.approx(0.1, abs=1e-7)
    assert response.load_position[-1] == pytest.approx(0.1, abs=1e-7)


def test_stiff_velocity_loop_reduces_to_eq1() -> None:
    """With an (almost) ideal velocity loop the load follows eq. (1) with w = sqrt(k/m_l)."""
    p = TwoMassParameters()
    axis = TwoMassAxis(velocity_gain_nms_per_rad=200.0, current_time_constant_s=1e-6, encoder_counts_per_rev=0)
    w = math.sqrt(p.stiffness_n_per_m / p.load_mass_kg)
    zeta = p.damping_ns_per_m / (2 * math.sqrt(p.stiffness_n_per_m * p.load_mass_kg))
    f, z = axis.closed_loop_mode()
    assert f == pytest.approx(w / (2 * math.pi), rel=2e-3)
    assert z == pytest.approx(zeta, rel=0.05)
    move = trapezoid(0.9, 2.0, 4.0, 1e-4, duration=3.0)
    load = axis.simulate(move, 1e-4, output="load")
    reduced = ReducedModel(w / (2 * math.pi), zeta, p.kv, p.kfv).simulate(move.position, 1e-4)
    error_scale = np.max(np.abs(move.position - reduced))
    assert np.max(np.abs(load - reduced)) < 0.02 * error_scale


def test_free_response_energy_decays() -> None:
    axis = TwoMassAxis()
    p = axis.parameters
    a, b, _ = axis.continuous_model()
    assert np.all(np.linalg.eigvals(a).real < 0)
    full = ZohSystem.from_continuous(a, b, np.eye(6), DT)
    x0 = np.array([[0.0, 0.0, 1e-3, 0.0, 0.0, 0.0]])  # load displaced 1 mm, no input
    x = full.simulate(np.zeros((3, 1, 20000)), x0)[:, 0, :]
    energy = 0.5 * (p.motor_mass_kg * x[1] ** 2 + p.load_mass_kg * x[3] ** 2 + p.stiffness_n_per_m * (x[0] - x[2]) ** 2)
    period = int(round(1 / (axis.mode_frequency_hz * DT)))
    peaks = energy[: (energy.size // period) * period].reshape(-1, period).max(axis=1)
    assert np.all(np.diff(peaks) < 0)
    assert peaks[-1] < 1e-6 * peaks[0]


@pytest.mark.parametrize("carry", ["position", "velocity", "all"])
def test_stepper_matches_batch_exactly(move, carry: str) -> None:
    axis = TwoMassAxis(kfa=1.0)
    reference = SimpleNamespace(
        position=move.position,
        velocity=move.velocity if carry != "position" else None,
        acceleration=move.acceleration if carry == "all" else None,
    )
    batch = axis.simulate_outputs(reference, DT)
    stepper = axis.stepper(DT, initial_position=0.0)
    streamed = [
        stepper.step(p, None if reference.velocity is None else v, None if reference.acceleration is None else a)
        for p, v, a in zip(move.position, move.velocity, move.acceleration)
    ]
    assert np.array_equal([s.motor_position for s in streamed], batch.motor_position)
    assert np.array_equal([s.load_position for s in streamed], batch.load_position)


def test_missing_velocity_is_the_backward_difference(move) -> None:
    axis = TwoMassAxis(kfa=0.5)
    derived_v = np.diff(move.position, prepend=0.0) / DT
    derived_a = np.diff(derived_v, prepend=0.0) / DT
    implicit = axis.simulate(move.position, DT)
    explicit = axis.simulate(SimpleNamespace(position=move.position, velocity=derived_v, acceleration=derived_a), DT)
    assert np.array_equal(implicit, explicit)


def test_batch_of_references_equals_single_runs(move) -> None:
    axis = TwoMassAxis()
    other = 0.3 - 0.5 * move.position
    both = axis.simulate(np.stack([move.position, other]), DT)
    assert np.array_equal(both[0], axis.simulate(move.position, DT))
    assert np.array_equal(both[1], axis.simulate(other, DT))


NONLINEAR = dict(torque_limit_nm=1.2, coulomb_friction_n=15.0, stiffness_variation=0.3)


def test_nonlinear_stepper_matches_batch_exactly() -> None:
    move = trapezoid(0.9, 2.0, 4.0, DT, duration=2.5)
    axis = TwoMassAxis(**NONLINEAR)
    batch = axis.simulate_outputs(move, DT)
    stepper = axis.stepper(DT)
    streamed = [stepper.step(p, v, a) for p, v, a in zip(move.position, move.velocity, move.acceleration)]
    assert np.array_equal([s.motor_position for s in streamed], batch.motor_position)
    assert np.array_equal([s.load_position for s in streamed], batch.load_position)


def test_nonlinear_path_equals_linear_path_when_no_limit_is_reached(move) -> None:
    linear = TwoMassAxis(encoder_counts_per_rev=0).simulate_outputs(move, DT)
    per_step = TwoMassAxis(encoder_counts_per_rev=0, torque_limit_nm=1e3).simulate_outputs(move, DT)
    np.testing.assert_allclose(per_step.motor_position, linear.motor_position, atol=1e-9)
    np.testing.assert_allclose(per_step.load_position, linear.load_position, atol=1e-9)


def test_torque_saturation_bounds_the_centre_of_mass_acceleration() -> None:
    move = trapezoid(0.5, 2.0, 4.0, DT, duration=6.0)
    p = TwoMassParameters()
    m_total = p.motor_mass_kg + p.load_mass_kg
    limit_nm = 0.8  # the move needs m_total * 4 m/s^2 * r = 1.39 N m
    outputs = {}
    for torque in (math.inf, limit_nm):
        r = TwoMassAxis(encoder_counts_per_rev=0, torque_limit_nm=torque).simulate_outputs(move, DT)
        centre = (p.motor_mass_kg * r.motor_position + p.load_mass_kg * r.load_position) / m_total
        outputs[torque] = (np.max(np.abs(np.diff(centre, 2))) / DT**2, r)
    bound = limit_nm / p.transmission_m_per_rad / m_total
    assert outputs[math.inf][0] > 1.1 * bound
    assert outputs[limit_nm][0] <= bound * (1 + 1e-6)
    saturated = outputs[limit_nm][1]
    assert saturated.motor_position[-1] == pytest.approx(0.5, abs=1e-4)  # frozen integrator: it still settles


def test_coulomb_friction_leaves_a_static_load_error() -> None:
    move = trapezoid(0.9, 2.0, 4.0, DT, duration=6.0)
    friction = 30.0
    axis = TwoMassAxis(encoder_counts_per_rev=0, coulomb_friction_n=friction)
    r = axis.simulate_outputs(move, DT)
    deflection_bound = friction / axis.stiffness_n_per_m
    assert abs(r.motor_position[-1] - r.load_position[-1]) <= deflection_bound * (1 + 1e-6)
    assert abs(r.motor_position[-1] - 0.9) < 1e-6  # the PI loop brings the motor home
    assert abs(0.9 - r.load_position[-1]) > 0.1 * deflection_bound  # the load stays off by a static error
    assert np.ptp(r.load_position[-500:]) < 1e-9  # and it sticks


def test_stiffness_varying_with_position_moves_the_mode() -> None:
    move = trapezoid(0.9, 2.0, 4.0, DT, duration=5.0)
    axis = TwoMassAxis(stiffness_variation=0.3)
    motor = axis.simulate(move, DT)
    after = move.t >= move.final_time
    found = identify_mode(move.t[after], move.position[after] - motor[after])
    expected, _ = TwoMassAxis(stiffness_scale=1 + 0.3 * (0.9 - 0.5)).closed_loop_mode()
    assert found.frequency_hz == pytest.approx(expected, rel=5e-3)
    assert found.frequency_hz > 1.04 * axis.closed_loop_mode()[0]


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"load_mass_kg": 0.0}, "load_mass_kg"),
        ({"stiffness_n_per_m": -1.0}, "stiffness_n_per_m"),
        ({"damping_ns_per_m": float("nan")}, "damping_ns_per_m"),
        ({"kv": 0.0}, "kv"),
        ({"torque_limit_nm": 0.0}, "torque_limit_nm"),
        ({"encoder_counts_per_rev": -4}, "encoder_counts_per_rev"),
        ({"stiffness_variation": 2.5}, "stiffness_variation"),
        ({"stiffness_scale": 0.0}, "stiffness_scale"),
        ({"no_such_parameter": 1.0}, "no_such_parameter"),
    ],
)
def test_bad_parameters_raise(kwargs: dict, word: str) -> None:
    with pytest.raises(ValueError, match=word):
        TwoMassAxis(**kwargs)


def test_bad_inputs_raise() -> None:
    axis = TwoMassAxis()
    with pytest.raises(ValueError, match="dt"):
        axis.simulate(np.zeros(10), 0.05)
    with pytest.raises(ValueError, match="reference.velocity"):
        axis.simulate(SimpleNamespace(position=np.zeros(10), velocity=np.zeros(9)), DT)
    with pytest.raises(ValueError, match="reference.position"):
        axis.simulate(SimpleNamespace(position=[0.0, float("inf")]), DT)
    with pytest.raises(ValueError, match="output"):
        axis.simulate(np.zeros(10), DT, output="tool")
    with pytest.raises(ValueError, match="velocity"):
        axis.stepper(DT).step(0.0, float("nan"))
