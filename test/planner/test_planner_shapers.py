"""Shapers: structure, zero residual at the design point, EI tolerance, SI band, residual vs simulation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from planner_reference import law_residual, shortest_band_shaper_s

from flexaxis_planner.filters import ImpulseShaper, identity_filter, residual_ratio, standard_residual
from flexaxis_planner.filters.shaper_design import ei_family, ei_family_undamped
from flexaxis_planner.filters.shapers import SHAPER_NAMES, make_shaper

ZETAS = [0.0, 0.0132, 0.1, 0.3]


@pytest.mark.parametrize("name", SHAPER_NAMES)
@pytest.mark.parametrize("zeta", ZETAS)
def test_structure(name, zeta):
    if name == "3hump_ei" and zeta > 0.25:  # in the standard residual the 3-hump EI ends near ζ = 0.27
        with pytest.raises(ValueError, match="3hump_ei: no design found for damping_ratio"):  # (Klipper: ζ ≤ 0.2)
            make_shaper(name, 9.8, zeta)
        return
    s = make_shaper(name, 9.8, zeta)
    assert isinstance(s.amplitudes, np.ndarray) and isinstance(s.times, np.ndarray)
    assert s.times[0] == 0.0
    assert np.all(np.diff(s.times) > 0)
    assert s.amplitudes.sum() == pytest.approx(1.0, abs=1e-12)
    assert s.duration_s == s.times[-1]
    assert s.needs_headroom == (name == "um_zv")
    assert s.needs_headroom == bool(np.any(s.amplitudes < 0))


def test_unshaped_is_one():
    assert residual_ratio(None, 9.8) == 1.0
    assert residual_ratio(identity_filter(), 12.0, 0.2) == pytest.approx(1.0, abs=1e-15)


def test_kept_shapers_path_gives_the_same_designs_and_ratio():
    from flexaxis_planner.shapers import make_shaper as kept_make_shaper
    from flexaxis_planner.shapers import residual_vibration

    kept = kept_make_shaper("zvd", 9.8, 0.0132)
    new = make_shaper("zvd", 9.8, 0.0132)
    assert np.array_equal(kept.amplitudes, new.amplitudes) and np.array_equal(kept.times, new.times)
    for f, z in ((9.8, 0.0132), (11.0, 0.05)):
        assert residual_vibration(kept, f, z) == residual_ratio(new, f, z) == float(new.residual_ratio(f, z))


@settings(max_examples=60, deadline=None)
@given(name=st.sampled_from(["zv", "zvd", "zvdd", "mzv", "um_zv"]),
       freq=st.floats(0.5, 200.0), zeta=st.floats(0.0, 0.9))
def test_exact_zero_at_design_for_any_damping(name, freq, zeta):
    s = make_shaper(name, freq, zeta)
    assert residual_ratio(s, freq, zeta) < 1e-12


@pytest.mark.parametrize("tolerance", [0.02, 0.05, 0.1])
def test_ei_gives_the_tolerance_at_design_undamped(tolerance):
    s = make_shaper("ei", 9.8, 0.0, tolerance=tolerance)
    assert residual_ratio(s, 9.8, 0.0) == pytest.approx(tolerance, abs=1e-14)


@pytest.mark.parametrize("zeta", [0.0132, 0.1, 0.3])
def test_damped_ei_design_conditions(zeta):
    """Damped EI (solved numerically): V = tolerance at design, a local maximum there, zeros on both sides.

    V is the literature's e^{−ζω t_N}|F(p)|/F(0) (Singhose; Klipper), residual relative to the shaper's end.
    """
    s = make_shaper("ei", 9.8, zeta, tolerance=0.05)
    assert standard_residual(s, 9.8, zeta) == pytest.approx(0.05, abs=1e-10)
    f = np.linspace(9.8 * 0.99, 9.8 * 1.01, 2001)
    assert np.max(s.standard_residual(f, zeta)) <= 0.05 + 1e-10
    wide = np.linspace(9.8 * 0.5, 9.8 * 1.5, 20001)
    v = wide_v = s.standard_residual(wide, zeta)
    lows = np.nonzero((v[1:-1] < v[:-2]) & (v[1:-1] < v[2:]))[0]
    assert np.sum(wide_v[lows + 1] < 1e-3) >= 2


@pytest.mark.parametrize("humps", [1, 2, 3])
@pytest.mark.parametrize("tolerance", [0.03, 0.05, 0.1])
def test_ei_solver_reproduces_published_closed_forms(humps, tolerance):
    """At a vanishing damping the numerical design equations land on Singhose's ζ = 0 closed forms."""
    a0, t0 = ei_family_undamped(humps, tolerance)
    a, t = ei_family(humps, tolerance, 1e-9)
    np.testing.assert_allclose(a, a0, atol=1e-6)
    np.testing.assert_allclose(np.array(t) / (2 * math.pi), t0, atol=1e-6)


@pytest.mark.parametrize("name, humps", [("2hump_ei", 2), ("3hump_ei", 3)])
def test_multi_hump_ei_humps_equal_tolerance(name, humps):
    s = make_shaper(name, 10.0, 0.0, tolerance=0.05)
    f = np.linspace(5.0, 15.0, 200001)
    v = s.residual_ratio(f, 0.0)
    inner = (v[1:-1] > v[:-2]) & (v[1:-1] > v[2:]) & (f[1:-1] > 6.0) & (f[1:-1] < 14.0)
    peaks = v[1:-1][inner]
    assert peaks.size == humps
    np.testing.assert_allclose(peaks, 0.05, atol=1e-6)


def test_um_zv_is_negative_unity_magnitude():
    s = make_shaper("um_zv", 9.8, 0.0)
    np.testing.assert_allclose(s.amplitudes, [1.0, -1.0, 1.0])
    np.testing.assert_allclose(s.times, [0.0, 1 / (6 * 9.8), 1 / (3 * 9.8)], rtol=1e-12)
    assert s.needs_headroom
    assert make_shaper("um_zv", 9.8, 0.0).duration_s < make_shaper("zv", 9.8, 0.0).duration_s


@pytest.mark.parametrize("zeta, band", [(0.0, (8.0, 12.0)), (0.0132, (8.82, 10.78)), (0.1, (7.0, 11.0))])
def test_si_holds_tolerance_over_band(zeta, band):
    s = make_shaper("si", 9.8, zeta, tolerance=0.05, band_hz=band)
    f = np.linspace(band[0], band[1], 40001)
    assert np.max(s.standard_residual(f, zeta)) <= 0.05
    assert np.all(s.amplitudes > 0)


@pytest.mark.parametrize("fraction", [0.05, 0.1, 0.15])
def test_si_is_no_longer_than_a_classic_shaper_meeting_the_band(fraction):
    """SI is the shortest: any fixed shaper that meets the band bounds its duration (within its time grid)."""
    f0 = 9.8
    band = (f0 * (1 - fraction), f0 * (1 + fraction))
    si = make_shaper("si", f0, 0.0, tolerance=0.05, band_hz=band)
    grid = np.linspace(*band, 4001)
    resolution = 1.0 / (48 * band[1])
    for name in ("zvd", "zvdd", "ei", "2hump_ei"):
        other = make_shaper(name, f0, 0.0, **({"tolerance": 0.05} if "ei" in name else {}))
        if np.max(other.residual_ratio(grid, 0.0)) <= 0.05:
            assert si.duration_s <= other.duration_s + resolution


def _shaped_ramp(shaper: ImpulseShaper, t: np.ndarray, length: float) -> np.ndarray:
    """Σ A_i·(R(t − t_i) − R(t − t_i − length)), R the unit ramp: a shaped constant-velocity move."""
    out = np.zeros_like(t)
    for a, ti in zip(shaper.amplitudes, shaper.times):
        out += a * (np.clip(t - ti, 0, None) - np.clip(t - ti - length, 0, None))
    return out


@pytest.mark.parametrize("name", ["zv", "zvd", "mzv", "ei", "2hump_ei", "si", "um_zv"])
@pytest.mark.parametrize("ratio, zeta", [(1.0, 0.05), (1.12, 0.0132), (0.85, 0.1)])
def test_residual_ratio_matches_simulation(name, ratio, zeta):
    """V = |F(−ζω + jω_d)| equals the ratio of simulated residual amplitudes, shaped / unshaped."""
    design, true = 9.8, 9.8 * ratio
    shaper = make_shaper(name, design, zeta)
    dt = 2e-5
    amps = []
    for s in (identity_filter(), shaper):
        t_f = 0.3 + s.duration_s
        t = np.arange(int(math.ceil(t_f / dt)) + 1) * dt  # up to the first sample at rest
        amps.append(law_residual(_shaped_ramp(s, t, 0.3), dt, t_f, true, zeta, reference_time=0.0))
    # Both moves are sampled alike (the sampling's sinc² cancels, the reference's round-off is 1e-13 of the move);
    # a corner of the ramp between two samples (a velocity step |A_i|·1 m/s) adds up to ω·|A_i|·Δt²/12 ≈ 2e-9 m,
    # two per impulse (UM-ZV: 6 in all), against an unshaped residual of 2.7e-2 m: at most 5e-7 of the ratio.
    assert amps[1] / amps[0] == pytest.approx(residual_ratio(shaper, true, zeta), abs=1e-6)


# Klipper's shaper_defs.py (D. Butyugin), curve fits of Singhose's damped EI family at V = 5 %, in the
# literature's residual V = e^{−ζω t_N}|F(p)|/F(0): amplitudes and times (units of the undamped period 1/f)
# as polynomials in ζ, lowest order first.
_KLIPPER_2HUMP = ([[0, 0, 0, 0], [0.49890, 0.16270, -0.54262, 6.16180], [0.99748, 0.18382, -1.58270, 8.17120],
                   [1.49920, -0.09297, -0.28338, 1.85710]],
                  [[0.16054, 0.76699, 2.26560, -1.22750], [0.33911, 0.45081, -2.58080, 1.73650],
                   [0.34089, -0.61533, -0.68765, 0.42261], [0.15997, -0.60246, 1.00280, -0.93145]])
_KLIPPER_3HUMP = ([[0, 0, 0, 0], [0.49974, 0.23834, 0.44559, 12.4720], [0.99849, 0.29808, -2.36460, 23.3990],
                   [1.49870, 0.10306, -2.01390, 17.0320], [1.99960, -0.28231, 0.61536, 5.40450]],
                  [[0.11275, 0.76632, 3.29160, -1.44380], [0.23698, 0.61164, -2.57850, 4.85220],
                   [0.30008, -0.19062, -2.14560, 0.13744], [0.23775, -0.73297, 0.46885, -2.08650],
                   [0.11244, -0.45439, 0.96382, -1.46000]])


def _klipper_ei(z: float, v: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    a1 = (0.24968 + 0.24961 * v) + ((0.80008 + 1.23328 * v) + (0.49599 + 3.17316 * v) * z) * z
    a3 = (0.25149 + 0.21474 * v) + ((-0.83249 + 1.41498 * v) + (0.85181 - 4.90094 * v) * z) * z
    t2 = 0.4999 + (((0.46159 + 8.57843 * v) * v) + (((4.26169 - 108.644 * v) * v)
                                                    + ((1.75601 + 336.989 * v) * v) * z) * z) * z
    damped_period = 1.0 / math.sqrt(1.0 - z * z)
    return np.array([a1, 1.0 - a1 - a3, a3]), np.array([0.0, t2, 1.0]) * damped_period


def _klipper_poly(z: float, table) -> tuple[np.ndarray, np.ndarray]:
    t, a = table
    amps = np.array([sum(c * z**k for k, c in enumerate(row)) for row in a])
    times = np.array([sum(c * z**k for k, c in enumerate(row)) for row in t])
    return amps / amps.sum(), times


@pytest.mark.parametrize("zeta", [0.0132, 0.05, 0.1])
@pytest.mark.parametrize("name", ["ei", "2hump_ei", "3hump_ei"])
def test_damped_ei_family_matches_the_published_fits_in_the_standard_residual(name, zeta):
    shaper = make_shaper(name, 1.0, zeta, tolerance=0.05)
    if name == "ei":
        amps, times = _klipper_ei(zeta)
    else:
        amps, times = _klipper_poly(zeta, _KLIPPER_2HUMP if name == "2hump_ei" else _KLIPPER_3HUMP)
    np.testing.assert_allclose(shaper.amplitudes, amps, atol=3e-3)
    np.testing.assert_allclose(shaper.times, times, atol=0.015)  # periods (f = 1 Hz); the fits' own accuracy
    # the humps meet the tolerance in V = e^{−ζω t_N}|F(p)|/F(0), computed here from the impulses directly
    lam = np.linspace(0.5, 1.5, 20001)
    w = 2 * math.pi * lam
    p = w * complex(-zeta, math.sqrt(1 - zeta * zeta))
    v = np.abs(np.exp(-np.multiply.outer(p, shaper.times - shaper.times[-1])) @ shaper.amplitudes)
    humps = v[1:-1][(v[1:-1] > v[:-2]) & (v[1:-1] > v[2:])]  # local maxima: the humps, not the band's edges
    assert humps.size >= {"ei": 1, "2hump_ei": 2, "3hump_ei": 3}[name]
    np.testing.assert_allclose(np.sort(humps)[-{"ei": 1, "2hump_ei": 2, "3hump_ei": 3}[name]:], 0.05, atol=1e-8)


@pytest.mark.parametrize("zeta, band", [(0.0, (6.86, 12.74)), (0.0132, (8.82, 10.78)), (0.05, (8.0, 11.0))])
def test_si_is_within_half_a_percent_of_the_shortest_shaper_meeting_its_band(zeta, band):
    """Against an independent LP search (planner_reference): free impulses on a fine grid, bisection on T."""
    si = make_shaper("si", 9.8, zeta, tolerance=0.05, band_hz=band)
    shortest = shortest_band_shaper_s(band, 0.05, zeta)
    assert si.duration_s <= 1.005 * shortest
    assert si.duration_s >= 0.995 * shortest  # nothing meets the band much sooner: the reference is sound
    f = np.linspace(band[0], band[1], 20001)
    assert np.max(si.standard_residual(f, zeta)) <= 0.05
