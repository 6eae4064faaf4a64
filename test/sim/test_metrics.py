"""move_metrics: recovery of known amplitudes from synthetic signals, and closed forms against simulation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sim_moves import trapezoid

from flexaxis_sim.measure.metrics import move_metrics
from flexaxis_sim.plant import ReducedModel

F, ZETA, KV = 9.8, 0.0132, 14.0


def synthetic(amplitude: float, lag: float, static: float = 0.0, noise: float = 0.0, dt: float = 1e-3):
    """A smooth move to 0.5 m ending at T_f = 1 s; after T_f the error is static + lag exp + damped sinusoid."""
    t = np.arange(int(4.0 / dt)) * dt
    t_final = 1.0
    u = np.clip(t / t_final, 0, 1)
    reference = 0.5 * (10 * u**3 - 15 * u**4 + 6 * u**5)
    tau = np.clip(t - t_final, 0, None)
    w = 2 * math.pi * F
    error_after = (
        static
        + lag * np.exp(-KV * tau)
        + amplitude * np.exp(-ZETA * w * tau) * np.cos(w * math.sqrt(1 - ZETA**2) * tau + 0.4)
    )
    during = 0.004 * np.sin(math.pi * u) + lag * u**8  # an arbitrary following error, continuous at T_f
    error = np.where(t < t_final, during, error_after)
    rng = np.random.default_rng(3)
    position = reference - error - noise * rng.standard_normal(t.size)
    return t, reference, position


@pytest.mark.parametrize("known", [True, False])
@pytest.mark.parametrize(("amplitude", "lag"), [(5e-4, 0.0), (5e-4, 0.02), (2e-3, 1e-3)])
def test_residual_vibration_recovers_known_amplitude(known: bool, amplitude: float, lag: float) -> None:
    t, reference, position = synthetic(amplitude, lag, static=3e-5, noise=1e-6)
    mode = dict(frequency_hz=F, damping_ratio=ZETA, kv=KV) if known else {}
    m = move_metrics(t, reference, position, 0.5, **mode)
    assert m.t_final_s == pytest.approx(1.0, abs=1e-9)
    assert m.residual_vibration_m == pytest.approx(amplitude, rel=0.01)
    assert m.static_error_m == pytest.approx(3e-5, abs=2e-6)
    if lag > 0.01:
        # the maximum after T_f is mostly lag here: it is reported, but it is not the vibration
        assert m.max_error_after_m > 20 * m.residual_vibration_m
    if not known:
        assert m.mode_source == "identified"
        assert m.identified_frequency_hz == pytest.approx(F, rel=2e-3)
        assert m.identified_damping_ratio == pytest.approx(ZETA, rel=0.1)


def test_cycle_time_overshoot_and_following_error() -> None:
    dt = 1e-3
    t = np.arange(3000) * dt
    reference = np.where(t < 0.5, 0.0, np.minimum((t - 0.5) / 0.5, 1.0) * 0.2)  # starts moving after t = 0.5
    tau = np.clip(t - 1.0, 0, None)
    error = np.where(t < 1.0, 0.01 * np.sin(np.pi * np.clip((t - 0.5) / 0.5, 0, 1)), -5e-3 * np.exp(-tau / 0.1))
    position = reference - error
    m = move_metrics(t, reference, position, 0.2, frequency_hz=F, damping_ratio=ZETA)
    settle = 1.0 + 0.1 * math.log(5e-3 / 2e-4)  # |x - target| = 5 mm exp(-tau / 0.1) leaves the band
    assert m.settled
    assert m.move_start_s == pytest.approx(0.5, abs=dt)
    assert m.settle_time_s == pytest.approx(settle, abs=dt)
    assert m.cycle_time_s == pytest.approx(settle - 0.5, abs=2 * dt)
    assert m.overshoot_m == pytest.approx(5e-3, rel=1e-9)
    assert m.peak_following_error_m == pytest.approx(0.01, rel=1e-4)


def test_never_settled_and_negative_moves() -> None:
    dt = 1e-3
    t = np.arange(2000) * dt
    reference = -0.3 * np.minimum(t / 0.5, 1.0)
    position = reference + 1e-3  # stays 1 mm short: outside a 0.2 mm band to the end
    m = move_metrics(t, reference, position, -0.3, frequency_hz=F, damping_ratio=ZETA)
    assert not m.settled and math.isnan(m.cycle_time_s)
    assert m.overshoot_m == 0.0
    beyond = reference - 1e-3 * (t > 0.5)
    assert move_metrics(t, reference, beyond, -0.3, frequency_hz=F).overshoot_m == pytest.approx(1e-3)


def test_explicit_final_time_matches_detected() -> None:
    t, reference, position = synthetic(5e-4, 0.0)
    detected = move_metrics(t, reference, position, 0.5, frequency_hz=F, damping_ratio=ZETA)
    explicit = move_metrics(t, reference, position, 0.5, frequency_hz=F, damping_ratio=ZETA, t_final=1.0)
    assert detected.residual_vibration_m == pytest.approx(explicit.residual_vibration_m, rel=1e-12)
    window = move_metrics(t, reference, position, 0.5, frequency_hz=F, damping_ratio=ZETA, settle_s=0.5)
    assert window.residual_vibration_m == pytest.approx(5e-4, rel=1e-3)


def closed_form_residual_amplitude(model: ReducedModel, v_max: float, a_max: float, distance: float) -> float:
    """|2 Res_{s=p} G(s) X(s) e^{s T_f}| for eq. (1) and a continuous trapezoid, at the mode pole p.

    X(s) = a_max (1 - e^{-s T_a} - e^{-s (T_a + T_v)} + e^{-s T_f}) / s^3 (bang-bang acceleration).
    """
    t_a = min(v_max / a_max, math.sqrt(distance / a_max))
    t_v = distance / (a_max * t_a) - t_a
    t_f = 2 * t_a + t_v
    num, den = model.transfer_function()
    w = 2 * math.pi * model.frequency_hz
    p = complex(-model.damping_ratio * w, w * math.sqrt(1 - model.damping_ratio**2))
    residue = np.polyval(num, p) / np.polyval(np.polyder(den), p)
    x = a_max * (1 - np.exp(-p * t_a) - np.exp(-p * (t_a + t_v)) + np.exp(-p * t_f)) / p**3
    return float(abs(2 * residue * x * np.exp(p * t_f)))


@pytest.mark.parametrize("kfv", [0.0, 1.0])
@pytest.mark.parametrize("distance", [0.9, 0.25])
def test_residual_vibration_of_simulation_matches_closed_form(kfv: float, distance: float) -> None:
    dt = 1e-3
    move = trapezoid(distance, 2.0, 4.0, dt, duration=move_duration(distance))
    model = ReducedModel(F, ZETA, KV, kfv)
    position = model.simulate(move.position, dt)
    m = move_metrics(move.t, move.position, position, distance, frequency_hz=F, damping_ratio=ZETA, kv=KV)
    expected = closed_form_residual_amplitude(model, 2.0, 4.0, distance)
    assert m.residual_vibration_m == pytest.approx(expected, rel=0.01)
    identified = move_metrics(move.t, move.position, position, distance)
    assert identified.residual_vibration_m == pytest.approx(expected, rel=0.01)
    if kfv == 0.0:
        assert m.max_error_after_m > 3 * m.residual_vibration_m  # with kfv = 0 the lag dominates
    else:
        assert m.max_error_after_m == pytest.approx(m.residual_vibration_m, rel=0.05)


def move_duration(distance: float) -> float:
    return 2.0 + distance / 2.0 + 2.0


def test_bad_input_raises() -> None:
    t = np.arange(100) * 1e-3
    x = np.zeros(100)
    with pytest.raises(ValueError, match="shape"):
        move_metrics(t, x, x[:50], 0.0)
    with pytest.raises(ValueError, match="position"):
        move_metrics(t, x, np.full(100, np.nan), 0.0)
    with pytest.raises(ValueError, match="band"):
        move_metrics(t, x, x, 0.0, band=0.0)
    with pytest.raises(ValueError, match="damping_ratio"):
        move_metrics(t, x, x, 0.0, frequency_hz=9.8, damping_ratio=1.5)
    with pytest.raises(ValueError, match="frequency_hz"):
        move_metrics(t, x, x, 0.0, frequency_hz=-1.0)
    with pytest.raises(ValueError, match="strictly increasing"):
        move_metrics(t[::-1], x, x, 0.0)
    with pytest.raises(ValueError, match="target"):
        move_metrics(t, x, x, float("inf"))


def test_settled_only_when_the_band_holds_for_the_hold_time() -> None:
    """Inside the band for less than max(one period, 0.2 s) before the record ends: not settled, no cycle time."""
    dt = 1e-3
    t = np.arange(3000) * dt
    reference = 0.9 * np.minimum(t / 0.5, 1.0)
    entered = 2.9  # 100 ms inside the band before the end (2.999 s): shorter than the 0.2 s hold
    position = reference - np.where(t < entered, 1e-3, 0.0)
    m = move_metrics(t, reference, position, 0.9, frequency_hz=F, damping_ratio=ZETA)
    assert not m.settled and math.isnan(m.cycle_time_s)
    assert m.hold_s == pytest.approx(max(0.2, 1 / F))
    assert m.settle_window_needed_s == pytest.approx(entered + m.hold_s - 0.5, abs=2 * dt)
    early = reference - np.where(t < 2.5, 1e-3, 0.0)  # 0.5 s inside: settled
    m = move_metrics(t, reference, early, 0.9, frequency_hz=F, damping_ratio=ZETA)
    assert m.settled and m.cycle_time_s == pytest.approx(2.5, abs=2 * dt)
