"""The law table: every motion law as one row, a base planner and a filter factory (the one idea: a law is
a base profile convolved with a filter), in the spirit of ``filters/shapers.py``'s shaper table.

A row (``Law``) says, for one law:

- ``base``: its base planner (``bases.plans``: plans from rest, replans mid-move);
- ``filter``: its filter factory, ``(modes, options, mode_options) -> one filter per mode`` (None: unfiltered);
- ``options``: the keyword options ``plan`` accepts; the factory and the base planner check their values
  (``tolerance`` and the band in the shaper designs, ``jerk_multiple``/``jerk_time_s`` in ``box_widths``,
  ``intervals``/``time_budget_s`` in the optimal base), each error naming the option and its range;
- ``fallback``: the law planned when the base finds no profile (the optimal laws);
- ``family``: ``unfiltered``, ``shaper``, ``box``, ``damped_box``, ``smooth`` or ``optimal``;
- ``takes_tolerance``, ``takes_band``: the design takes a residual tolerance, an insensitivity band (SI);
- ``positive``: the filter's impulses (kernel) are all positive, so the output keeps the base's v, a limits;
- ``robust``: the design holds over a band of frequencies, not only at the mode (EI family, SI, ZVD, ZVDD and
  ``optimal_robust``; not ``optimal``, whose zero residual at the nominal mode is the most fragile of all);
- ``uses_mode``: the modes enter the law (not the bang-bang, not the smooth laws);
- ``cycle_time``: T_f in closed form (``theory``), ``(distance, v_max, a_max, filter, design_mode) -> s``, or None;
- ``closed_form_residual``: the paper's closed form of the residual over the bang-bang's,
  ``(distance, v_max, a_max, frequency_hz, design_frequency_hz) -> ratio``, or None.

Adding a law is adding a row to ``LAWS``; nothing else tests law names.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from flexaxis_msgs_py.checks import require_choice, require_int, require_positive
from flexaxis_planner import theory
from flexaxis_planner.bases.plans import BANG_BANG, OPTIMAL, OPTIMAL_BAND, SPACED_BANG_BANG, BaseKind, SmoothBase
from flexaxis_planner.bases.smooth import SMOOTH_LAWS
from flexaxis_planner.filters import Filter, box_for_mode, damped_box_for_mode
from flexaxis_planner.filters.shapers import make_shaper, shaper_options
from flexaxis_planner.machine import Mode

__all__ = ["Law", "LAWS", "law_row", "box_widths"]

FilterFactory = Callable[[Sequence[Mode], dict[str, Any], "list[dict[str, Any]] | None"], list[Filter]]


@dataclass(frozen=True)
class Law:
    """One law of the table (module docs)."""

    name: str
    base: BaseKind
    family: str
    filter: FilterFactory | None = None
    options: tuple[str, ...] = ()
    fallback: str | None = None
    takes_tolerance: bool = False
    takes_band: bool = False
    positive: bool = True
    robust: bool = False
    uses_mode: bool = True
    cycle_time: Callable[[float, float, float, Filter | None, Mode], float] | None = None
    closed_form_residual: Callable[[float, float, float, float, float], float] | None = None

    @property
    def filtered(self) -> bool:
        return self.filter is not None


def box_widths(modes: Sequence[Mode], options: dict[str, Any], damped: bool) -> list[float]:
    """The jerk laws' box width per mode: ``jerk_time_s`` (one per mode), or ``jerk_multiple`` k/f (k/f_d damped)."""
    if "jerk_time_s" in options and "jerk_multiple" in options:
        raise ValueError("give either jerk_time_s or jerk_multiple, not both")
    if "jerk_time_s" in options:
        widths = np.atleast_1d(np.asarray(options["jerk_time_s"], dtype=object))
        if widths.size != len(modes):
            raise ValueError(f"jerk_time_s must give one value per mode ({len(modes)}), got {widths.size}")
        return [require_positive("jerk_time_s", w) for w in widths]
    k = require_int("jerk_multiple", options.get("jerk_multiple", 1), minimum=1)
    return [k / (m.damped_frequency_hz if damped else m.frequency_hz) for m in modes]


def _shaper_filter(name: str) -> FilterFactory:
    def factory(modes: Sequence[Mode], options: dict[str, Any],
                mode_options: list[dict[str, Any]] | None) -> list[Filter]:
        per_mode = mode_options if mode_options is not None else [options] * len(modes)
        return [make_shaper(name, m.frequency_hz, m.damping_ratio, **o) for m, o in zip(modes, per_mode)]

    return factory


def _box_filter(damped: bool) -> FilterFactory:
    make = damped_box_for_mode if damped else box_for_mode

    def factory(modes: Sequence[Mode], options: dict[str, Any],
                mode_options: list[dict[str, Any]] | None) -> list[Filter]:
        return [make(m, width_s=w) for m, w in zip(modes, box_widths(modes, options, damped))]

    return factory


# -- closed forms (theory) ---------------------------------------------------------------------------

def _bangbang_cycle_time(distance: float, v_max: float, a_max: float, filt: Filter | None, mode: Mode) -> float:
    return theory.bangbang_cycle_time(distance, a_max, v_max)


def _zv_cycle_time(distance: float, v_max: float, a_max: float, filt: Filter | None, mode: Mode) -> float:
    return theory.zv_cycle_time(distance, a_max, mode.frequency_hz, mode.damping_ratio)


def _zvd_cycle_time(distance: float, v_max: float, a_max: float, filt: Filter | None, mode: Mode) -> float:
    return theory.zvd_cycle_time(distance, a_max, mode.frequency_hz, mode.damping_ratio)


def _jerk_cycle_time(distance: float, v_max: float, a_max: float, filt: Filter | None, mode: Mode) -> float:
    assert filt is not None
    tj = filt.duration_s
    ta, tv, _ = theory.jerk_law_phases(distance, v_max, a_max, tj)
    return theory.jerk_law_cycle_time(tj, ta, tv)


def _zv_residual(distance: float, v_max: float, a_max: float, frequency_hz: float, design_hz: float) -> float:
    return theory.zv_closed_loop_residual(1.0, frequency_hz, design_hz)


def _zvd_residual(distance: float, v_max: float, a_max: float, frequency_hz: float, design_hz: float) -> float:
    return theory.zvd_closed_loop_residual(1.0, frequency_hz, design_hz)


def _jerk_residual(distance: float, v_max: float, a_max: float, frequency_hz: float, design_hz: float) -> float:
    return theory.jerk_law_residual_ratio(distance, v_max, a_max, 1.0 / design_hz, frequency_hz)


def _shaper(name: str, **attributes: Any) -> Law:
    return Law(name, BANG_BANG, "shaper", _shaper_filter(name), shaper_options(name),
               takes_tolerance="tolerance" in shaper_options(name), takes_band="band_hz" in shaper_options(name),
               **attributes)


_JERK_OPTIONS = ("jerk_multiple", "jerk_time_s")
_OPTIMAL_OPTIONS = ("intervals", "time_budget_s")

_ROWS: tuple[Law, ...] = (
    Law("bangbang", BANG_BANG, "unfiltered", uses_mode=False, cycle_time=_bangbang_cycle_time),
    Law("jerk", SPACED_BANG_BANG, "box", _box_filter(False), _JERK_OPTIONS, cycle_time=_jerk_cycle_time,
        closed_form_residual=_jerk_residual),
    _shaper("zv", cycle_time=_zv_cycle_time, closed_form_residual=_zv_residual),
    _shaper("zvd", robust=True, cycle_time=_zvd_cycle_time, closed_form_residual=_zvd_residual),
    _shaper("zvdd", robust=True),
    _shaper("mzv"),
    _shaper("ei", robust=True),
    _shaper("2hump_ei", robust=True),
    _shaper("3hump_ei", robust=True),
    _shaper("si", robust=True),
    _shaper("um_zv", positive=False),
    *(Law(name, SmoothBase(SMOOTH_LAWS[name]), "smooth", uses_mode=False) for name in ("sine", "square_sine", "minjerk")),
    Law("damped_jerk", SPACED_BANG_BANG, "damped_box", _box_filter(True), _JERK_OPTIONS),
    Law("optimal", OPTIMAL, "optimal", options=_OPTIMAL_OPTIONS, fallback="zv"),
    Law("optimal_robust", OPTIMAL_BAND, "optimal", options=("tolerance", "band_fraction", "band_hz", *_OPTIMAL_OPTIONS),
        fallback="si", takes_tolerance=True, takes_band=True, robust=True),
)

LAWS: dict[str, Law] = {row.name: row for row in _ROWS}
"""Every law by name, in the order of ``laws.LAW_NAMES``."""



def law_row(law: str) -> Law:
    """The row of ``law``; ValueError names the laws there are."""
    return LAWS[require_choice("law", law, tuple(LAWS))]
