"""Insensitivity bands against their analytic edges, and law selection over an uncertainty band."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexaxis_planner.filters import Box
from flexaxis_planner.filters.shapers import SHAPER_NAMES, make_shaper
from flexaxis_planner.tuning import insensitivity_band, robustness, robustness_table, select_law, worst_residual

F0 = 9.8


@pytest.mark.parametrize("tol", [0.02, 0.05, 0.1])
def test_bands_of_undamped_zv_zvd_ei_match_their_analytic_edges(tol):
    # ZV: V = |cos(πf/2f0)|; ZVD: V = cos²(πf/2f0); EI: V = |(1+V)/2·cos(πf/f0) + (1−V)/2|
    zv = insensitivity_band(make_shaper("zv", F0), F0, 0.0, tol)
    edge = 2 * F0 / math.pi * math.acos(tol)
    assert zv == pytest.approx((edge, 2 * F0 - edge), rel=1e-9)
    zvd = insensitivity_band(make_shaper("zvd", F0), F0, 0.0, tol)
    edge = 2 * F0 / math.pi * math.acos(math.sqrt(tol))
    assert zvd == pytest.approx((edge, 2 * F0 - edge), rel=1e-9)
    ei = insensitivity_band(make_shaper("ei", F0, tolerance=tol), F0, 0.0, tol)
    x = math.acos((3 * tol - 1) / (1 + tol))
    assert ei == pytest.approx((F0 * x / math.pi, F0 * (2 * math.pi - x) / math.pi), rel=1e-9)


@pytest.mark.parametrize("name", SHAPER_NAMES)
@pytest.mark.parametrize("zeta", [0.0, 0.0132, 0.1])
def test_band_edges_sit_on_the_tolerance(name, zeta):
    s = make_shaper(name, F0, zeta)
    lo, hi = insensitivity_band(s, F0, zeta, 0.05)
    assert lo < F0 < hi
    inside = np.linspace(lo, hi, 20001)[1:-1]
    assert np.max(s.standard_residual(inside, zeta)) <= 0.05 * (1 + 1e-9)
    assert s.standard_residual(lo * (1 - 1e-6), zeta) > 0.05 and s.standard_residual(hi * (1 + 1e-6), zeta) > 0.05


def test_no_band_when_mistuned():
    assert insensitivity_band(Box(0.5 / F0), F0, 0.0, 0.05) is None


def test_robustness_table_orders_duration_and_width():
    table = {r.name: r for r in robustness_table(F0, 0.0132, 0.05)}
    assert set(table) == set(SHAPER_NAMES)
    assert table["zv"].duration_s < table["zvd"].duration_s < table["zvdd"].duration_s
    width = {n: r.band_hz[1] - r.band_hz[0] for n, r in table.items()}
    assert width["zv"] < width["zvd"] < width["zvdd"]
    assert width["ei"] < width["2hump_ei"] < width["3hump_ei"]
    assert table["um_zv"].needs_headroom and not table["zvd"].needs_headroom
    assert robustness("ei", F0, 0.0, 0.05).residual_at_design == pytest.approx(0.05, abs=1e-12)


@pytest.mark.parametrize("uncertainty", [0.02, 0.1, 0.35])
@pytest.mark.parametrize("zeta", [0.0, 0.0132])
def test_selection_meets_tolerance_with_the_shortest_added_time(uncertainty, zeta):
    sel = select_law(F0, 0.05, uncertainty=uncertainty, damping_ratio=zeta)
    band = (F0 * (1 - uncertainty), F0 * (1 + uncertainty))
    assert sel.band_hz == pytest.approx(band)
    assert sel.worst_residual <= 0.05 * (1 + 1e-9)
    feasible = [c for c in sel.candidates if c.meets_tolerance]
    assert sel.added_time_s == min(c.added_time_s for c in feasible)
    # check the winner on an independent dense grid
    if sel.law in SHAPER_NAMES:
        shaper = make_shaper(sel.law, F0, zeta, **sel.options)
        grid = np.linspace(*band, 50001)
        assert np.max(shaper.standard_residual(grid, zeta)) <= 0.05 * (1 + 1e-6)
    assert all(not c.needs_headroom for c in sel.candidates)


def test_selection_with_negative_shapers_and_errors():
    sel = select_law(F0, 0.05, uncertainty=0.02, allow_negative=True)
    assert sel.law == "um_zv"
    with pytest.raises(ValueError, match="band_hz must contain the nominal frequency"):
        select_law(F0, 0.05, band_hz=(12.0, 14.0))
    with pytest.raises(ValueError, match="no law keeps the residual"):
        select_law(F0, 0.001, uncertainty=0.6)
    with pytest.raises(ValueError, match=r"tolerance must be in \(0, 1\)"):
        select_law(F0, 0.0)


def test_worst_residual_finds_the_peak_between_grid_points():
    s = make_shaper("ei", F0, tolerance=0.05)
    assert worst_residual(s, (9.0, 10.5)) == pytest.approx(0.05, abs=1e-12)
