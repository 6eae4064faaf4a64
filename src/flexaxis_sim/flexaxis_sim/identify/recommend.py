"""The law to use for an identified mode, and the planner parameter file that sets it.

The candidates and their worst residual over the band come from
:func:`flexaxis_planner.tuning.select_law` (every positive shaper, the EI family and SI
designed with ``tolerance``, SI for the band, the jerk and damped-jerk boxes T_j = k/f,
k = 1..3); V is the filter ratio |F(-zeta w + j w_d)| / F(0) (the shaped move's residual
over the unshaped move's with the same base). The planner node designs SI for the
symmetric band f (1 +- insensitivity), so the band evaluated is the symmetric hull of the
given one, which contains it. Each candidate's duration cost is the time its planned
reference move (``plan``, 0 to ``distance_m`` under the limits) takes beyond the
bang-bang move's. The band-robust optimal law (the table's optimal row that takes a band,
``optimal_robust``) is a candidate too, planned on the reference move with the tolerance and
the band; its worst residual is ``band_residual``'s on the planned move (the residual after the
move over a_max/omega^2, at most the tolerance when it meets it: no more than a shaped step with
V at the tolerance leaves). The recommendation is the fastest candidate whose worst residual over
the band meets the tolerance.

On a measured frequency response (``score_on_response``, ``flexaxis identify --sweep``): every
filtered law of the law table, its filter designed for the modes found
(cascaded, one per mode), scored on the measured response in the spirit of Klipper's shaper
calibration: W = |G|² on the band's coherent bins (the position's response: the tolerance is on
position) counts where it reaches Klipper's threshold max W / 20 (below it, e.g. G's quasi-static
plateau 1/ω₁², is no resonance), and the remaining vibration is Σ V W / Σ W over those bins,
V(f) = |F(−ζω + jω_d)| / F(0) the filter's residual for a mode at f with the lowest damping found.
(Klipper subtracts the threshold from V W and W instead; on identified modes that zeroes every
shaper tuned to them, so the rows would not differ.) The reference of every row is the unshaped
move (V = 1 everywhere: 100 %, the ``bangbang`` row). A row's
added time is its filter's duration (the delay it adds to any move; its smoothing). The
recommendation is the shortest positive filter (as ``tuning.select_law``'s candidates: a negative
impulse needs actuator headroom) whose remaining vibration stays below ``margin`` times the tolerance.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from flexaxis_msgs_py.checks import require_in_range, require_positive, require_tolerance
from flexaxis_planner.band_residual import worst_band_residual
from flexaxis_planner.bases.optimal import BAND_SLACK
from flexaxis_planner.law_table import LAWS
from flexaxis_planner.laws import law_filter, plan
from flexaxis_planner.machine import Limits, Mode
from flexaxis_planner.tuning import Candidate, select_law
from flexaxis_sim.identify.response import FrequencyResponse, ResponseMode

__all__ = ["LawRow", "Recommendation", "recommend", "planner_parameters", "planner_yaml", "write_planner_yaml",
           "MIN_INSENSITIVITY", "MAX_INSENSITIVITY", "LawScore", "score_on_response", "VIBRATION_REDUCTION",
           "response_recommendation"]

MIN_INSENSITIVITY = 1e-3
"""The narrowest band half-width used (the planner's ``insensitivity`` must be > 0)."""
MAX_INSENSITIVITY = 0.9
"""The planner's upper limit of ``insensitivity``."""
VIBRATION_REDUCTION = 20.0
"""Klipper's threshold: bins of the measured response below max W / VIBRATION_REDUCTION count as no resonance."""


LawRow = Candidate
"""One candidate law on the reference move: ``tuning.Candidate`` costed (``Candidate.on_move``)."""


@dataclass
class Recommendation:
    """The table of candidates on the reference move and the one recommended (None if none meets)."""

    joint: str
    frequency_hz: float
    damping_ratio: float
    band_hz: tuple[float, float]
    """The band the candidates are judged over: symmetric about frequency_hz, covering the band asked."""
    insensitivity: float
    tolerance: float
    distance_m: float
    limits: dict[str, float]
    rows: list[LawRow] = field(default_factory=list)
    recommended: LawRow | None = None
    reason: str = ""
    asked_band_hz: tuple[float, float] | None = None
    """The band as given (``--band`` or the identified uncertainty band)."""
    modes: tuple[tuple[float, float], ...] = ()
    """Every mode of the joint, (frequency_hz, damping_ratio), the judged one first: the planner file carries them all."""

    def filter_of(self, row: LawRow) -> Any:
        """The filter of a candidate (None for the unshaped bang-bang)."""
        return law_filter(row.law, [Mode(self.frequency_hz, self.damping_ratio)], dict(row.options))


def recommend(joint: str, frequency_hz: float, damping_ratio: float, band_hz: tuple[float, float], *,
              tolerance: float = 0.05, distance_m: float = 0.5, max_velocity: float = 1.0,
              max_acceleration: float = 4.0, max_jerk: float = 100.0, dt: float = 1e-3,
              other_modes: tuple[tuple[float, float], ...] = ()) -> Recommendation:
    """Every candidate's cost and worst residual over the band, and the fastest that meets ``tolerance``.

    ``other_modes``: the joint's further modes (frequency_hz, damping_ratio), written to the planner file
    beside the judged one (the planner cascades the law's filter over every mode)."""
    f = require_positive("frequency_hz", frequency_hz)
    z = min(max(float(damping_ratio), 0.0), 0.999) if math.isfinite(damping_ratio) else 0.0
    tol = require_tolerance("--tolerance", tolerance)
    distance = require_positive("--distance", distance_m)
    low, high = (float(band_hz[0]), float(band_hz[1]))
    if not (math.isfinite(low) and math.isfinite(high) and 0 < low <= f <= high):
        raise ValueError(f"--band must contain the mode's {f:g} Hz with 0 < low <= high, got {low:g}..{high:g} Hz")
    x = min(max((f - low) / f, (high - f) / f, MIN_INSENSITIVITY), MAX_INSENSITIVITY)
    band = (f * (1 - x), f * (1 + x))
    limits = Limits(require_positive("--max-velocity", max_velocity), require_positive("--max-acceleration", max_acceleration),
                    require_positive("--max-jerk", max_jerk))
    mode = Mode(f, z)
    out = Recommendation(joint, f, z, band, x, tol, distance,
                         {"max_velocity": float(max_velocity), "max_acceleration": float(max_acceleration),
                          "max_jerk": float(max_jerk)}, asked_band_hz=(low, high),
                         modes=((f, z),) + tuple((require_positive("frequency_hz", fo), float(zo)) for fo, zo in other_modes))
    base = plan("bangbang", 0.0, distance, limits, mode, dt).duration_s
    out.rows.append(Candidate("bangbang", {}, 0.0, 1.0, False, False).on_move(base, 0.0, "unshaped reference"))
    try:
        selection = select_law(f, tol, band_hz=band, damping_ratio=z)
    except ValueError as exc:
        out.reason = str(exc)
        return out
    for candidate in selection.candidates:
        duration = plan(candidate.law, 0.0, distance, limits, mode, dt, **candidate.options).duration_s
        verdict = "meets" if candidate.meets_tolerance else "fails"
        out.rows.append(replace(candidate, options=dict(candidate.options)).on_move(duration, duration - base, verdict))
    for row in LAWS.values():
        if row.family == "optimal" and row.takes_band:
            opts = {"tolerance": tol, "band_fraction": x}
            traj = plan(row.name, 0.0, distance, limits, mode, dt, **opts)
            worst = worst_band_residual(traj.position, dt, [(band[0], band[1], z)], float(max_acceleration))
            fallback = traj.metadata.get("fallback")
            meets = worst <= tol * (1.0 + BAND_SLACK)
            verdict = ("meets" if meets else "fails") + (f" (fell back on {fallback['law']})" if fallback else "")
            out.rows.append(Candidate(row.name, opts, traj.duration_s - base, worst, meets, False).on_move(
                traj.duration_s, traj.duration_s - base, verdict))
    feasible = [row for row in out.rows if row.meets_tolerance]
    best = min(feasible, key=lambda row: (row.duration_s, row.worst_residual))
    out.rows = [replace(r, verdict="recommended") if r is best else r for r in out.rows]
    out.recommended = next(r for r in out.rows if r.verdict == "recommended")
    return out


def _yaml_value(value: Any) -> str:
    """A YAML scalar or flow list: strings double-quoted (rcl reads a bare ``y`` as a boolean)."""
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return "[" + ", ".join(_yaml_value(v) for v in value) + "]"
    if isinstance(value, float):
        return repr(float(value))
    return str(value)


def planner_parameters(rec: Recommendation) -> dict[str, Any]:
    """The planner node's parameters that select the recommended law for this joint."""
    assert rec.recommended is not None
    row = rec.recommended
    every = rec.modes[1:]
    modes = {} if not every else {
        f"modes.{rec.joint}.frequency_hz": [float(rec.frequency_hz)] + [float(f) for f, _ in every],
        f"modes.{rec.joint}.damping_ratio": [float(rec.damping_ratio)] + [float(z) for _, z in every],
    }
    return {
        "law": row.law,
        "frequency_hz": float(rec.frequency_hz),
        "damping_ratio": float(rec.damping_ratio),
        **modes,
        "jerk_multiple": int(row.options.get("jerk_multiple", 1)),
        "tolerance": float(rec.tolerance),
        "insensitivity": float(rec.insensitivity),
        "max_velocity": [rec.limits["max_velocity"]],
        "max_acceleration": [rec.limits["max_acceleration"]],
        "max_jerk": [rec.limits["max_jerk"]],
    }


def planner_yaml(rec: Recommendation) -> str:
    """A ROS 2 parameter file (``--params-file``, ``flexaxis launch --params``) for a planner of this joint."""
    lines = [
        f"# flexaxis recommend: joint {rec.joint!r}, mode {rec.frequency_hz:.4f} Hz, damping {rec.damping_ratio:.5f},",
        f"# band {rec.band_hz[0]:.4f}..{rec.band_hz[1]:.4f} Hz, tolerance {rec.tolerance:g}: "
        f"{rec.recommended.law if rec.recommended else 'none'} (worst residual "
        f"{rec.recommended.worst_residual if rec.recommended else math.nan:.4f}).",
        *([f"# Every mode found: {', '.join(f'{f:.4f} Hz (zeta {z:.5f})' for f, z in rec.modes)}; the planner "
           "cascades the law's filter over each (judged above on the first)."] if len(rec.modes) > 1 else []),
        "/**:",
        "  ros__parameters:",
        f"    joints: {_yaml_value([rec.joint])}",
        "planner:",
        "  ros__parameters:",
    ]
    lines += [f"    {name}: {_yaml_value(value)}" for name, value in planner_parameters(rec).items()]
    return "\n".join(lines) + "\n"


def write_planner_yaml(rec: Recommendation, path: Path) -> Path:
    path.write_text(planner_yaml(rec), encoding="utf-8")
    return path


@dataclass(frozen=True)
class LawScore:
    """A law's filter on the measured response: remaining vibration (fraction of unshaped), added time, curve."""

    law: str
    options: dict
    remaining: float
    added_time_s: float
    residual_curve: np.ndarray = field(repr=False)
    """V(f)|G(f)| on the response's bins (the unshaped curve is |G|); NaN when the law cannot be designed."""
    meets: bool = False
    note: str = ""


def score_on_response(response: FrequencyResponse, modes: list[ResponseMode], *, tolerance: float = 0.05,
                      margin: float = 0.8) -> tuple[list[LawScore], LawScore | None]:
    """Every filtered law on the measured response (module docs), shortest filter first; and the recommended one."""
    tol = require_tolerance("tolerance", tolerance)
    keep = require_in_range("margin", margin, 0.0, 1.0, low_inclusive=False)
    if not modes:
        return [], None
    use = response.in_band
    f = response.frequency_hz
    magnitude = np.where(use, np.abs(response.relative), 0.0)
    weight = magnitude**2
    weight = np.where(weight >= weight.max() / VIBRATION_REDUCTION, weight, 0.0)
    total = float(np.sum(weight))
    zeta = min(m.damping_ratio for m in modes)
    design = [Mode(m.frequency_hz, m.damping_ratio) for m in modes]
    rows = [LawScore("bangbang", {}, 1.0, 0.0, magnitude.copy(), 1.0 <= keep * tol, "unshaped: the reference")]
    for row in LAWS.values():
        if not row.filtered:
            continue
        options = {"tolerance": tol} if row.takes_tolerance else {}
        try:
            filt = law_filter(row.name, design, options)
        except ValueError as exc:  # e.g. one damped box per cascade: the law cannot shape these modes
            rows.append(LawScore(row.name, options, math.nan, math.nan, np.full(f.shape, np.nan), False, str(exc)))
            continue
        v = np.ones_like(f)
        v[f > 0] = filt.residual_ratio(f[f > 0], zeta)
        remaining = float(np.sum(v * weight) / total)
        rows.append(LawScore(row.name, options, remaining, float(filt.duration_s), v * magnitude,
                             remaining <= keep * tol, "" if row.positive else "needs actuator headroom"))
    rows.sort(key=lambda r: (math.isnan(r.added_time_s), r.added_time_s, r.remaining))
    best = next((r for r in rows if r.meets and LAWS[r.law].positive), None)  # as select_law: positive impulses
    return rows, best


def response_recommendation(joint: str, modes: list[ResponseMode], best: LawScore | None, *, tolerance: float = 0.05,
                            **reference: float) -> Recommendation:
    """The planner file's recommendation from a measured response: ``recommend``'s table on the reference move
    for the strongest mode (every mode carried), its recommended law the response's ``best`` (None if none)."""
    first = modes[0]
    rec = recommend(joint, first.frequency_hz, first.damping_ratio, first.band_hz, tolerance=tolerance,
                    other_modes=tuple((m.frequency_hz, m.damping_ratio) for m in modes[1:]), **reference)
    move_choice = rec.recommended.law if rec.recommended else "none"
    rows = [replace(r, verdict="meets") if r.verdict == "recommended" else r for r in rec.rows]
    if best is None:
        return replace(rec, rows=rows, recommended=None,
                       reason=f"no law leaves less than the margin times {tolerance:g} of the measured vibration")
    row = Candidate(best.law, dict(best.options), best.added_time_s, best.remaining, True, False).on_move(
        math.nan, math.nan, "recommended on the measured response")
    return replace(rec, rows=rows, recommended=row,
                   reason=f"the fastest law on the measured response (remaining vibration {100 * best.remaining:.2f} %); "
                          f"on the reference move alone: {move_choice}")
