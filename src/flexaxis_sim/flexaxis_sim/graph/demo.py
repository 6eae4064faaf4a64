"""The paper's experiment through the ROS graph: every law, three stiffness cases.

A 900 mm X move on the two-mass axis with the paper's parameters, for each law,
with the axis's true stiffness as the planner assumes it and 30 % lower and higher
(the paper measured about 30 % over the stroke). Every law runs under the same
limits: the paper's v_max and a_max and, as in the paper and the study, no jerk limit
(``max_jerk_m_s3`` None); with a jerk limit every law holds it (bang-bang becomes
Ruckig's jerk-limited profile, shaped bases are planned so the shaped jerk peaks at it).
The three cases run side by side
as three identical, independent X axes of one machine (joints named after the
cases, each with its own true stiffness), driven by the same time-synchronised
goal: one graph run per law instead of three. Planner, axis and monitor run as
three processes in lockstep pacing; the monitor's bag is then analysed
(:mod:`flexaxis_sim.analysis.recompute`) into ``summary.json``, ``report.md`` and figures.

Three more parts run beside it (``PARTS``), each in its own graph, its own section of ``summary.json``
and ``report.md`` and its own figure: *learn* (:mod:`flexaxis_sim.graph.demo_learn`, the
mistuned axes retuned from the monitor's identification), *machine*
(:mod:`flexaxis_sim.graph.demo_machine`, an XYZ machine shaped per joint) and *paths*
(:mod:`flexaxis_sim.graph.demo_paths`, a pick-and-place path with via points and a teleop stream).
"""

from __future__ import annotations

import math
import shutil
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import wait
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from flexaxis_sim.graph.client import GraphClient
from flexaxis_sim.graph.demo_graph import lockstep_overrides, set_parameters
from flexaxis_sim.graph.demo_learn import learn_figure, learn_table, run_learn
from flexaxis_sim.graph.demo_machine import machine_figure, machine_table, run_machine
from flexaxis_sim.graph.demo_paths import paths_figure, paths_table, run_paths
from flexaxis_sim.graph.launcher import Graph, default_params_file
from flexaxis_sim.plant.nominal import AxisParameters

CASES: dict[str, float] = {"nominal": 1.0, "stiffness-30%": 0.7, "stiffness+30%": 1.3}
"""Case label -> true stiffness over the stiffness the planner assumes."""
LAW_TOLERANCES: dict[str, float] = {"optimal_robust": 0.02}
"""A law's ``tolerance`` in the demo where it departs from the parameter file's (0.05, SI's and EI's V).

The two laws' tolerances bound different things: SI's the V of a shaped acceleration step, which on the demo's
move is a band residual up to about 0.13 a_max/ω² with dips near the ×0.7 and ×1.3 stiffness cases;
``optimal_robust``'s the band residual of the whole move at every frequency of the same ±30 %. At 0.05
``optimal_robust`` leaves more than SI at ×0.7 and ×1.3; at 0.02 less in all three cases, still shorter
(``bench/bench_optimal.py``, demo cases)."""
PARTS: tuple[str, ...] = ("main", "learn", "machine", "paths")
"""main: every law at three stiffness cases; learn: retune from identification; machine: modes per joint; paths: a
timed path with via points and a command stream."""


@dataclass(frozen=True)
class DemoConfig:
    laws: Sequence[str]
    cases: Sequence[str] = tuple(CASES)
    distance_m: float = 0.9
    settle_s: float = 5.0  # bang-bang needs about 3.1 s after T_f to enter the band, plus the 0.2 s hold
    out_dir: Path = Path("runs")
    max_jerk_m_s3: float | None = None
    parts: Sequence[str] = PARTS

    def __post_init__(self) -> None:
        from flexaxis_planner.laws import LAW_NAMES

        unknown = [law for law in self.laws if law not in LAW_NAMES]
        if unknown or not self.laws:
            raise ValueError(f"laws must be a non-empty list drawn from {list(LAW_NAMES)}, got {list(self.laws)}")
        bad = [c for c in self.cases if c not in CASES]
        if bad or not self.cases:
            raise ValueError(f"cases must be drawn from {list(CASES)}, got {list(self.cases)}")
        axis = AxisParameters()
        if not (math.isfinite(self.distance_m) and 0 < self.distance_m <= axis.stroke_max_m - axis.stroke_min_m):
            raise ValueError(f"distance must be in (0, {axis.stroke_max_m - axis.stroke_min_m:g}] m (the stroke), got {self.distance_m}")
        if not (math.isfinite(self.settle_s) and self.settle_s > 0):
            raise ValueError(f"settle must be finite and > 0 s, got {self.settle_s}")
        if not self.parts or any(p not in PARTS for p in self.parts) or "main" not in self.parts:
            raise ValueError(f"parts must include main and be drawn from {list(PARTS)}, got {list(self.parts)}")
        if self.max_jerk_m_s3 is not None and not (math.isfinite(self.max_jerk_m_s3) and 0 < self.max_jerk_m_s3 <= 1e8):
            raise ValueError(f"max_jerk must be in (0, 1e8] m/s^3, got {self.max_jerk_m_s3}")


def run_graph_moves(config: DemoConfig, bag_dir: Path, log: Callable[[str], None]) -> list[dict[str, Any]]:
    """Run every law through the graph, all cases at once; returns the monitor's reports (one per case)."""
    axis = AxisParameters()
    cases = list(config.cases)
    overrides = [
        *lockstep_overrides(cases, bag_dir, config.settle_s),
        "-p", f"stiffness_scale:={[CASES[c] for c in cases]}",
        "-p", f"max_jerk:=[{0.0 if config.max_jerk_m_s3 is None else float(config.max_jerk_m_s3)}]",  # 0: no limit
    ]
    graph = Graph(params_file=default_params_file(), ros_args=overrides, log_dir=bag_dir.parent / "logs")
    reports: list[dict[str, Any]] = []
    with graph, GraphClient("flexaxis_demo", watch=graph.check_alive) as client:
        client.wait_for_nodes(timeout_s=60.0)
        position = axis.stroke_min_m
        shipped = shipped_tolerance()
        for i, law in enumerate(config.laws, start=1):
            set_parameters(client, "planner", {"law": law, "tolerance": LAW_TOLERANCES.get(law, shipped)})
            client.reset_axis()  # every move starts exactly at rest at the held setpoint (lockstep: bit for bit)
            target = axis.stroke_min_m + config.distance_m if position == axis.stroke_min_m else axis.stroke_min_m
            move = client.send_goal(cases, [target] * len(cases))
            by_joint = {r.hardware_id: r for r in client.wait_report(move, timeout_s=60.0 + move.duration_s + config.settle_s)}
            position = target
            for case in cases:
                reports.append({**by_joint[case].values, "joint": case})
            residuals = ", ".join(f"{c} {float(by_joint[c].values['residual_vibration_m']) * 1e3:.4f}" for c in cases)
            log(f"[{i}/{len(config.laws)}] {law:>11}: T_f {move.duration_s:.3f} s, residual (mm) {residuals}")
    return reports


def shipped_tolerance() -> float:
    """The planner's ``tolerance`` in the shipped parameter file."""
    import yaml

    return float(yaml.safe_load(default_params_file().read_text())["planner"]["ros__parameters"]["tolerance"])


def zero_vibration_bound_s(move: dict[str, Any]) -> float:
    """T_f of the ``optimal`` law (the shortest zero-vibration move) for a reported move's distance, limits and mode."""
    from flexaxis_sim.analysis.bound import zero_vibration_bound_s as bound_s

    jerk = move.get("max_jerk")
    return bound_s(float(move["distance_m"]), float(move["max_velocity"]), float(move["max_acceleration"]),
                   None if jerk is None else float(jerk), float(move["frequency_hz"]), float(move["damping_ratio"]))


def format_case_table(moves: Sequence[dict[str, Any]], cases: Sequence[str]) -> str:
    """One row per law, one column group per case: T_f, residual, cycle time, lost samples; T_f over the bound and
    the band residual of the setpoints (``analysis.bound.band_residual_of``)."""
    laws = list(dict.fromkeys(m["law"] for m in moves))
    by_key = {(m["law"], m["case"] or m.get("joint")): m for m in moves}  # a one-joint move has no case label
    try:
        bound: float | None = zero_vibration_bound_s(moves[0]) if moves else None
    except (KeyError, TypeError, ValueError):  # a move without its limits or mode: no ratio column
        bound = None
    cell = f"{'T_f s':>7} {'resid mm':>9} {'cycle s':>8} {'lost':>5}"
    width = len(cell)  # every group (case name, column names, values) is exactly this wide
    head1 = f"{'law':<15}" + "".join(f" | {case:^{width}}" for case in cases) + f" | {'bound':>9} | {'band':>8}"
    head2 = f"{'':<15}" + "".join(f" | {cell}" for _ in cases) + f" | {'T_f/bound':>9} | {'resid':>8}"
    lines = [head1, head2, "-" * len(head2)]
    for law in laws:
        row = f"{law:<15}"
        for case in cases:
            m = by_key.get((law, case))
            if m is None:
                row += f" | {'':{width}}"
                continue
            row += (f" | {_num(m['duration_s'], 3, 7)} {_num(m['residual_vibration_m'], 4, 9, 1e3)} "
                    f"{_num(m['cycle_time_s'], 3, 8)} {int(m.get('lost_setpoints') or 0):>5}")
        durations = [by_key[(law, c)]["duration_s"] for c in cases if (law, c) in by_key]
        ratio = None if bound is None or not durations else float(durations[0]) / bound
        band = [by_key[(law, c)].get("band_residual") for c in cases if (law, c) in by_key]
        band = [float(b) for b in band if b is not None and math.isfinite(float(b))]
        row += f" | {_num(ratio, 4, 9)} | {_num(max(band) if band else None, 3, 8)}"
        lines.append(row)
    needed = [(float(m["settle_window_needed_s"]), m["law"], m["case"]) for m in moves
              if m.get("settle_window_needed_s") is not None and math.isfinite(float(m["settle_window_needed_s"]))]
    if needed:
        longest = max(needed)
        lines.append(f"window needed after T_f (settling plus the hold): longest {longest[0]:.3f} s "
                     f"({longest[1]}, {longest[2] or '-'})")
    if bound is not None:
        lines.append(f"bound: the shortest move with zero residual at the planner's mode under the same limits "
                     f"(law optimal), T_f = {bound:.4f} s")
    lines.append("band resid: the worst residual over ±20 % of the planner's mode the recorded setpoints leave, "
                 "in a_max/omega^2")
    departures = [f"{law} at tolerance {tol:g}" for law, tol in LAW_TOLERANCES.items() if law in laws]
    if departures:
        lines.append(f"planned with the parameter file's tolerance, except {', '.join(departures)} (demo.LAW_TOLERANCES)")
    return "\n".join(lines)


def _num(value: Any, digits: int, width: int, scale: float = 1.0) -> str:
    if value is None or not math.isfinite(float(value)):
        return f"{'—':>{width}}"
    return f"{float(value) * scale:>{width}.{digits}f}"


MAX_WINDOW_RUNS = 3
WINDOW_GROWTH = 1.25
"""A window too short for some move is grown to 1.25 × what it needed (whole seconds), at most twice."""


def window_needed_s(reports: Sequence[dict[str, Any]], settle_s: float) -> float | None:
    """The longest window after T_f a not-settled move needs, when it is longer than ``settle_s``, else None.

    A move that never entered the band needs at least the record's end plus the hold, so it is
    counted too: its next run, with a longer window, says how long it really needs.
    """
    from flexaxis_msgs_py.moves import parse_report_values

    values = [parse_report_values(r) for r in reports]  # on the wire every value is text
    needed = [float(v.get("settle_window_needed_s", math.nan)) for v in values
              if v.get("settled") is not True and v.get("preempted") is not True]
    longest = max((x for x in needed if math.isfinite(x)), default=math.nan)
    return longest if math.isfinite(longest) and longest > settle_s - 1e-9 else None


def run_demo(config: DemoConfig, log: Callable[[str], None] = lambda s: print(s, file=sys.stderr)) -> Path:
    """Run the demo into ``config.out_dir/<timestamp>/``; returns the run directory."""
    from flexaxis_sim.analysis.recompute import analyze_bag
    from flexaxis_sim.analysis.report import write_outputs

    run_dir = config.out_dir / time.strftime("%Y%m%d-%H%M%S")
    run_dir.mkdir(parents=True, exist_ok=False)
    started = time.monotonic()
    lockstep_done = threading.Event()  # the paths part's realtime stream waits for every lockstep graph and the analysis
    parts = start_parts(config.parts, run_dir, log, lockstep_done)
    settle_s = config.settle_s
    try:
        for attempt in range(1, MAX_WINDOW_RUNS + 1):
            bag = run_dir / ("bag" if attempt == 1 else f"bag-window-{settle_s:g}s")
            reports = run_graph_moves(replace(config, settle_s=settle_s), bag, log)
            needed = window_needed_s(reports, settle_s)
            if needed is None or attempt == MAX_WINDOW_RUNS:
                break
            log(f"a move needs a {needed:.3f} s window after T_f, more than {settle_s:g} s: running again with "
                f"{math.ceil(needed * WINDOW_GROWTH):g} s")
            shutil.rmtree(bag)  # the short window's record would only mislead
            settle_s = float(math.ceil(needed * WINDOW_GROWTH))
        log(f"graph runs done in {time.monotonic() - started:.1f} s (window {settle_s:g} s after T_f); analysing the bag")
        analysis = analyze_bag(bag)
        axis = AxisParameters()
        written = write_outputs(
            analysis,
            run_dir,
            max_move_figures=len(analysis.moves),  # reference, position and error of every move
            config_overrides={
                "plant": "two_mass",
                "distance_m": config.distance_m,
                "cases": {case: {"stiffness_scale": CASES[case]} for case in config.cases},
                "kv": axis.kv,
                "kfv": axis.kfv,
                "max_jerk": config.max_jerk_m_s3,
                "settle_s": settle_s,
            },
        )
        wait([future for part, future in parts.items() if part != "paths"])  # the other lockstep graphs
    finally:
        lockstep_done.set()
    extra = {part: future.result() for part, future in parts.items()}  # a part's failure is raised here
    if extra:
        add_parts(run_dir, extra, written)
    return run_dir, written


def part_domains(parts: Sequence[str], base: int | None = None) -> dict[str, int]:
    """The ROS domain of each part besides main: the next ones after the demo's own (ROS_DOMAIN_ID, default 0),
    within the portable range 0..101, so that the parts' graphs run side by side without meeting."""
    import os

    if base is None:
        text = os.environ.get("ROS_DOMAIN_ID", "0") or "0"
        base = int(text) if text.isdigit() else 0
    others = [p for p in parts if p != "main"]
    return {part: (base + k) % 102 for k, part in enumerate(others, start=1)}


def start_parts(parts: Sequence[str], run_dir: Path, log: Callable[[str], None],
                lockstep_done: threading.Event | None = None) -> dict[str, Any]:
    """Start the parts besides main, each in a thread and a ROS domain of its own; returns their futures.

    A lockstep graph waits on its own answers more than it computes (its three processes keep about one
    core busy), so the parts run beside the main part instead of after it. The paths part's command stream
    runs in realtime pacing, where the lockstep graphs and the analysis beside it would starve its ticks: it
    waits for ``lockstep_done``, set once the main part's bag is analysed and the other parts have ended.
    """
    from concurrent.futures import ThreadPoolExecutor

    domains = part_domains(parts)
    if not domains:
        return {}
    pool = ThreadPoolExecutor(max_workers=len(domains), thread_name_prefix="demo-part")
    futures = {part: pool.submit(run_part, part, run_dir, log, domain, lockstep_done) for part, domain in domains.items()}
    pool.shutdown(wait=False)
    return futures


def run_part(part: str, run_dir: Path, log: Callable[[str], None], domain_id: int,
             lockstep_done: threading.Event | None = None) -> dict[str, Any]:
    """One more part of the demo in a graph of its own (``PARTS``) in ROS domain ``domain_id``; returns its summary."""
    started = time.monotonic()
    extra = {"realtime_after": lockstep_done} if part == "paths" else {}
    data = PART_RUNNERS[part][0](run_dir, log, domain_id=domain_id, **extra)
    data["wall_time_s"] = time.monotonic() - started
    data["ros_domain_id"] = domain_id
    log(f"{part} part done in {data['wall_time_s']:.1f} s (ROS domain {domain_id})")
    return data


PART_TITLES = {
    "learn": "Learning the mode: retune from the monitor's identification",
    "machine": "An XYZ machine: every joint shaped to its own mode",
    "paths": "Any trajectory: a timed path with via points, and a command stream",
}
PART_RUNNERS: dict[str, tuple[Callable[..., dict[str, Any]], Callable[[dict[str, Any]], list[str]],
                              Callable[[dict[str, Any], Path], Path]]] = {
    "learn": (run_learn, learn_table, learn_figure),
    "machine": (run_machine, machine_table, machine_figure),
    "paths": (run_paths, paths_table, paths_figure),
}
"""Each part besides main: how it runs (into a run directory, in a ROS domain), its table, its figure."""


def part_lines(part: str, data: dict[str, Any]) -> list[str]:
    """The part's table (markdown lines)."""
    return PART_RUNNERS[part][1](data)


def add_parts(run_dir: Path, parts: dict[str, dict[str, Any]], written: dict[str, Any]) -> None:
    """The parts' sections in summary.json and report.md, and their figures (figures/<part>.png)."""
    import json

    from flexaxis_msgs_py.json_rules import dumps

    summary_path = run_dir / "summary.json"
    data = json.loads(summary_path.read_text())
    data["parts"] = parts
    summary_path.write_text(dumps(data) + "\n", encoding="utf-8")
    sections = []
    for part, values in parts.items():
        figure = PART_RUNNERS[part][2](values, run_dir / "figures" / f"{part}.png")
        written[part] = figure
        sections += ["", f"## {PART_TITLES[part]}", "", *part_lines(part, values), "",
                     f"![{part}](figures/{figure.name})", ""]
    report = run_dir / "report.md"
    report.write_text(report.read_text(encoding="utf-8") + "\n".join(sections) + "\n", encoding="utf-8")
