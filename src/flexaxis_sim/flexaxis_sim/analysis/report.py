"""The outputs of ``flexaxis analyze``: a table, ``summary.json``, ``report.md`` and figures.

:func:`write_outputs` writes them all for an :class:`~flexaxis_sim.analysis.results.Analysis`;
:func:`summary` builds the summary.json mapping, :func:`format_table` the printed table.

JSON rule: a number that is NaN (not measured, e.g. no mode identified) or infinite
(``cycle_time_s`` of a move that never entered the band) is written as ``null``;
``settled`` tells the two cycle-time cases apart. The file is always valid JSON
(``allow_nan=False``).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any
from urllib.parse import quote

import numpy as np

from flexaxis_msgs_py.json_rules import json_safe
from flexaxis_msgs_py.moves import PATH_REPORT_KEYS, REPORT_KEYS
from flexaxis_sim.analysis.bound import band_residual_of, move_bound_s, over_bound
from flexaxis_sim.analysis.compare import MATCH_ABS_TOL, MATCH_REL_TOL
from flexaxis_sim.analysis.results import Analysis, MoveAnalysis

__all__ = [
    "NULL_RULE",
    "SCHEMA",
    "by_law",
    "by_law_and_case",
    "format_table",
    "json_safe",
    "move_entry",
    "percent_of_bangbang",
    "report_markdown",
    "residual_mm",
    "summary",
    "write_outputs",
]

SCHEMA = "flexaxis.analysis/1"
NULL_RULE = (
    "null stands for a number that is NaN (not measured: no samples, no mode identified) "
    "or infinite (cycle_time_s of a move that never stays in the band; settled is then false)"
)
TIMES_RULE = (
    "duration_s is the planned T_f (the planner's move event), t_final_s the stamp of the first setpoint at or "
    "after it, where the free response is measured from (later by less than one servo period); the tables' T_f "
    "is duration_s"
)
"""Which of the two end times the tables print (summary.json says it beside the moves)."""
MOVE_KEYS = ("joint", "distance_m", *REPORT_KEYS, *PATH_REPORT_KEYS)
"""Keys of every ``moves`` entry: the move report's values, with the joint and distance (a point move's
``PATH_REPORT_KEYS`` None)."""


def move_entry(move: MoveAnalysis) -> dict[str, Any]:
    """One ``moves`` entry: the recomputed metrics, the planner's mode and limits, the monitor's report."""
    values = {**move.values, "joint": move.joint, "distance_m": move.distance_m}
    entry: dict[str, Any] = {key: values.get(key) for key in MOVE_KEYS}
    entry.update(
        frequency_hz=float(move.move.frequency_hz),
        damping_ratio=float(move.move.damping_ratio),
        max_velocity=move.limit("max_velocity"),
        max_acceleration=move.limit("max_acceleration"),
        max_jerk=move.limit("max_jerk"),
        zero_vibration_bound_s=move_bound_s(move),
        duration_over_bound=over_bound(move, "duration_s"),
        cycle_time_over_bound=over_bound(move, "cycle_time_s"),
        band_residual=band_residual_of(move),
        monitor=None if move.monitor is None else {k: move.monitor[k] for k in move.monitor},
        matches_monitor=move.matches_monitor,
        mismatches=list(move.mismatches),
    )
    return entry


def _stats(values: Sequence[float]) -> dict[str, Any]:
    finite = [v for v in values if math.isfinite(v)]
    if not finite:
        return {"mean": None, "min": None, "max": None, "count": 0}
    return {"mean": float(np.mean(finite)), "min": min(finite), "max": max(finite), "count": len(finite)}


BANGBANG = "bangbang"
"""The paper's reference move for percentages (the bang-bang in acceleration)."""


def _group_stats(moves: Sequence[MoveAnalysis]) -> dict[str, Any]:
    return {
        "moves": len(moves),
        "settled": sum(bool(m.values.get("settled")) for m in moves),
        "residual_vibration_m": _stats([m.values["residual_vibration_m"] for m in moves]),
        "max_error_after_m": _stats([m.values["max_error_after_m"] for m in moves]),
        "cycle_time_s": _stats([m.values["cycle_time_s"] for m in moves]),
        "duration_s": _stats([m.values["duration_s"] for m in moves]),
    }


def by_law_and_case(analysis: Analysis) -> list[dict[str, Any]]:
    """Residual vibration and cycle time per (law, case), in order of first appearance."""
    groups: dict[tuple[str, str], list[MoveAnalysis]] = {}
    for move in analysis.moves:
        groups.setdefault((move.law, move.case), []).append(move)
    return [{"law": law, "case": case, **_group_stats(moves)} for (law, case), moves in groups.items()]


def _mean(values: Iterable[Any]) -> float:
    finite = [float(v) for v in values if v is not None and math.isfinite(float(v))]
    return float(np.mean(finite)) if finite else math.nan


def percent_of_bangbang(moves: Sequence[MoveAnalysis], reference: Sequence[MoveAnalysis], key: str) -> float:
    """100 × the mean of ``key`` over ``moves`` / the bang-bang's mean over the same (case, joint) pairs.

    Only pairs both ran with a finite value count, so a law is never compared with other cases than
    its reference's. NaN without a bang-bang move to compare with.
    """
    ref = {(m.case, m.joint): float(m.values[key]) for m in reference}
    pairs = [(float(m.values[key]), ref[(m.case, m.joint)]) for m in moves if (m.case, m.joint) in ref]
    pairs = [(a, b) for a, b in pairs if math.isfinite(a) and math.isfinite(b)]
    if not pairs or sum(b for _, b in pairs) <= 0:
        return math.nan
    return 100.0 * sum(a for a, _ in pairs) / sum(b for _, b in pairs)


def by_law(analysis: Analysis) -> list[dict[str, Any]]:
    """Per law, over all its moves (every case): statistics, and cycle time and residual as % of bang-bang."""
    groups: dict[str, list[MoveAnalysis]] = {}
    for move in analysis.moves:
        groups.setdefault(move.law, []).append(move)
    reference = groups.get(BANGBANG, [])
    return [
        {
            "law": law,
            "cases": list(dict.fromkeys(m.case for m in moves)),
            **_group_stats(moves),
            "cycle_time_percent_of_bangbang": percent_of_bangbang(moves, reference, "cycle_time_s"),
            "residual_percent_of_bangbang": percent_of_bangbang(moves, reference, "residual_vibration_m"),
            # T_f and cycle time over the zero-vibration bound (law optimal), mean over the moves
            "duration_over_bound": _mean(over_bound(m, "duration_s") for m in moves),
            "cycle_time_over_bound": _mean(over_bound(m, "cycle_time_s") for m in moves),
            # the worst residual over ±20 % of the planner's mode the recorded setpoints leave (a_max/ω²)
            "band_residual": max((b for b in (band_residual_of(m) for m in moves) if math.isfinite(b)),
                                 default=math.nan),
        }
        for law, moves in groups.items()
    ]


def summary(analysis: Analysis, config_overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The summary.json mapping (already JSON-safe): schema, bag, config, streams, monitor, moves, by_law,
    by_law_and_case."""
    config = {**analysis.config, **dict(config_overrides or {})}
    compared = analysis.compared
    data = {
        "schema": SCHEMA,
        "null_rule": NULL_RULE,
        "times_rule": TIMES_RULE,
        "bag": {
            "path": analysis.path,
            "files": [p.name for p in analysis.files],
            "complete": analysis.complete,
            "problems": analysis.problems,
            "notes": analysis.notes,
            "topics": list(analysis.bag_topics) or analysis.topics.wanted,
            "analysed_topics": analysis.topics.wanted,
            "message_counts": analysis.message_counts,
        },
        "config": config,
        "streams": analysis.streams,
        "monitor": {
            "reports": len(compared) + len(analysis.unmatched_reports),
            "compared": len(compared),
            "matching": sum(1 for m in compared if m.matches_monitor),
            "rel_tol": MATCH_REL_TOL,
            "abs_tol": MATCH_ABS_TOL,
            "mismatched": [
                {"move_id": m.values["move_id"], "joint": m.joint, "keys": list(m.mismatches)} for m in analysis.mismatched
            ],
            "unmatched_reports": analysis.unmatched_reports,
        },
        "moves": [move_entry(m) for m in analysis.moves],
        "by_law": by_law(analysis),
        "by_law_and_case": by_law_and_case(analysis),
    }
    return json_safe(data)


# -- text ---------------------------------------------------------------------------------------


def _num(value: Any, scale: float = 1.0, digits: int = 4) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    try:
        x = float(value)
    except (TypeError, ValueError):
        return str(value)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x * scale:.{digits}g}"


def _match(move: MoveAnalysis) -> str:
    if move.matches_monitor is None:
        return "-"
    return "yes" if move.matches_monitor else f"NO ({len(move.mismatches)})"


TABLE_COLUMNS = (
    ("move", lambda m: str(m.values["move_id"])),
    ("joint", lambda m: m.joint),
    ("law", lambda m: m.law),
    ("case", lambda m: m.case or "-"),
    ("dist_m", lambda m: _num(m.distance_m)),
    ("T_f_s", lambda m: _num(m.values["duration_s"])),
    ("cycle_s", lambda m: _num(m.values["cycle_time_s"])),
    ("resid_mm", lambda m: _num(m.values["residual_vibration_m"], 1e3, 3)),
    ("maxerr_mm", lambda m: _num(m.values["max_error_after_m"], 1e3, 3)),
    ("overshoot_mm", lambda m: _num(m.values["overshoot_m"], 1e3, 3)),
    ("f_id_Hz", lambda m: _num(m.values["identified_frequency_hz"], 1.0, 4)),
    ("zeta_id", lambda m: _num(m.values["identified_damping_ratio"], 1.0, 3)),
    ("lost_sp", lambda m: str(m.values["lost_setpoints"])),
    ("lost_meas", lambda m: str(m.values["lost_encoder"])),
    ("settled", lambda m: _num(m.values["settled"])),
    ("window_s", lambda m: _num(m.values.get("settle_window_needed_s", math.nan))),
    ("monitor", _match),
)
"""Columns of the move table: name (unit in the suffix) and how to format a move."""


SHARED_COLUMNS = ("joint", "case")
"""Columns that the printed table says once above it when every move has the same value."""
TEXT_COLUMNS = ("move", "joint", "law", "case")
"""Left-aligned columns (the others are numbers, right-aligned)."""


def _rows(analysis: Analysis) -> tuple[list[str], list[list[str]]]:
    header = [name for name, _ in TABLE_COLUMNS]
    return header, [[cell(m) for _, cell in TABLE_COLUMNS] for m in analysis.moves]


def format_table(analysis: Analysis) -> str:
    """A fixed-width table of every move's metrics (what ``flexaxis analyze`` prints).

    A joint or case column with one value for every move is said once, below the table, instead.
    """
    header, rows = _rows(analysis)
    if not rows:
        return "no moves found"
    shared = [i for i, name in enumerate(header) if name in SHARED_COLUMNS and len({r[i] for r in rows}) == 1]
    above = ", ".join(f"{header[i]} {rows[0][i]}" for i in shared)
    keep = [i for i in range(len(header)) if i not in shared]
    header, rows = [header[i] for i in keep], [[r[i] for i in keep] for r in rows]
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) if name in TEXT_COLUMNS else c.rjust(w) for name, c, w in zip(header, row, widths))
             for row in [header, *rows]]
    return "\n".join([lines[0], "-" * len(lines[0]), *lines[1:]] + ([f"every move: {above}"] if above else []))


def _markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c).replace("|", "\\|") for c in row) + " |" for row in rows]
    return lines


def _config_value(value: Any) -> str:
    """A configuration value for report.md: floats to 6 significant digits, the rest as JSON."""
    if isinstance(value, float):
        return _num(value, digits=6)
    return json.dumps(value)


def residual_mm(value: Any, floor_m: float) -> str:
    """A residual in mm (3 significant digits), or '< floor' below the measurement floor (every table's rule)."""
    if value is not None and math.isfinite(float(value)) and float(value) < floor_m:
        return f"< {floor_m * 1e3:.3g}"
    return _num(value, 1e3, 3)


def _percent(value: Any) -> str:
    return "-" if value is None or not math.isfinite(float(value)) else f"{float(value):.0f} %"


def _law_table(data: Mapping[str, Any], floor_m: float) -> list[str]:
    header = ["law", "moves", "settled", "cycle mean s", "cycle worst s", "cycle % of bang-bang",
              "residual mean mm", "residual worst mm", "residual % of bang-bang", "T_f / bound", "cycle / bound",
              "band residual ±20 %"]
    rows = []
    for row in data["by_law"]:
        res, cyc = row["residual_vibration_m"], row["cycle_time_s"]
        rows.append([
            row["law"], str(row["moves"]), str(row["settled"]), _num(cyc["mean"]), _num(cyc["max"]),
            _percent(row["cycle_time_percent_of_bangbang"]), residual_mm(res["mean"], floor_m),
            residual_mm(res["max"], floor_m), _percent(row["residual_percent_of_bangbang"]),
            _num(row["duration_over_bound"], 1.0, 4), _num(row["cycle_time_over_bound"], 1.0, 4),
            _num(row.get("band_residual"), 1.0, 3),
        ])
    return _markdown_table(header, rows)


def _moves_of_law(analysis: Analysis, law: str, floor_m: float) -> list[str]:
    """One law's moves: a case column (and a joint column if a joint is not named after its case)."""
    moves = [m for m in analysis.moves if m.law == law]
    reference = [m for m in analysis.moves if m.law == BANGBANG]
    with_case = any(m.case for m in analysis.moves)
    with_joint = any(m.joint != m.case for m in analysis.moves)
    header = ["move", *(["case"] if with_case else []), *(["joint"] if with_joint else []), "T_f s", "cycle s",
              "cycle % of bang-bang", "residual mm", "max error after mm", "overshoot mm", "f_id Hz", "zeta_id",
              "lost setpoints", "lost measured", "settled", "window needed s", "monitor"]
    rows = []
    for m in moves:
        v = m.values
        rows.append([
            str(v["move_id"]), *([m.case or "-"] if with_case else []), *([m.joint] if with_joint else []),
            _num(v["duration_s"]), _num(v["cycle_time_s"]),
            _percent(percent_of_bangbang([m], reference, "cycle_time_s")),
            residual_mm(v["residual_vibration_m"], floor_m), _num(v["max_error_after_m"], 1e3, 3),
            _num(v["overshoot_m"], 1e3, 3), _num(v["identified_frequency_hz"], 1.0, 4),
            _num(v["identified_damping_ratio"], 1.0, 3), str(v["lost_setpoints"]), str(v["lost_encoder"]),
            _num(v["settled"]), _num(v.get("settle_window_needed_s", math.nan)), _match(m),
        ])
    return _markdown_table(header, rows)


def report_markdown(analysis: Analysis, data: Mapping[str, Any], figures: Mapping[str, Any], out_dir: Path) -> str:
    """report.md: the bag, its problems, the configuration, per law, each law's moves, the monitor check, figures."""
    from flexaxis_sim.analysis.figures import measurement_floor_m

    floor_m = measurement_floor_m(analysis.settings["band_m"])
    lines = [f"# flexaxis analysis of `{analysis.path}`", ""]
    bag = data["bag"]
    lines += [
        f"- files: {', '.join(bag['files'])}",
        f"- read completely: {'yes' if analysis.complete else 'no'}",
        f"- moves: {len(analysis.moves)} (joint moves), measured signal: {analysis.settings['measure']}",
    ]
    if analysis.problems:
        lines += ["", "## Problems", "", *[f"- {p}" for p in analysis.problems]]
    if analysis.notes:
        lines += ["", "## Notes", "", *[f"- {n}" for n in analysis.notes]]
    lines += ["", "## Configuration", ""]
    lines += _markdown_table(["key", "value"], [[k, _config_value(v)] for k, v in data["config"].items()])
    lines += ["", "## By law", ""]
    if analysis.moves:
        lines += [
            "Each law over all its moves (every case): the mean and the worst. % of bang-bang: the law's "
            "cycle time (residual) summed over the cases it shares with the bang-bang move, over the "
            f"bang-bang's (the paper's reference); '-' without one. Residuals below the measurement floor "
            f"({floor_m * 1e3:.3g} mm, 1 % of the {analysis.settings['band_m'] * 1e3:g} mm band) read '< floor'. "
            "/ bound: the mean T_f (cycle time) over the zero-vibration bound, the T_f of law optimal for the "
            "same distance, limits and planner mode (the shortest move without residual vibration). Band "
            "residual: the worst residual over ±20 % of the planner's mode that the recorded setpoints leave, in "
            "units of a_max/ω² (one unshaped acceleration jump; a shaped step's V), at 241 frequencies.",
            "",
            *_law_table(data, floor_m),
        ]
    else:
        lines.append("No moves found.")
    lines += ["", "## Moves by law", "", "Times in s, errors in mm; T_f is the reference duration "
              "(summary.json's duration_s; its t_final_s is the first setpoint at or after it)."]
    for law in dict.fromkeys(m.law for m in analysis.moves):
        lines += ["", f"### {law}", "", *_moves_of_law(analysis, law, floor_m)]
    if not analysis.moves:
        lines += ["", "No moves found."]
    monitor = data["monitor"]
    lines += ["", "## Check against the monitor", ""]
    lines.append(
        f"Recomputed from the raw topics with the monitor's MoveTracker; {monitor['matching']} of "
        f"{monitor['compared']} reported joint moves agree on every report value "
        f"(relative tolerance {MATCH_REL_TOL:g}, absolute floor {MATCH_ABS_TOL:g})."
    )
    for m in analysis.mismatched:
        lines.append(f"- move {m.values['move_id']} ({m.joint}) differs in:")
        lines += [f"  - {k}: recomputed {_num(m.values.get(k), digits=6)}, reported {_num(m.monitor.get(k), digits=6)}"
                  for k in m.mismatches]
    if monitor["unmatched_reports"]:
        lines.append(f"- {len(monitor['unmatched_reports'])} monitor reports have no recomputed move")
    if figures:
        lines += ["", "## Figures", ""]
        for path in [figures.get("by_law"), *figures.get("moves", [])]:
            if path is not None:
                rel = Path(path).relative_to(out_dir)
                lines.append(f"![{rel.stem}]({quote(rel.as_posix(), safe='/+')})")
    lines += ["", f"summary.json: {NULL_RULE}.", ""]
    return "\n".join(lines)


def write_outputs(
    analysis: Analysis,
    out_dir: str | Path,
    *,
    config_overrides: Mapping[str, Any] | None = None,
    figures: bool = True,
    max_move_figures: int = 16,
) -> dict[str, Any]:
    """Write summary.json, report.md, table.txt and (if ``figures``) PNGs under ``out_dir``.

    ``config_overrides`` replace or add keys of summary.json's ``config`` (e.g. plant,
    distance_m). ``max_move_figures`` bounds the per-move figures (see
    :func:`flexaxis_sim.analysis.figures.pick_moves`). Returns the written paths:
    {'summary', 'report', 'table', 'by_law', 'moves': [...]}.
    """
    if not isinstance(max_move_figures, int) or max_move_figures < 0:
        raise ValueError(f"max_move_figures must be an integer >= 0, got {max_move_figures!r}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    data = summary(analysis, config_overrides)
    written: dict[str, Any] = {}
    if figures:
        from flexaxis_sim.analysis import figures as figs

        written.update(figs.write_figures(analysis, out / "figures", max_move_figures=max_move_figures))
    summary_path = out / "summary.json"
    summary_path.write_text(json.dumps(data, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    table_path = out / "table.txt"
    table_path.write_text(format_table(analysis) + "\n", encoding="utf-8")
    report_path = out / "report.md"
    report_path.write_text(report_markdown(analysis, data, written, out), encoding="utf-8")
    written.update(summary=summary_path, report=report_path, table=table_path)
    return written
