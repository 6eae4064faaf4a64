"""Input shapers: one short design function per shaper and a table that selects them
(Singer & Seering; Singhose; the paper's section 2.4). Their residual ratio is the
filters' own, ``Filter.residual_ratio``.

A shaper is F(s) = Σ A_i e^{−s t_i} with t_0 = 0 < t_1 < … and Σ A_i = 1. With
K = exp(−ζπ/√(1 − ζ²)) and the damped period T_d = 1/f_d, the exact damped forms are

- ZV:   A = [1, K]/(1+K),                     t = [0, ½]·T_d
- ZVD:  A = [1, 2K, K²]/(1+K)²,               t = [0, ½, 1]·T_d
- ZVDD: A = [1, 3K, 3K², K³]/(1+K)³,          t = [0, ½, 1, 3/2]·T_d
- MZV:  A ∝ [1−1/√2, (√2−1)K', (1−1/√2)K'²],  t = [0, 3/8, 3/4]·T_d, K' = K^{3/4}

EI, 2-hump EI and 3-hump EI use Singhose's closed forms at ζ = 0 and an exact numerical
solution of the same design conditions for ζ > 0 (``shaper_design.ei_family``). SI is
the shortest positive shaper whose residual stays at or below the tolerance over a
user-given band (``shaper_design.specified_insensitivity``). UM-ZV (A = [1, −1, 1]) is a
negative shaper: its output can exceed the base's limits, so it is marked
``needs_headroom``.
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from collections.abc import Callable
from types import MappingProxyType
from typing import Any

import numpy as np

from flexaxis_msgs_py.checks import require_band, require_choice, require_known_options, require_tolerance
from flexaxis_planner.filters.impulse import ImpulseShaper
from flexaxis_planner.filters.shaper_design import ei_family, specified_insensitivity, um_zv_times
from flexaxis_planner.machine import Mode

__all__ = [
    "SHAPER_NAMES",
    "DEFAULT_TOLERANCE",
    "DEFAULT_BAND_FRACTION",
    "make_shaper",
    "ImpulseShaper",
]

DEFAULT_TOLERANCE = 0.05
DEFAULT_BAND_FRACTION = 0.2


def _k(mode: Mode, fraction: float = 1.0) -> float:
    z = mode.damping_ratio
    return math.exp(-fraction * z * math.pi / math.sqrt(1.0 - z * z))


def _binomial_zv(mode: Mode, power: int) -> tuple[np.ndarray, np.ndarray]:
    """ZV^power: A_i ∝ C(power, i)·K^i at t_i = i·T_d/2 (ZV, ZVD, ZVDD)."""
    k = _k(mode)
    a = np.array([math.comb(power, i) * k**i for i in range(power + 1)])
    return a / a.sum(), 0.5 * mode.damped_period_s * np.arange(power + 1)


def _zv(mode: Mode) -> tuple[np.ndarray, np.ndarray]:
    return _binomial_zv(mode, 1)


def _zvd(mode: Mode) -> tuple[np.ndarray, np.ndarray]:
    return _binomial_zv(mode, 2)


def _zvdd(mode: Mode) -> tuple[np.ndarray, np.ndarray]:
    return _binomial_zv(mode, 3)


def _mzv(mode: Mode) -> tuple[np.ndarray, np.ndarray]:
    k = _k(mode, 0.75)
    a1 = 1.0 - 1.0 / math.sqrt(2.0)
    a = np.array([a1, (math.sqrt(2.0) - 1.0) * k, a1 * k * k])
    return a / a.sum(), np.array([0.0, 0.375, 0.75]) * mode.damped_period_s


def _ei_family(humps: int) -> Callable[..., tuple[np.ndarray, np.ndarray]]:
    def design(mode: Mode, tolerance: float = DEFAULT_TOLERANCE) -> tuple[np.ndarray, np.ndarray]:
        v = require_tolerance("tolerance", tolerance)
        a, t = ei_family(humps, v, mode.damping_ratio)
        return np.array(a), np.array(t) / mode.omega

    return design


def _um_zv(mode: Mode) -> tuple[np.ndarray, np.ndarray]:
    return np.array([1.0, -1.0, 1.0]), np.array(um_zv_times(mode.damping_ratio)) / mode.omega


def _si(mode: Mode, tolerance: float = DEFAULT_TOLERANCE, band_hz: Any = None,
        band_fraction: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    v = require_tolerance("tolerance", tolerance)
    band = si_band(mode.frequency_hz, band_hz, band_fraction)
    lam = (round(band[0] / mode.frequency_hz, 12), round(band[1] / mode.frequency_hz, 12))
    a, t, _ = specified_insensitivity(lam, v, mode.damping_ratio)
    return np.array(a), np.array(t) / mode.omega


def si_band(frequency_hz: float, band_hz: Any = None, band_fraction: float | None = None) -> tuple[float, float]:
    """The SI design band: ``band_hz`` = (low, high) containing the nominal frequency, or ±band_fraction."""
    if band_hz is not None and band_fraction is not None:
        raise ValueError("give either band_hz or band_fraction, not both")
    if band_hz is None:
        frac = DEFAULT_BAND_FRACTION if band_fraction is None else band_fraction
        frac = require_tolerance("band_fraction", frac)
        return frequency_hz * (1.0 - frac), frequency_hz * (1.0 + frac)
    return require_band("band_hz", band_hz, contains=frequency_hz)


_TABLE: dict[str, tuple[Callable[..., tuple[np.ndarray, np.ndarray]], tuple[str, ...]]] = {
    "zv": (_zv, ()),
    "zvd": (_zvd, ()),
    "zvdd": (_zvdd, ()),
    "mzv": (_mzv, ()),
    "ei": (_ei_family(1), ("tolerance",)),
    "2hump_ei": (_ei_family(2), ("tolerance",)),
    "3hump_ei": (_ei_family(3), ("tolerance",)),
    "si": (_si, ("tolerance", "band_hz", "band_fraction")),
    "um_zv": (_um_zv, ()),
}

SHAPER_NAMES: tuple[str, ...] = tuple(_TABLE)
"""Names accepted by ``make_shaper``."""


def shaper_options(name: str) -> tuple[str, ...]:
    """The keyword options a shaper design accepts."""
    return _TABLE[require_choice("shaper", name, SHAPER_NAMES)][1]


def make_shaper(name: str, frequency_hz: float, damping_ratio: float = 0.0, **options: Any) -> ImpulseShaper:
    """Design shaper ``name`` for the mode (``frequency_hz``, ``damping_ratio``).

    Options: ``tolerance`` (EI family and SI, in (0, 1), default 0.05); for SI also
    ``band_hz=(low, high)`` or ``band_fraction`` (default ±0.2). Returns an
    ``ImpulseShaper`` with ``.amplitudes`` and ``.times`` (numpy arrays).
    """
    require_choice("shaper", name, SHAPER_NAMES)
    require_known_options(f"shaper '{name}'", options, _TABLE[name][1])
    mode = Mode(frequency_hz, damping_ratio)  # validated before the cache sees the key
    frequency_hz, damping_ratio = mode.frequency_hz, mode.damping_ratio
    try:
        key = tuple(sorted((k, tuple(v) if isinstance(v, (list, np.ndarray)) else v) for k, v in options.items()))
        hash(key)
    except TypeError:
        return _design(name, frequency_hz, damping_ratio, **options)
    return _cached_design(name, frequency_hz, damping_ratio, key)


DESIGNS_KEPT = 512
"""Designs kept for reuse (the oldest go first)."""
_DESIGNS: OrderedDict[tuple, ImpulseShaper] = OrderedDict()
_DESIGNS_LOCK = threading.Lock()


def _cached_design(name: str, frequency_hz: float, damping_ratio: float, key: tuple) -> ImpulseShaper:
    """Shapers are immutable (read-only arrays): designs are shared between calls (and threads)."""
    entry = (name, frequency_hz, damping_ratio, key)
    with _DESIGNS_LOCK:
        shaper = _DESIGNS.get(entry)
    if shaper is None:
        shaper = _design(name, frequency_hz, damping_ratio, **dict(key))
        _keep([(entry, shaper)])
    return shaper


def _keep(items: list[tuple[tuple, ImpulseShaper]]) -> None:
    with _DESIGNS_LOCK:
        for entry, shaper in items:
            _DESIGNS[entry] = shaper
            _DESIGNS.move_to_end(entry)
        while len(_DESIGNS) > DESIGNS_KEPT:
            _DESIGNS.popitem(last=False)


def exported_designs() -> list[tuple[tuple, np.ndarray, np.ndarray, dict[str, Any]]]:
    """Every design kept, as plain values another process can take (:func:`import_designs`)."""
    with _DESIGNS_LOCK:
        return [(entry, np.asarray(s.amplitudes), np.asarray(s.times), dict(s.design)) for entry, s in _DESIGNS.items()]


def import_designs(designs: list[tuple[tuple, np.ndarray, np.ndarray, dict[str, Any]]]) -> None:
    """Keep designs made elsewhere (another process), so that asking for them here designs nothing."""
    _keep([(entry, ImpulseShaper(a, t, name=entry[0], design=MappingProxyType(dict(info))))
           for entry, a, t, info in designs])


def _design(name: str, frequency_hz: float, damping_ratio: float, **options: Any) -> ImpulseShaper:
    design, takes = _TABLE[name]
    mode = Mode(frequency_hz, damping_ratio)
    amplitudes, times = design(mode, **options)
    info = {"frequency_hz": mode.frequency_hz, "damping_ratio": mode.damping_ratio, **options}
    if "tolerance" in takes:
        info.setdefault("tolerance", DEFAULT_TOLERANCE)
    if "band_hz" in takes:
        info["band_hz"] = si_band(mode.frequency_hz, options.get("band_hz"), options.get("band_fraction"))
        info.pop("band_fraction", None)
    return ImpulseShaper(amplitudes, times, name=name, design=MappingProxyType(info))
