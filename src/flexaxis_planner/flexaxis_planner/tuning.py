"""Robustness and tuning: each filter's duration and insensitivity band, and law selection.

The insensitivity band of a filter tuned to f is the contiguous frequency range around f
where V(f', ζ) ≤ tolerance (the literature's V = e^{−ζω'T_F}|F(−ζω' + jω'_d)|/F(0), relative
to an unshaped move ending with the filter, ``Filter.standard_residual``). Selection: given a nominal
frequency, an uncertainty band and a tolerance, keep the laws whose worst residual over
the band meets the tolerance and choose the one that adds the least time to a move (its
filter duration).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from flexaxis_msgs_py.checks import require_damping, require_frequency, require_int, require_tolerance
from flexaxis_planner.filters import Filter
from flexaxis_planner.filters.shapers import DEFAULT_TOLERANCE, SHAPER_NAMES, make_shaper, si_band
from flexaxis_planner.law_table import LAWS, law_row
from flexaxis_planner.machine import Mode

__all__ = ["Robustness", "Candidate", "Selection", "insensitivity_band", "worst_residual", "robustness",
           "robustness_table", "select_law"]

_SLACK = 1e-9


def insensitivity_band(filt: Filter, frequency_hz: float, damping_ratio: float = 0.0,
                       tolerance: float = DEFAULT_TOLERANCE, search: tuple[float, float] = (0.05, 4.0)
                       ) -> tuple[float, float] | None:
    """(low, high) in Hz where V ≤ tolerance around ``frequency_hz``; None if V(f) > tolerance.

    The edges are found on a 0.05 % grid over f·``search`` and refined with brentq; an edge
    that reaches the end of the search range is returned as that end.
    """
    f = require_frequency("frequency_hz", frequency_hz)
    z = require_damping("damping_ratio", damping_ratio)
    tol = require_tolerance("tolerance", tolerance)
    limit = tol * (1.0 + _SLACK)
    if filt.standard_residual(f, z) > limit:
        return None

    def excess(x: float) -> float:
        return float(filt.standard_residual(x, z)) - limit

    def edge(direction: int) -> float:
        end = f * (search[1] if direction > 0 else search[0])
        grid = np.geomspace(f, end, int(abs(math.log(end / f)) / 5e-4) + 2)
        over = np.nonzero(filt.standard_residual(grid, z) > limit)[0]
        if over.size == 0:
            return float(end)
        i = over[0]
        return float(brentq(excess, grid[i - 1], grid[i], xtol=1e-12 * f))

    return edge(-1), edge(+1)


def worst_residual(filt: Filter, band_hz: tuple[float, float], damping_ratio: float = 0.0, *,
                   filter_ratio: bool = False) -> float:
    """max V over the band: a 2001-point grid, refined around its maximum (``filter_ratio``: max |F(p)|/F(0))."""
    lo, hi = band_hz
    measure = filt.residual_ratio if filter_ratio else filt.standard_residual
    grid = np.linspace(lo, hi, 2001)
    v = measure(grid, damping_ratio)
    i = int(np.argmax(v))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    res = minimize_scalar(lambda x: -float(measure(x, damping_ratio)), bounds=(a, b), method="bounded",
                          options={"xatol": 1e-10 * hi})
    return max(float(v[i]), -float(res.fun))


@dataclass(frozen=True)
class Robustness:
    """A shaper's duration (the time it adds) and its insensitivity band."""

    name: str
    duration_s: float
    band_hz: tuple[float, float] | None
    residual_at_design: float
    needs_headroom: bool

    @property
    def band_width_fraction(self) -> float:
        """(high − low)/f of the band (0 when there is none)."""
        return 0.0 if self.band_hz is None else (self.band_hz[1] - self.band_hz[0])


def robustness(name: str, frequency_hz: float, damping_ratio: float = 0.0, tolerance: float = DEFAULT_TOLERANCE,
               **options: Any) -> Robustness:
    """Duration and band of shaper ``name`` (tolerance also designs EI and SI)."""
    opts = dict(options)
    if law_row(name).takes_tolerance:
        opts.setdefault("tolerance", tolerance)
    shaper = make_shaper(name, frequency_hz, damping_ratio, **opts)
    return Robustness(name, shaper.duration_s, insensitivity_band(shaper, frequency_hz, damping_ratio, tolerance),
                      float(shaper.residual_ratio(frequency_hz, damping_ratio)), shaper.needs_headroom)


def robustness_table(frequency_hz: float, damping_ratio: float = 0.0,
                     tolerance: float = DEFAULT_TOLERANCE) -> list[Robustness]:
    """``robustness`` for every shaper in ``SHAPER_NAMES``."""
    return [robustness(n, frequency_hz, damping_ratio, tolerance) for n in SHAPER_NAMES]


@dataclass(frozen=True)
class Candidate:
    """One law considered for a mode: its ``plan`` options, the time its filter adds, its worst residual over
    the band. Costed on a reference move (``identify.recommend``), also the move's ``duration_s``, its
    ``cost_s`` over the bang-bang move and a ``verdict`` (NaN and "" until then)."""

    law: str
    options: dict[str, Any]
    added_time_s: float
    worst_residual: float
    meets_tolerance: bool
    needs_headroom: bool
    duration_s: float = math.nan
    cost_s: float = math.nan
    verdict: str = ""

    def on_move(self, duration_s: float, cost_s: float, verdict: str) -> "Candidate":
        """This candidate costed on a reference move."""
        return replace(self, duration_s=duration_s, cost_s=cost_s, verdict=verdict)

    def move_row(self) -> dict[str, Any]:
        """What the reference-move table records of it (``identify.json``)."""
        return {"law": self.law, "options": self.options, "duration_s": self.duration_s, "cost_s": self.cost_s,
                "worst_residual": self.worst_residual, "meets_tolerance": self.meets_tolerance,
                "needs_headroom": self.needs_headroom, "verdict": self.verdict}


@dataclass(frozen=True)
class Selection:
    """The chosen law (``law``, its ``plan`` options) and every candidate considered."""

    law: str
    options: dict[str, Any]
    added_time_s: float
    worst_residual: float
    band_hz: tuple[float, float]
    tolerance: float
    candidates: list[Candidate] = field(default_factory=list)


def select_law(frequency_hz: float, tolerance: float = DEFAULT_TOLERANCE, band_hz: tuple[float, float] | None = None,
               uncertainty: float | None = None, damping_ratio: float = 0.0, allow_negative: bool = False,
               jerk_multiples: tuple[int, ...] = (1, 2, 3)) -> Selection:
    """The law meeting ``tolerance`` over the whole band with the shortest added time.

    The band is ``band_hz`` (must contain ``frequency_hz``) or f·(1 ± ``uncertainty``)
    (default ±20 %). Candidates: every positive shaper (EI family and SI designed with
    ``tolerance``, SI for the band itself), ``um_zv`` if ``allow_negative``, and the jerk
    and damped-jerk boxes T_j = k/f for k in ``jerk_multiples``. Raises ValueError when
    no candidate meets the tolerance.
    """
    f = require_frequency("frequency_hz", frequency_hz)
    z = require_damping("damping_ratio", damping_ratio)
    tol = require_tolerance("tolerance", tolerance)
    band = si_band(f, band_hz, uncertainty)
    mode = Mode(f, z)
    entries: list[tuple[str, dict[str, Any], Filter]] = []
    for row in LAWS.values():
        if row.family != "shaper" or (not row.positive and not allow_negative):
            continue
        opts: dict[str, Any] = {}
        if row.takes_tolerance:
            opts["tolerance"] = tol
        if row.takes_band:
            opts["band_hz"] = band
        try:
            entries.append((row.name, opts, make_shaper(row.name, f, z, **opts)))
        except ValueError:
            continue  # no design for these parameters (e.g. SI over a band too wide)
    boxes = [row for row in LAWS.values() if row.family in ("box", "damped_box")]
    for k in jerk_multiples:
        k = require_int("jerk_multiples", k, minimum=1)
        for row in boxes:
            if row.family == "damped_box" and z == 0:
                continue  # the damped box of an undamped mode is the box
            assert row.filter is not None
            entries.append((row.name, {"jerk_multiple": k}, row.filter([mode], {"jerk_multiple": k}, None)[0]))
    candidates = []
    for name, opts, filt in entries:
        worst = worst_residual(filt, band, z)
        candidates.append(Candidate(name, opts, filt.duration_s, worst, worst <= tol * (1.0 + _SLACK),
                                    filt.needs_headroom))
    feasible = [c for c in candidates if c.meets_tolerance]
    if not feasible:
        raise ValueError(f"no law keeps the residual <= {tol} over {band[0]:g}..{band[1]:g} Hz; "
                         "widen the tolerance or narrow the band")
    best = min(feasible, key=lambda c: (c.added_time_s, c.worst_residual))
    return Selection(best.law, dict(best.options), best.added_time_s, best.worst_residual, band, tol, candidates)
