"""identify_mode on synthetic signals of known content."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexaxis_sim.measure import identification
from flexaxis_sim.measure.identification import esprit_poles, fitted_response, identify_mode


def damped(t: np.ndarray, amplitude: float, f: float, zeta: float, phase: float) -> np.ndarray:
    w = 2 * math.pi * f
    return amplitude * np.exp(-zeta * w * t) * np.cos(w * math.sqrt(1 - zeta**2) * t + phase)


@pytest.mark.parametrize(("f", "zeta"), [(9.8, 0.0132), (4.0, 0.05), (25.0, 0.002)])
def test_recovers_mode_under_lag_offset_and_noise(f: float, zeta: float) -> None:
    rng = np.random.default_rng(7)
    dt = 1e-3
    t = np.arange(3000) * dt
    clean = 2e-4 + 3e-3 * np.exp(-14.0 * t) + damped(t, 5e-4, f, zeta, 0.7)
    noise_rms = 5e-6  # 1 % of the mode's amplitude
    mode = identify_mode(t, clean + noise_rms * rng.standard_normal(t.size))
    assert mode.frequency_hz == pytest.approx(f, rel=2e-3)
    assert mode.damping_ratio == pytest.approx(zeta, abs=0.05 * zeta + 5e-4)
    assert mode.amplitude == pytest.approx(5e-4, rel=0.01)
    assert mode.phase_rad == pytest.approx(0.7, abs=0.02)
    assert mode.residual_rms == pytest.approx(noise_rms, rel=0.1)
    # The reported uncertainty is of the size of the actual error, not zero and not huge.
    assert 0 < mode.frequency_std_hz < 2e-3 * f
    assert abs(mode.frequency_hz - f) < 6 * mode.frequency_std_hz + 1e-4 * f


def test_noise_free_signal_gives_exact_poles() -> None:
    dt = 2e-3
    t = np.arange(1500) * dt
    poles_true = np.array([-0.8 + 61.5j, -0.8 - 61.5j, -14.0, 0.0])
    signal = (np.exp(np.outer(t, poles_true)) @ np.array([1e-3, 1e-3, 2e-3, 1e-4])).real
    found = esprit_poles(signal, dt, order=4)
    for pole in poles_true:
        assert np.min(np.abs(found - pole)) < 1e-6 * max(abs(pole), 1.0)


def test_higher_mode_is_found_in_range() -> None:
    dt = 1e-3
    t = np.arange(4000) * dt
    signal = damped(t, 1e-3, 9.8, 0.013, 0.0) + damped(t, 2e-3, 31.0, 0.01, 1.0)
    assert identify_mode(t, signal).frequency_hz == pytest.approx(31.0, rel=1e-4)  # the larger one
    low = identify_mode(t, signal, frequency_range_hz=(1.0, 20.0))
    assert low.frequency_hz == pytest.approx(9.8, rel=1e-4)


def test_a_growing_noise_pole_on_a_long_record_neither_overflows_nor_spoils_the_fit(monkeypatch) -> None:
    """ESPRIT of noise can return a pole well outside the unit circle (Re s > 0): over a 6 s window e^{s t} of a
    300 /s pole is e^{1800}, which overflowed and handed LAPACK infinities (``DLASCL parameter number 4 had an
    illegal value`` in a monitor's log, and NaN metrics). The fit must be that of the other poles, which span
    the signal exactly, the growing pole's amplitude zero."""
    dt = 1e-3
    t = np.arange(6000) * dt
    true = damped(t, 5e-4, 9.8, 0.0132, 0.7) + 2e-4
    w = 2 * math.pi * 9.8
    mode = complex(-0.0132 * w, w * math.sqrt(1 - 0.0132**2))
    growing = complex(300.0, 2 * math.pi * 40.0)
    real_esprit = identification.esprit_poles

    def with_a_growing_pole(signal, dt_reduced, order):
        poles = real_esprit(signal, dt_reduced, order)
        return np.concatenate([poles[:-2], [growing, growing.conjugate()]])

    monkeypatch.setattr(identification, "esprit_poles", with_a_growing_pole)
    with np.errstate(all="raise", under="ignore"):
        found = identify_mode(t, true, order=6, windows=0)
        poles = np.array([mode, mode.conjugate(), 0.0, growing, growing.conjugate()])
        fit = fitted_response(t, true, poles)
    assert found.frequency_hz == pytest.approx(9.8, rel=1e-6)
    assert found.amplitude == pytest.approx(5e-4, rel=1e-6)
    # the exact poles and the growing one: the signal to round-off (5e-4 m in 1e-16 relative, a 6000-row fit)
    assert np.max(np.abs(fit - true)) < 1e-12
    amplitudes, rms = identification._fit_amplitudes(t, true, poles)
    assert np.all(np.isfinite(amplitudes)) and abs(amplitudes[3]) == 0.0 and rms < 1e-12


def test_bad_input_raises() -> None:
    t = np.arange(100) * 1e-3
    with pytest.raises(ValueError, match="no oscillatory mode"):
        identify_mode(t, np.exp(-5 * t))
    with pytest.raises(ValueError, match="evenly spaced"):
        identify_mode(t**2, np.sin(t))
    with pytest.raises(ValueError, match="at least"):
        identify_mode(t[:10], np.sin(t[:10]))
    with pytest.raises(ValueError, match="signal"):
        identify_mode(t, np.where(t > 0.05, np.nan, 0.0))
    with pytest.raises(ValueError, match="order"):
        identify_mode(t, np.sin(60 * t), order=1)
    with pytest.raises(ValueError, match="frequency_range_hz"):
        identify_mode(t, np.sin(60 * t), frequency_range_hz=(5.0, 1.0))
