"""ReducedModel (eq. (1)) against python-control, and its batch/streaming/physics contract."""

from __future__ import annotations

import math
from types import SimpleNamespace

import control
import numpy as np
import pytest
from sim_moves import min_jerk, trapezoid

from flexaxis_sim.plant import ReducedModel
from flexaxis_sim.plant.reference import TrajectoryBatch


def eq1_transfer_function(frequency_hz: float, zeta: float, kv: float, kfv: float) -> control.TransferFunction:
    """Eq. (1) written out directly from the paper."""
    w = 2 * math.pi * frequency_hz
    lag = control.tf([kfv / kv, 1.0], [1.0 / kv, 1.0])
    mode = control.tf([2 * zeta / w, 1.0], [1 / w**2, 2 * zeta / w, 1.0])
    return lag * mode


@pytest.mark.parametrize("dt", [1e-3, 1e-4])
@pytest.mark.parametrize("kfv", [0.0, 0.5, 1.0])
def test_matches_python_control_zoh(dt: float, kfv: float) -> None:
    move = trapezoid(0.9, 2.0, 4.0, dt, duration=3.0)
    model = ReducedModel(9.8, 0.0132, 14.0, kfv)
    ours = model.simulate(move.position, dt)
    discrete = control.c2d(control.ss(eq1_transfer_function(9.8, 0.0132, 14.0, kfv)), dt, method="zoh")
    theirs = control.forced_response(discrete, move.t, move.position).outputs
    assert ours.shape == move.position.shape
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-9)


def test_other_parameters_match_python_control() -> None:
    dt = 5e-4
    move = min_jerk(0.3, 0.4, dt, duration=1.5)
    model = ReducedModel(frequency_hz=23.0, damping_ratio=0.2, kv=40.0, kfv=0.3)
    discrete = control.c2d(control.ss(eq1_transfer_function(23.0, 0.2, 40.0, 0.3)), dt, method="zoh")
    theirs = control.forced_response(discrete, move.t, move.position).outputs
    np.testing.assert_allclose(model.simulate(move.position, dt), theirs, rtol=0, atol=1e-9)


def test_stepper_matches_batch_exactly() -> None:
    dt = 1e-3
    move = trapezoid(0.9, 2.0, 4.0, dt, duration=3.0)
    for kfv in (0.0, 1.0):
        model = ReducedModel(kfv=kfv)
        batch = model.simulate(move.position, dt)
        stepper = model.stepper(dt, initial_position=0.0)
        streamed = np.array([stepper.step(p).motor_position for p in move.position])
        assert np.array_equal(streamed, batch)
        stepper.reset(0.0)
        again = np.array([stepper.step(p).motor_position for p in move.position])
        assert np.array_equal(again, batch)


def test_batch_rows_equal_single_runs_and_objects() -> None:
    dt = 1e-3
    a = trapezoid(0.9, 2.0, 4.0, dt, duration=2.5).position
    b = min_jerk(-0.4, 0.7, dt, duration=2.5).position
    model = ReducedModel()
    both = model.simulate(np.stack([a, b]), dt)
    assert both.shape == (2, a.size)
    assert np.array_equal(both[0], model.simulate(a, dt))
    assert np.array_equal(both[1], model.simulate(b, dt))
    as_object = model.simulate(SimpleNamespace(position=a, velocity=np.zeros_like(a)), dt)
    assert np.array_equal(as_object, both[0])


def test_trajectory_batch_holds_each_reference_at_rest_on_its_target() -> None:
    dt = 1e-3
    short = trapezoid(0.9, 2.0, 4.0, dt, duration=1.5)
    long = min_jerk(-0.4, 0.7, dt, duration=2.5)
    moves = [short, long]
    samples = long.position.size + 10
    batch = TrajectoryBatch.stack(moves, samples)
    assert batch.samples == samples and batch.batched and batch.position.shape == (2, samples)
    n = short.position.size
    assert np.array_equal(batch.position[0, :n], short.position) and np.all(batch.position[0, n:] == short.position[-1])
    assert not np.any(batch.velocity[0, n:]) and not np.any(batch.acceleration[0, n:])
    model = ReducedModel()
    assert np.array_equal(model.simulate(batch, dt)[1], model.simulate(batch.position[1], dt))
    with pytest.raises(ValueError, match="samples must be >="):
        TrajectoryBatch.stack(moves, n)


def test_static_gain_and_offset_invariance() -> None:
    dt = 1e-3
    model = ReducedModel(kfv=0.0)
    step = np.full(20000, 0.25)
    y = model.simulate(step, dt, initial_position=0.0)
    assert y[0] == 0.0
    assert abs(y[-1] - 0.25) < 1e-9  # 20 s: the 0.0132 mode has decayed to ~1e-7 of its size
    move = trapezoid(0.9, 2.0, 4.0, dt, duration=2.0).position
    np.testing.assert_allclose(model.simulate(move + 0.05, dt), model.simulate(move, dt) + 0.05, atol=1e-12)


def test_free_mode_is_where_the_parameters_say() -> None:
    """An impulse-like kick rings at the damped frequency with the envelope exp(-zeta w t)."""
    dt = 1e-3
    f, zeta = 9.8, 0.0132
    model = ReducedModel(f, zeta, kv=14.0, kfv=1.0)  # kfv = 1: the output is the mode factor alone
    ref = np.zeros(6000)
    ref[0] = 1e-3
    y = model.simulate(ref, dt, initial_position=0.0)[100:]
    zero_up = np.flatnonzero((y[:-1] < 0) & (y[1:] >= 0))
    period = np.mean(np.diff(zero_up)) * dt
    w = 2 * math.pi * f
    assert period == pytest.approx(2 * math.pi / (w * math.sqrt(1 - zeta**2)), rel=1e-3)


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"frequency_hz": 0.0}, "frequency_hz"),
        ({"frequency_hz": -3.0}, "frequency_hz"),
        ({"frequency_hz": float("nan")}, "frequency_hz"),
        ({"damping_ratio": 1.0}, "damping_ratio"),
        ({"damping_ratio": -0.1}, "damping_ratio"),
        ({"kv": 0.0}, "kv"),
        ({"kv": float("inf")}, "kv"),
        ({"kfv": -1.0}, "kfv"),
    ],
)
def test_bad_parameters_raise(kwargs: dict, word: str) -> None:
    with pytest.raises(ValueError, match=word):
        ReducedModel(**kwargs)


def test_bad_dt_and_reference_raise() -> None:
    model = ReducedModel()
    ref = np.zeros(10)
    for dt in (0.0, -1e-3, float("nan"), 0.02):
        with pytest.raises(ValueError, match="dt"):
            model.simulate(ref, dt)
    bad = ref.copy()
    bad[3] = np.nan
    with pytest.raises(ValueError, match="reference"):
        model.simulate(bad, 1e-3)
    with pytest.raises(ValueError, match="reference"):
        model.simulate(np.zeros((2, 2, 2)), 1e-3)
    with pytest.raises(ValueError, match="position"):
        model.stepper(1e-3).step(float("nan"))


def test_own_matrix_exponential_matches_scipy() -> None:
    import scipy.linalg

    from flexaxis_sim.plant import TwoMassAxis
    from flexaxis_sim.plant.expm import expm
    from flexaxis_sim.plant.two_mass import closed_loop_matrices

    cases = [ReducedModel().continuous_model()[:2], ReducedModel(50.0, 0.5, 100.0, 0.3).continuous_model()[:2],
             TwoMassAxis().continuous_model()[:2], closed_loop_matrices(TwoMassAxis().parameters, 1e5, True)]
    rng = np.random.default_rng(0)
    for a, b in cases:
        n, m = b.shape
        for dt in (1e-3, 1e-4):
            augmented = np.zeros((n + m, n + m))
            augmented[:n, :n], augmented[:n, n:] = a, b
            ours, theirs = expm(augmented * dt), scipy.linalg.expm(augmented * dt)
            scale = np.max(np.abs(theirs), axis=0, keepdims=True) * np.max(np.abs(theirs), axis=1, keepdims=True)
            assert np.max(np.abs(ours - theirs) / np.sqrt(scale)) < 1e-11
    for _ in range(5):
        a = rng.standard_normal((6, 6)) * 3
        np.testing.assert_allclose(expm(a), scipy.linalg.expm(a), rtol=1e-11, atol=1e-13 * np.abs(scipy.linalg.expm(a)).max())
