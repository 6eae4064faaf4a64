"""The demo's *learn* part: a mistuned planner learns the axis's mode from the monitor's identification.

Two X axes of one machine, in lockstep: stiffness 30 % below and above what the planner
assumes. For each of the laws jerk, ZV and ZVD the planner starts tuned to the nominal mode
and makes six moves back and forth with ``retune: apply``: after each move the monitor's report
(the identified mode) reaches the planner, which retunes each joint before the next move.
Then ``retune: off`` from the nominal mode again, out and back (:data:`OFF_MOVES`: in lockstep the
same move rings the same every time, out or back to 0.1 %, so two moves show the untuned residual of all six). (Apart, not as more
joints of the same moves: the joints of a move finish together, so a retuned joint would
stretch an untuned one's move.) The residual per move shows the convergence beside it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from flexaxis_msgs_py.moves import parse_report_values
from flexaxis_sim.analysis.figures import measurement_floor_m
from flexaxis_sim.analysis.report import residual_mm
from flexaxis_sim.graph.client import GraphClient
from flexaxis_sim.graph.demo_graph import lockstep_overrides, part_graph, save_panel_figure, set_parameters
from flexaxis_sim.nodes.monitor_params import monitor_defaults
from flexaxis_sim.plant.nominal import AxisParameters

LEARN_LAWS: tuple[str, ...] = ("jerk", "zv", "zvd")
LEARN_JOINTS: dict[str, float] = {"minus30": 0.7, "plus30": 1.3}
"""Joint -> true stiffness over the planner's assumption."""
RETUNES: tuple[str, ...] = ("apply", "off")
MOVES = 6
OFF_MOVES = 2
"""Moves of the retune-off pass: out and back (lockstep is deterministic: the same move again rings the same)."""
RETUNE_EVENT = "retune"
MONITOR_BAND_M: float = monitor_defaults()["band_m"]
"""The learn graph's monitor band (its default), whose measurement floor the table uses."""


def _wait_retune(client: GraphClient, move_id: int, joints: Sequence[str], timeout_s: float) -> dict[str, dict[str, str]]:
    """The planner's retune statuses of ``move_id`` for ``joints`` (it answers every report it is given)."""

    def found() -> dict[str, dict[str, str]] | None:
        got = {r.values.get("joint", ""): dict(r.values) for r in client.statuses
               if r.values.get("event") == RETUNE_EVENT and r.values.get("reported_move_id") == str(move_id)}
        return got if all(j in got for j in joints) else None

    result = client.spin_until(found, timeout_s)
    if result is None:
        raise TimeoutError(f"the planner did not answer move {move_id}'s reports with a retune status within {timeout_s:.1f} s")
    return result


def run_learn(run_dir: Path, log: Callable[[str], None], laws: Sequence[str] = LEARN_LAWS,
              settle_s: float = 1.5, moves: int = MOVES, domain_id: int | None = None) -> dict[str, Any]:
    """Run the learn part into ``run_dir/learn-bag``; returns the part's summary (JSON-ready)."""
    axis = AxisParameters()
    names = list(LEARN_JOINTS)
    nominal = {"frequency_hz": [axis.frequency_hz], "damping_ratio": [axis.damping_ratio],
               **{f"modes.{n}.frequency_hz": [axis.frequency_hz] for n in names},
               **{f"modes.{n}.damping_ratio": [axis.damping_ratio] for n in names}}
    bag = run_dir / "learn-bag"
    overrides = [*lockstep_overrides(names, bag, settle_s),
                 "-p", f"stiffness_scale:={[LEARN_JOINTS[n] for n in names]}", "-p", "max_jerk:=[0.0]"]
    graph = part_graph(overrides, run_dir, "learn", domain_id)
    rows: list[dict[str, Any]] = []
    low, high = axis.stroke_min_m, axis.stroke_min_m + 0.9
    with graph, GraphClient("flexaxis_demo_learn", watch=graph.check_alive, domain_id=domain_id) as client:
        client.wait_for_nodes(timeout_s=60.0)
        position = low
        for law in laws:
            for retune in RETUNES:
                # every pass starts from the nominal mode
                set_parameters(client, "planner", {"law": law, "retune": retune, **nominal})
                for k in range(1, (moves if retune != "off" else min(moves, OFF_MOVES)) + 1):
                    client.reset_axis()
                    target = high if position == low else low
                    move = client.send_goal(names, [target] * len(names))
                    reports = client.wait_report(move, timeout_s=60.0 + move.duration_s + settle_s)
                    decisions = _wait_retune(client, move.move_id, names, timeout_s=10.0) if retune != "off" else {}
                    position = target
                    by_joint = {r.hardware_id: parse_report_values(r.values) for r in reports}
                    for n in names:
                        v = by_joint[n]
                        d = decisions.get(n, {})
                        rows.append({"law": law, "retune": retune, "move": k, "joint": n,
                                     "stiffness_scale": LEARN_JOINTS[n], "duration_s": move.duration_s,
                                     "residual_vibration_m": v.get("residual_vibration_m"),
                                     "tuned_frequency_hz": v.get("tuned_frequency_hz"),
                                     "identified_frequency_hz": v.get("identified_frequency_hz"),
                                     "decision": d.get("decision", "off"), "reason": d.get("reason", "")})
                    text = ", ".join(f"{n} {float(by_joint[n]['residual_vibration_m']) * 1e3:.4f}" for n in names)
                    log(f"[learn] {law:>4} retune {retune:>5} move {k}: residual (mm) {text}")
    return {"joints": {n: {"stiffness_scale": scale} for n, scale in LEARN_JOINTS.items()},
            "moves": rows, "convergence": convergence(rows), "bag": str(bag)}


def _series(rows: Sequence[dict[str, Any]], law: str, joint: str, retune: str) -> dict[int, float]:
    return {r["move"]: _float(r["residual_vibration_m"]) for r in rows
            if r["law"] == law and r["joint"] == joint and r["retune"] == retune}


def _groups(rows: Sequence[dict[str, Any]]) -> list[tuple[str, str, str]]:
    return list(dict.fromkeys((r["law"], r["joint"], r["retune"]) for r in rows))


def convergence(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per law, joint and retune: move 3's residual and the worst of moves 3.. over move 1's."""
    out = []
    for law, joint, retune in _groups(rows):
        series = _series(rows, law, joint, retune)
        first = series.get(1, math.nan)
        later = [v for k, v in series.items() if k >= 3]
        out.append({"law": law, "joint": joint, "retune": retune, "first_m": first,
                    "third_over_first": series.get(3, math.nan) / first if first > 0 else None,
                    "worst_later_over_first": max(later) / first if later and first > 0 else None})
    return out


def _float(value: Any) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _ratio(value: float | None) -> str:
    return "—" if value is None or value != value else f"{value:.3f}"


def learn_table(part: dict[str, Any], band_m: float = MONITOR_BAND_M) -> list[str]:
    """Markdown: residual per move (mm) for each law, joint and retune; move 3 and the worst later move over move 1.

    A residual below the measurement floor of the monitor's band reads '< floor', as in every analysis table.
    """
    rows = part["moves"]
    moves = sorted({r["move"] for r in rows})
    floor_m = measurement_floor_m(band_m)
    lines = ["Residual vibration after T_f per move, mm; each pass starts tuned to the nominal 9.8 Hz, zeta 0.0132; "
             f"below the measurement floor ({floor_m * 1e3:.3g} mm) '< floor'.", "",
             "| law | axis | retune | " + " | ".join(f"move {k}" for k in moves) + " | move 3 / move 1 | worst of 3.. / move 1 |",
             "|---|---|---|" + "---|" * (len(moves) + 2)]
    conv = {(c["law"], c["joint"], c["retune"]): c for c in part["convergence"]}
    for law, joint, retune in _groups(rows):
        series = _series(rows, law, joint, retune)
        cells = [residual_mm(series[k], floor_m) if k in series else "—" for k in moves]
        c = conv[(law, joint, retune)]
        lines.append(f"| {law} | {_axis_label(joint)} | {retune} | " + " | ".join(cells)
                     + f" | {_ratio(c['third_over_first'])} | {_ratio(c['worst_later_over_first'])} |")
    return lines


def _axis_label(joint: str) -> str:
    return f"stiffness {'-' if joint.startswith('minus') else '+'}30 %"


def learn_figure(part: dict[str, Any], path: Path) -> Path:
    """Residual per move (log scale), one panel per law: retune apply (solid) beside off (dashed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = part["moves"]
    laws = list(dict.fromkeys(r["law"] for r in rows))
    fig, axes = plt.subplots(1, len(laws), figsize=(4.0 * len(laws), 3.6), sharey=True, squeeze=False)
    colours = {"minus30": "tab:blue", "plus30": "tab:red"}
    for ax, law in zip(axes[0], laws):
        for group_law, joint, retune in _groups(rows):
            if group_law != law:
                continue
            series = sorted(_series(rows, law, joint, retune).items())
            moves = [k for k, _ in series]
            values = [max(v * 1e3, 1e-6) for _, v in series]
            colour = colours.get(joint, "k")
            if retune == "off":  # measured out and back; the same move rings the same every time (lockstep)
                ax.plot(moves, values, "x", color=colour, markersize=6)
                ax.axhline(max(values), ls="--", lw=1.0, color=colour,
                           label=f"{_axis_label(joint)}, retune off (moves {moves[0]}-{moves[-1]} measured)")
            else:
                ax.plot(moves, values, "-o", color=colour, label=f"{_axis_label(joint)}, retune {retune}", markersize=4)
        ax.set_yscale("log")
        ax.set_xlabel("move")
        ax.set_title(law)
        ax.grid(True, which="both", alpha=0.3)
    return save_panel_figure(fig, axes, "Learning the mode from the monitor's identification (900 mm moves back and forth)", path)
