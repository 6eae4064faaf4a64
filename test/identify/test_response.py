"""Frequency-response analysis of a simulated sweep: H1 and coherence, the modes, the laws scored on the response."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sweep_data import DT, sweep_record

from flexaxis_sim.identify.recommend import VIBRATION_REDUCTION, score_on_response
from flexaxis_sim.identify.response import ResponseMode, fit_modes, frequency_response

TWO_MODES = ((9.8, 0.013), ((23.0, 0.02, 0.3),))


@pytest.fixture(scope="module")
def two_modes():
    record = sweep_record(*TWO_MODES)
    response = frequency_response(record.setpoint, record.measured, DT, resolution_hz=0.1)
    return record, response, fit_modes(response)


def test_both_modes_within_two_percent_in_frequency_and_thirty_in_damping(two_modes):
    _, _, modes = two_modes
    assert len(modes) == 2
    by_frequency = sorted(modes, key=lambda m: m.frequency_hz)
    for mode, (f, z) in zip(by_frequency, ((9.8, 0.013), (23.0, 0.02))):
        assert mode.frequency_hz == pytest.approx(f, rel=0.02)
        assert mode.damping_ratio == pytest.approx(z, rel=0.30)
        assert mode.band_hz[0] <= f <= mode.band_hz[1]  # the band covers the true mode, bias included
        assert 0 < mode.frequency_sigma_hz < 0.02 * f and 0 < mode.damping_sigma < 0.3 * z
    assert modes[0].frequency_hz == pytest.approx(9.8, rel=0.02)  # strongest first


def test_h1_and_coherence_follow_the_plant(two_modes):
    _, response, _ = two_modes
    f = response.frequency_hz
    # eq. (1) with kfv = 1: H = M1 (1 - p + p M2), M_i = (1 + 2 z s/w) / (1 + 2 z s/w + s^2/w^2)
    s = 2j * np.pi * f

    def m(fr, z):
        w = 2 * np.pi * fr
        return (1 + 2 * z * s / w) / (1 + 2 * z * s / w + (s / w) ** 2)

    # the setpoint held over each servo period (zero-order hold) lags its samples by dt/2
    truth = m(9.8, 0.013) * (0.7 + 0.3 * m(23.0, 0.02)) * np.exp(-s * DT / 2)
    # away from the peaks (Hann leakage over 0.1 Hz bins below 1 % of |H| there) H1 matches within its own
    # random error: sqrt((1 - g2) / (2 n g2)) |H| per component (Bendat & Piersol); |error| beyond 5 of them
    # has probability exp(-12.5) per bin (Rayleigh), under 1e-3 over the ~300 bins; plus 1 % for bias
    calm = (f > 4.0) & (f < 38.0) & (np.abs(f - 9.8) > 1.0) & (np.abs(f - 23.0) > 1.0)
    g2 = response.coherence[calm]
    sigma = np.sqrt((1 - g2) / (2 * response.segments * g2)) * np.abs(truth[calm])
    error = np.abs(response.h[calm] - truth[calm])
    assert np.all(error <= 5 * sigma + 0.01 * np.abs(truth[calm]))
    # coherence: the 155 um sweep against 5 um noise over 12 segments
    assert np.median(response.coherence[(f > 4.0) & (f < 38.0)]) > 0.95
    # at a sharp peak the ringing outlasts the sweep's passage through a segment (tau = 1/(zeta w) = 1.25 s
    # at 9.8 Hz against 10 s segments): part of a segment's output has no input in it, the coherence dips
    near = (np.abs(f - 9.8) < 0.3) | (np.abs(f - 23.0) < 0.3)
    assert np.min(response.coherence[near]) > 0.7


def test_close_modes_come_out_as_two_with_a_long_sweep():
    record = sweep_record((9.8, 0.01), ((11.0, 0.02, 0.5),), duration_s=90.0, start_hz=3.0, end_hz=25.0)
    response = frequency_response(record.setpoint, record.measured, DT, resolution_hz=0.05)
    modes = sorted(fit_modes(response), key=lambda m: m.frequency_hz)
    assert [round(m.frequency_hz, 1) for m in modes[:2]] == [9.8, 11.0]
    assert modes[0].damping_ratio == pytest.approx(0.01, rel=0.3)
    assert modes[1].damping_ratio == pytest.approx(0.02, rel=0.3)
    assert not any(m.note for m in modes)


def test_close_modes_at_a_coarse_resolution_are_one_with_a_band_covering_both():
    record = sweep_record((9.8, 0.01), ((11.0, 0.02, 0.5),), duration_s=20.0, start_hz=3.0, end_hz=25.0)
    response = frequency_response(record.setpoint, record.measured, DT, resolution_hz=1.0)
    modes = fit_modes(response)
    near = [m for m in modes if 8.0 < m.frequency_hz < 13.0]
    assert len(near) == 1
    assert near[0].band_hz[0] <= 9.8 and near[0].band_hz[1] >= 11.0
    assert "one mode" in near[0].note


def _zv_residual(f: np.ndarray, fd: float, zd: float, z: float) -> np.ndarray:
    """ZV designed at (fd, zd): impulses 1/(1+K), K/(1+K) at 0 and half the damped period; |F(p)|/F(0) at f, z."""
    k = math.exp(-zd * math.pi / math.sqrt(1 - zd**2))
    half = 0.5 / (fd * math.sqrt(1 - zd**2))
    p = -z * 2 * np.pi * f + 2j * np.pi * f * math.sqrt(1 - z**2)
    return np.abs(1 + k * np.exp(-p * half)) / (1 + k)


def test_scores_follow_the_stated_measure_one_reference_for_all_rows():
    record = sweep_record((9.8, 0.013), (), duration_s=40.0)
    response = frequency_response(record.setpoint, record.measured, DT, resolution_hz=0.1)
    modes = fit_modes(response)
    assert len(modes) == 1
    rows, best = score_on_response(response, modes, tolerance=0.05)
    table = {r.law: r for r in rows}
    assert table["bangbang"].remaining == 1.0 and table["bangbang"].added_time_s == 0.0
    # the ZV row, recomputed from ZV's own impulses and the stated weighting (|G|^2 over the coherent bins
    # reaching max/20)
    m = modes[0]
    use = response.in_band
    w = np.where(use, np.abs(response.relative), 0.0) ** 2
    w = np.where(w >= w.max() / VIBRATION_REDUCTION, w, 0.0)
    v = _zv_residual(response.frequency_hz, m.frequency_hz, m.damping_ratio, m.damping_ratio)
    assert table["zv"].remaining == pytest.approx(np.sum(v * w) / np.sum(w), rel=1e-9)
    assert table["zv"].added_time_s == pytest.approx(0.5 / (m.frequency_hz * math.sqrt(1 - m.damping_ratio**2)))
    # robust shapers keep less on the measured response than ZV; every shaper far less than unshaped
    assert table["zvd"].remaining < table["zv"].remaining < 0.1
    assert best is not None and best.meets and best.remaining <= 0.8 * 0.05
    assert best.added_time_s == min(r.added_time_s for r in rows if r.meets and r.law != "um_zv")
    assert table["um_zv"].note == "needs actuator headroom" and best.law != "um_zv"
    # tuned 20 % off, ZV leaves several times more of the measured vibration
    off = [ResponseMode(m.frequency_hz * 1.2, m.damping_ratio, 0.0, 0.0, (1.0, 2.0), m.peak)]
    detuned = {r.law: r for r in score_on_response(response, off)[0]}
    assert detuned["zv"].remaining > 5 * table["zv"].remaining


def test_bad_input_names_the_argument():
    u = np.sin(np.arange(1000) * 0.3)
    with pytest.raises(ValueError, match="input_m and output_m must have one length"):
        frequency_response(u, np.zeros(999), DT)
    with pytest.raises(ValueError, match=r"resolution_hz must be in \[4, 500\]"):
        frequency_response(u, u, DT, resolution_hz=0.001)
    with pytest.raises(ValueError, match="output_m must contain only finite numbers"):
        frequency_response(u, np.full(1000, np.nan), DT)
    still = np.full(1000, 0.2)  # a joint standing still, round-off aside
    with pytest.raises(ValueError, match="input_m carries no power"):
        frequency_response(still, still, DT, resolution_hz=10.0)
