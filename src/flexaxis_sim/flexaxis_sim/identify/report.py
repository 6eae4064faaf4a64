"""What ``flexaxis identify`` prints and writes: the table, ``identify.json``, the figures, the YAML (also ``--sweep``'s).

JSON rule: numbers are numbers, booleans booleans; a number that is NaN (not measured:
one move gives no spread) or infinite is null.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from flexaxis_sim.identify.figures import file_label, joint_figure, residual_figure, sweep_figure
from flexaxis_sim.identify.modes import JointMode
from flexaxis_sim.identify.recommend import LawScore, Recommendation, planner_parameters, write_planner_yaml
from flexaxis_sim.identify.run import Identification
from flexaxis_sim.identify.sweep import SweepIdentification

__all__ = ["json_ready", "identification_json", "format_table", "format_recommendations", "write_outputs",
           "sweep_json", "format_sweep", "write_sweep_outputs"]

_UNITS = {"position": "m", "velocity": "m/s", "effort": "N", "acceleration": "m/s^2"}


def json_ready(value: Any) -> Any:
    """``value`` with NaN and infinities as None, tuples as lists, numpy scalars as Python numbers."""
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    return value


def _mode_json(mode: Any) -> dict[str, Any]:
    return {key: getattr(mode, key) for key in ("frequency_hz", "frequency_std_hz", "damping_ratio", "damping_std",
                                                "amplitude", "residual_rms", "windows_used")}


def _recommendation_json(rec: Recommendation) -> dict[str, Any]:
    return {
        "joint": rec.joint,
        "frequency_hz": rec.frequency_hz,
        "damping_ratio": rec.damping_ratio,
        "band_hz": list(rec.band_hz),
        "asked_band_hz": None if rec.asked_band_hz is None else list(rec.asked_band_hz),
        "tolerance": rec.tolerance,
        "reference_move": {"distance_m": rec.distance_m, **rec.limits},
        "modes": [{"frequency_hz": f, "damping_ratio": z} for f, z in rec.modes],
        "laws": [row.move_row() for row in rec.rows],
        "recommended": rec.recommended.law if rec.recommended else None,
        "recommended_options": rec.recommended.options if rec.recommended else None,
        "planner_parameters": planner_parameters(rec) if rec.recommended else None,
        "reason": rec.reason,
    }


def identification_json(ident: Identification, recommendations: list[Recommendation] | None = None,
                        files: dict[str, Any] | None = None) -> dict[str, Any]:
    """identify.json's content (JSON rule in the module docstring)."""
    joints = {}
    for name, result in ident.joints.items():
        joints[name] = {
            "modes": [asdict(mode) for mode in result.modes],
            "moves": [{
                "label": m.window.label,
                "source": m.window.source,
                "start_s": m.window.start_s,
                "end_s": m.window.end_s,
                "free_start_s": m.window.free_start_s,
                "free_end_s": m.window.free_end_s,
                "position_m": m.position_m,
                "modes": [_mode_json(x) for x in m.modes],
                "note": m.note,
            } for m in result.moves],
            "moved": result.moved,
            "cut_short": result.cut_short,
            "note": result.note,
        }
    out = {
        "bag": str(ident.path),
        "reader": ident.reader,
        "topic": ident.topic,
        "signal": ident.quantity,
        "moves_from": ident.moves_from,
        "joints": joints,
        "problems": ident.problems,
        "notes": ident.notes,
    }
    if recommendations is not None:
        out["recommendations"] = {rec.joint: _recommendation_json(rec) for rec in recommendations}
    if files is not None:
        out["files"] = files
    return json_ready(out)


def _num(value: float, fmt: str) -> str:
    return format(value, fmt) if math.isfinite(value) else "-"


def _mode_line(name: str, moves: int, mode: JointMode | None, note: str) -> str:
    if mode is None:
        return f"{name:<14} {moves:>5}  {'-':>10} {'-':>9} {'-':>9} {'-':>19} {'-':>8} {'-':>8}  {note}"
    return (f"{name:<14} {moves:>5}  {mode.frequency_hz:>10.4f} {_num(mode.frequency_std_hz, '9.4f')} "
            f"{mode.damping_ratio:>9.5f} {mode.frequency_min_hz:>9.4f}..{mode.frequency_max_hz:<9.4f} "
            f"{_num(mode.damping_std, '8.5f')} {mode.moves:>8}  "
            + "; ".join(n for n in ("varies over the stroke" if mode.varies_over_stroke else note, mode.note) if n))


def format_table(ident: Identification) -> str:
    """The modes of every joint, one line per mode."""
    lines = [
        f"{ident.path} ({ident.reader} reader): {ident.topic}, {ident.quantity}; moves from {ident.moves_from}",
        f"{'joint':<14} {'moves':>5}  {'f [Hz]':>10} {'f std':>9} {'zeta':>9} {'f min..max [Hz]':>19} "
        f"{'zeta std':>8} {'found in':>8}",
    ]
    for name, result in ident.joints.items():
        if not result.modes:
            lines.append(_mode_line(name, len(result.moves), None, result.note))
        for k, mode in enumerate(result.modes):
            lines.append(_mode_line(name if k == 0 else "", len(result.moves), mode, ""))
    for note in ident.notes:
        lines.append(f"note: {note}")
    return "\n".join(lines)


def _band_text(rec: Recommendation) -> str:
    """The band judged over; the band asked beside it when the two differ (the judged one is symmetric)."""
    low, high = rec.band_hz
    judged = f"{low:.6g}..{high:.6g} Hz"
    if rec.asked_band_hz is None or all(math.isclose(a, b, rel_tol=1e-9) for a, b in zip(rec.asked_band_hz, rec.band_hz)):
        return judged
    a_low, a_high = rec.asked_band_hz
    return f"{a_low:g}..{a_high:g} Hz asked, judged over {judged} (symmetric about {rec.frequency_hz:.6g} Hz)"


def format_recommendations(recommendations: list[Recommendation]) -> str:
    """Per joint: every candidate's duration cost, worst residual over the band and verdict."""
    lines = []
    for rec in recommendations:
        lines.append("")
        lines.append(f"{rec.joint}: {rec.frequency_hz:.4f} Hz, zeta {rec.damping_ratio:.5f}, band {_band_text(rec)}, "
                     f"tolerance {rec.tolerance:g}; reference move "
                     f"{rec.distance_m:g} m at {rec.limits['max_velocity']:g} m/s, {rec.limits['max_acceleration']:g} m/s^2")
        lines.append(f"  {'law':<16} {'duration [s]':>12} {'cost [ms]':>9} {'worst V':>8}  verdict")
        for row in sorted(rec.rows, key=lambda r: r.duration_s):
            name = row.law + (f" k={row.options['jerk_multiple']}" if "jerk_multiple" in row.options else "")
            lines.append(f"  {name:<16} {row.duration_s:>12.4f} {row.cost_s * 1e3:>9.1f} {row.worst_residual:>8.4f}  "
                         f"{row.verdict}{' (needs headroom)' if row.needs_headroom else ''}")
        if rec.recommended is None:
            lines.append(f"  no recommendation: {rec.reason}")
    return "\n".join(lines)


def write_outputs(ident: Identification, out: Path, recommendations: list[Recommendation] | None = None,
                  figures: bool = True) -> dict[str, Any]:
    """identify.json, a figure per joint, and per recommendation its YAML and residual figure."""
    out.mkdir(parents=True, exist_ok=True)
    files: dict[str, Any] = {"json": str(out / "identify.json"), "figures": [], "params": {}}
    unit = _UNITS.get(ident.quantity, "m")
    if figures:
        for name, result in ident.joints.items():
            if result.moves:
                files["figures"].append(str(joint_figure(result, unit, out / f"identify_{file_label(name)}.png")))
    for rec in recommendations or []:
        if rec.recommended is not None:
            path = write_planner_yaml(rec, out / f"planner_{file_label(rec.joint)}.yaml")
            files["params"][rec.joint] = str(path)
        if figures and rec.rows[1:]:
            files["figures"].append(str(residual_figure(rec, out / f"residual_{file_label(rec.joint)}.png")))
    data = identification_json(ident, recommendations, files)
    (out / "identify.json").write_text(json.dumps(data, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    return files


def _score_json(row: LawScore) -> dict[str, Any]:
    return {"law": row.law, "options": row.options, "remaining_vibration": row.remaining,
            "added_time_s": row.added_time_s, "meets": row.meets, "note": row.note}


def sweep_json(ident: SweepIdentification, recommendations: list[Recommendation], files: dict[str, Any] | None = None
               ) -> dict[str, Any]:
    """identify.json of ``--sweep`` (JSON rule in the module docstring)."""
    joints = {}
    for name, result in ident.joints.items():
        response = result.response
        joints[name] = {
            "period_s": result.period_s,
            "samples": result.samples,
            "resolution_hz": response.resolution_hz if response else None,
            "segments": response.segments if response else None,
            "band_hz": list(response.band_hz) if response else None,
            "median_coherence": float(np.median(response.coherence[response.in_band]))
            if response is not None and np.any(response.in_band) else None,
            "modes": [m.as_dict() for m in result.modes],
            "laws": [_score_json(r) for r in result.scores],
            "recommended": result.best.law if result.best else None,
            "note": result.note,
        }
    out = {
        "bag": str(ident.path),
        "reader": ident.reader,
        "analysis": "sweep",
        "setpoint_topic": ident.setpoint_topic,
        "topic": ident.topic,
        "scores": "remaining vibration: sum V(f)|G(f)|^2 / sum |G(f)|^2 over the coherent bins reaching max/20, "
                  "against the unshaped move (1.0) for every row",
        "joints": joints,
        "recommendations": {rec.joint: _recommendation_json(rec) for rec in recommendations},
        "problems": ident.problems,
    }
    if files is not None:
        out["files"] = files
    return json_ready(out)


def format_sweep(ident: SweepIdentification) -> str:
    """Per joint: the modes, then every law's remaining vibration and added time."""
    lines = [f"{ident.path} ({ident.reader} reader): {ident.setpoint_topic} -> {ident.topic}, frequency response"]
    for name, result in ident.joints.items():
        response = result.response
        head = f"\n{name}:"
        if response is not None:
            head += (f" {response.band_hz[0]:.3g}..{response.band_hz[1]:.3g} Hz, {response.resolution_hz:.3g} Hz bins, "
                     f"{response.segments} segments")
        lines.append(head + (f"; {result.note}" if result.note else ""))
        if result.modes:
            lines.append(f"  {'f [Hz]':>10} {'f std':>8} {'zeta':>8} {'zeta std':>8} {'band [Hz]':>17}")
        for m in result.modes:
            lines.append(f"  {m.frequency_hz:>10.4f} {m.frequency_sigma_hz:>8.4f} {m.damping_ratio:>8.5f} "
                         f"{m.damping_sigma:>8.5f} {m.band_hz[0]:>8.3f}..{m.band_hz[1]:<8.3f} {m.note}".rstrip())
        if result.scores:
            lines.append(f"  {'law':<12} {'remaining':>10} {'added [ms]':>10}  verdict (remaining vibration vs unshaped)")
        for row in result.scores:
            verdict = "recommended" if row is result.best else ("meets" if row.meets else "fails")
            remaining = f"{100 * row.remaining:9.2f}%" if math.isfinite(row.remaining) else f"{'-':>10}"
            added = _num(1e3 * row.added_time_s, "10.1f")
            note = row.note if not row.meets else (f"{verdict} ({row.note})" if row.note else verdict)
            lines.append(f"  {row.law:<12} {remaining} {added:>10}  {note}")
    return "\n".join(lines)


def write_sweep_outputs(ident: SweepIdentification, out: Path, recommendations: list[Recommendation],
                        figures: bool = True) -> dict[str, Any]:
    """identify.json, per joint a figure, and per recommendation its planner YAML."""
    out.mkdir(parents=True, exist_ok=True)
    files: dict[str, Any] = {"json": str(out / "identify.json"), "figures": [], "params": {}}
    if figures:
        for name, result in ident.joints.items():
            if result.response is not None:
                files["figures"].append(str(sweep_figure(result, out / f"sweep_{file_label(name)}.png")))
    for rec in recommendations:
        if rec.recommended is not None:
            files["params"][rec.joint] = str(write_planner_yaml(rec, out / f"planner_{file_label(rec.joint)}.yaml"))
    data = sweep_json(ident, recommendations, files)
    (out / "identify.json").write_text(json.dumps(data, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    return files
