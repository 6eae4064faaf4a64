"""The demo's *machine* part: an XYZ machine whose axes ring at different modes, one diagonal move.

Three two-mass axes with their own stiffness (their closed-loop modes about 9.8, 14 and
23 Hz) and their own limits make the same diagonal move twice, in lockstep: once with
every joint shaped to its own mode (``frequency_hz``/``damping_ratio`` one per joint),
once with every joint tuned to X's mode only. The joints finish together in both moves.
Each joint's residual vibration (monitor reports) is compared between the two.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from flexaxis_msgs_py.moves import parse_report_values
from flexaxis_sim.graph.client import GraphClient
from flexaxis_sim.graph.demo_graph import lockstep_overrides, part_graph, save_panel_figure, set_parameters


@dataclass(frozen=True)
class MachineJoint:
    """One axis of the machine: its true closed-loop mode and its limits (SI)."""

    name: str
    frequency_hz: float
    max_velocity: float
    max_acceleration: float
    distance_m: float


MACHINE: tuple[MachineJoint, ...] = (
    MachineJoint("x", 9.8, 2.0, 4.0, 0.9),
    MachineJoint("y", 14.0, 1.5, 3.0, 0.6),
    MachineJoint("z", 23.0, 1.0, 2.0, 0.3),
)
MACHINE_LAWS: tuple[str, ...] = ("zv", "zvd")
TUNINGS: tuple[str, ...] = ("per_joint", "x_only")
"""per_joint: each joint shaped to its own mode; x_only: every joint tuned to X's mode."""


def true_modes(joints: Sequence[MachineJoint]) -> tuple[list[float], list[tuple[float, float]]]:
    """Each joint's stiffness scale (over the nominal axis) and its closed-loop mode (frequency_hz, damping_ratio)."""
    from flexaxis_sim.plant.two_mass import TwoMassParameters, closed_loop_mode, stiffness_for_mode

    params = TwoMassParameters()
    scales = [stiffness_for_mode(j.frequency_hz, params) / params.stiffness_n_per_m for j in joints]
    return scales, [closed_loop_mode(params, s) for s in scales]


def machine_overrides(joints: Sequence[MachineJoint], scales: Sequence[float], bag: Path, settle_s: float) -> list[str]:
    """The machine's graph in lockstep: its joints, each axis's stiffness and limits, no jerk limit."""
    return [
        *lockstep_overrides([j.name for j in joints], bag, settle_s),
        "-p", f"stiffness_scale:={list(scales)}",
        "-p", f"max_velocity:={[j.max_velocity for j in joints]}",
        "-p", f"max_acceleration:={[j.max_acceleration for j in joints]}",
        "-p", "max_jerk:=[0.0]",
    ]


def run_machine(run_dir: Path, log: Callable[[str], None], laws: Sequence[str] = MACHINE_LAWS,
                settle_s: float = 2.0, domain_id: int | None = None) -> dict[str, Any]:
    """Run the machine part into ``run_dir/machine-bag``; returns the part's summary (JSON-ready)."""
    joints = list(MACHINE)
    names = [j.name for j in joints]
    scales, modes = true_modes(joints)
    per_joint = {"frequency_hz": [f for f, _ in modes], "damping_ratio": [z for _, z in modes]}
    x_only = {"frequency_hz": [modes[0][0]], "damping_ratio": [modes[0][1]]}
    bag = run_dir / "machine-bag"
    graph = part_graph(machine_overrides(joints, scales, bag, settle_s), run_dir, "machine", domain_id)
    moves: list[dict[str, Any]] = []
    start = [0.0] * len(joints)
    far = [j.distance_m for j in joints]
    with graph, GraphClient("flexaxis_demo_machine", watch=graph.check_alive, domain_id=domain_id) as client:
        client.wait_for_nodes(timeout_s=60.0)
        at_start = True
        for law in laws:
            for tuning in TUNINGS:
                set_parameters(client, "planner", {"law": law, **(per_joint if tuning == "per_joint" else x_only)})
                client.reset_axis()
                target = far if at_start else start
                move = client.send_goal(names, target)
                reports = client.wait_report(move, timeout_s=60.0 + move.duration_s + settle_s)
                at_start = not at_start
                by_joint = {r.hardware_id: parse_report_values(r.values) for r in reports}
                for name in names:
                    v = by_joint[name]
                    moves.append({"law": law, "tuning": tuning, "joint": name, "duration_s": move.duration_s,
                                  "residual_vibration_m": v.get("residual_vibration_m"),
                                  "cycle_time_s": v.get("cycle_time_s"), "t_final_s": v.get("t_final_s")})
                text = ", ".join(f"{n} {float(by_joint[n]['residual_vibration_m']) * 1e3:.4f}" for n in names)
                log(f"[machine] {law:>5} {tuning:>9}: T_f {move.duration_s:.3f} s, residual (mm) {text}")
    return {
        "joints": [{"name": j.name, "frequency_hz": f, "damping_ratio": z, "stiffness_scale": s,
                    "max_velocity": j.max_velocity, "max_acceleration": j.max_acceleration, "distance_m": j.distance_m}
                   for j, s, (f, z) in zip(joints, scales, modes)],
        "moves": moves,
        "bag": str(bag),
    }


def machine_table(part: dict[str, Any]) -> list[str]:
    """Markdown: per law and joint, the residual tuned per joint beside tuned to X only."""
    by_key = {(m["law"], m["tuning"], m["joint"]): m for m in part["moves"]}
    laws = list(dict.fromkeys(m["law"] for m in part["moves"]))
    names = [j["name"] for j in part["joints"]]
    modes = ", ".join(f"{j['name']} {j['frequency_hz']:.2f} Hz (zeta {j['damping_ratio']:.4f})" for j in part["joints"])
    lines = [f"True modes: {modes}. Residual vibration after T_f, mm; T_f the same for every joint of a move.", "",
             "| law | T_f per joint / X only (s) | " + " | ".join(f"{n}: per joint / X only (mm)" for n in names) + " |",
             "|---|---|" + "---|" * len(names)]
    for law in laws:
        cells = []
        for n in names:
            a, b = by_key.get((law, "per_joint", n)), by_key.get((law, "x_only", n))
            cells.append(f"{_mm(a)} / {_mm(b)}")
        t_a = by_key.get((law, "per_joint", names[0]), {}).get("duration_s")
        t_b = by_key.get((law, "x_only", names[0]), {}).get("duration_s")
        lines.append(f"| {law} | {_s(t_a)} / {_s(t_b)} | " + " | ".join(cells) + " |")
    return lines


def _mm(move: dict[str, Any] | None) -> str:
    value = None if move is None else move.get("residual_vibration_m")
    return "—" if value is None or value != value else f"{float(value) * 1e3:.4f}"


def _s(value: Any) -> str:
    return "—" if value is None else f"{float(value):.3f}"


def machine_figure(part: dict[str, Any], path: Path) -> Path:
    """Grouped bars (log scale): each joint's residual per law, tuned per joint and to X only."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    laws = list(dict.fromkeys(m["law"] for m in part["moves"]))
    names = [j["name"] for j in part["joints"]]
    by_key = {(m["law"], m["tuning"], m["joint"]): m for m in part["moves"]}
    fig, axes = plt.subplots(1, len(laws), figsize=(4.0 * len(laws), 3.6), sharey=True, squeeze=False)
    floor = 1e-6  # mm: below it the bar is drawn at the floor
    for ax, law in zip(axes[0], laws):
        x = np.arange(len(names))
        for k, (tuning, label) in enumerate((("per_joint", "each joint to its own mode"), ("x_only", "every joint to X's mode"))):
            values = []
            for n in names:
                m = by_key.get((law, tuning, n))
                r = None if m is None else m.get("residual_vibration_m")
                values.append(max(float(r) * 1e3, floor) if r is not None and r == r else np.nan)
            ax.bar(x + (k - 0.5) * 0.38, values, width=0.38, label=label)
        ax.set_yscale("log")
        ax.set_xticks(x, [f"{j['name']}\n{j['frequency_hz']:.1f} Hz" for j in part["joints"]])
        ax.set_title(f"{law}")
        ax.grid(True, axis="y", which="both", alpha=0.3)
    return save_panel_figure(fig, axes, "XYZ machine, diagonal move: shaping each joint to its own mode", path)
