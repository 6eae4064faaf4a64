"""The demo's *paths* part: motion that is not a point-to-point goal, shaped through the graph.

- **A pick-and-place path** on the XYZ machine of the *machine* part (modes about 9.8, 14 and 23 Hz): lift Z,
  traverse X and Y through two via points, lower Z, as one timed ``JointTrajectory`` (positions and velocities:
  JTC's cubic interpolation) that ends with an acceleration step. Lockstep pacing; out with one law, back
  with the next (``PATH_DEMO_LAWS``), every joint shaped to its own mode. Each move's report gives the residual
  per joint, the path deviation (per joint and in joint space), the distance by which the via points are passed
  and the time the filter adds. No law streams a timed path unshaped (a path is shaped by the law's filter alone),
  so the unshaped figure is the given path on the same plants offline (:func:`offline_residual_m`: the two-mass
  axis of each joint, the monitor's metric); the shaped path's offline twin is computed the same way beside it.
- **A teleop-like stream** on X (a joystick jog, 0.2 -> 0.5 m at 0.3 m/s and 2 m/s^2, 200 Hz positions on
  ``stream_topic`` from a process of its own, :mod:`flexaxis_sim.graph.teleop`, then the last one held): planner input ``stream_forward_command`` with ZVD, realtime pacing
  (lockstep does not apply to a stream). The segment's report gives the residual after the stream stops; the
  lag between commands and output (least-squares lines through the cruise) is set against the ZVD's mean delay
  plus the hold's one command period less a tick; the unshaped stream (the same commands every 5 ms, held and
  tracked, no filter) is measured offline on the same plant.

One figure: each joint's given path, shaped path and via points, the stream's commands and output, and below them
the ringing after the end, unshaped (offline) against shaped (measured through the graph).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from flexaxis_msgs_py.convert import PathGoal
from flexaxis_msgs_py.moves import MoveStart, move_start_from_report, parse_report_values
from flexaxis_sim.graph.client import GraphClient
from flexaxis_sim.graph.demo_graph import part_graph, set_parameters
from flexaxis_sim.graph.demo_machine import MACHINE, machine_overrides, true_modes

DT = 1e-3
BAND_M = 2e-4  # the monitor's band (the shipped parameter file's band_m)
KV = 14.0
PATH_DEMO_LAWS: tuple[str, ...] = ("zv", "zvd", "ei", "jerk")
PICK_PLACE = PathGoal(
    ("x", "y", "z"),
    np.array([0.0, 0.7, 1.4, 2.1, 2.8]),
    np.array([[0.0, 0.0, 0.0], [0.1, 0.05, 0.15], [0.45, 0.28, 0.15], [0.8, 0.5, 0.15], [0.9, 0.5, 0.0]]),
    np.array([[0.0, 0.0, 0.0], [0.3, 0.1, 0.0], [0.6, 0.35, 0.0], [0.3, 0.0, 0.0], [0.0, 0.0, 0.0]]),
)
"""Lift Z to 0.15 m while X and Y start, traverse through (0.45, 0.28) and (0.8, 0.5), lower Z: from rest at the
origin to rest at (0.9, 0.5, 0); every segment within the machine's limits (``path_refusal`` finds nothing)."""

STREAM_START_M, STREAM_END_M, STREAM_SPEED, STREAM_ACCELERATION = 0.2, 0.5, 0.3, 2.0
STREAM_PERIOD_S = 0.005
STREAM_HOLD_COMMANDS = 60
STREAM_TOPIC = "flexaxis/teleop"
STREAM_LAW = "zvd"
STREAM_SETTLE_S = 1.5  # the monitor's window after the stream's output rests
SHAPED, UNSHAPED = "C2", "C3"  # the figure's colours


def reversed_path(path: PathGoal) -> PathGoal:
    """The same path run backwards in time (the way back): times T - t, velocities negated."""
    end = float(path.times_s[-1])
    velocities = None if path.velocities is None else -path.velocities[::-1]
    return PathGoal(path.joint_names, end - path.times_s[::-1], path.positions[::-1].copy(), velocities)


def given_path(path: PathGoal):
    """The path as JTC interpolates it, from rest at its first point (``bases.timed_path``)."""
    from flexaxis_planner.bases.timed_path import timed_path

    start = np.zeros((3, len(path.joint_names)))
    start[0] = path.positions[0]
    return timed_path(path.times_s, path.positions, path.velocities, start=start)


def stream_commands() -> list[float]:
    """The jog as a joystick streams it: positions every 5 ms along an accelerate-cruise-brake profile, then the
    last position repeated for 0.3 s."""
    t_a = STREAM_SPEED / STREAM_ACCELERATION
    t_c = (STREAM_END_M - STREAM_START_M) / STREAM_SPEED - t_a

    def at(t: float) -> float:
        if t <= t_a:
            return STREAM_START_M + 0.5 * STREAM_ACCELERATION * t * t
        if t <= t_a + t_c:
            return STREAM_START_M + STREAM_SPEED * (t - t_a / 2)
        r = max(2 * t_a + t_c - t, 0.0)
        return STREAM_END_M - 0.5 * STREAM_ACCELERATION * r * r

    n = int(np.ceil((2 * t_a + t_c) / STREAM_PERIOD_S))
    return [at((k + 1) * STREAM_PERIOD_S) for k in range(n)] + [STREAM_END_M] * STREAM_HOLD_COMMANDS


def offline_residual_m(reference: np.ndarray, duration_s: float, target: float, mode: tuple[float, float],
                       stiffness_scale: float, settle_s: float) -> tuple[float, np.ndarray, np.ndarray]:
    """The monitor's residual of a reference (n, 3: p, v, a at the servo rate, from the move's first tick) on the
    two-mass axis of ``stiffness_scale``, measured on the load; also the time axis and the load's position."""
    from flexaxis_sim.measure.move_tracker import measure_move
    from flexaxis_sim.plant import TwoMassAxis

    count = int(round((duration_s + settle_s) / DT)) + 1
    padded = np.vstack([reference, np.tile([reference[-1, 0], 0.0, 0.0], (max(0, count - len(reference)), 1))])[:count]
    sampled = type("Reference", (), {"position": padded[:, 0], "velocity": padded[:, 1], "acceleration": padded[:, 2]})
    load = TwoMassAxis(stiffness_scale=stiffness_scale).simulate(sampled, DT, output="load")
    t = np.arange(count) * DT
    move = MoveStart(0, "offline", 0, duration_s, ("j",), np.array([target]), frequency_hz=mode[0], damping_ratio=mode[1])
    values = measure_move(t, padded[:, 0], load, move, 0, BAND_M, kv=KV)
    return float(values["residual_vibration_m"]), t, load


REALTIME_WAIT_S = 1800.0
"""At most this long the stream waits for the lockstep graphs beside it to end (``realtime_after``)."""


def run_paths(run_dir: Path, log: Callable[[str], None], laws: Sequence[str] = PATH_DEMO_LAWS, settle_s: float = 1.5,
              domain_id: int | None = None, realtime_after: threading.Event | None = None) -> dict[str, Any]:
    """Run the paths part (module docstring) into ``run_dir/paths-bag`` and ``run_dir/stream-bag``; its summary.

    ``realtime_after``: the stream (realtime pacing) starts once it is set, so that lockstep graphs running
    beside it do not starve its ticks."""
    path_part = run_pick_and_place(run_dir, log, laws, settle_s, domain_id)
    if realtime_after is not None and not realtime_after.is_set():
        log("[paths] the teleop stream runs in realtime pacing: it waits for the demo's lockstep graphs")
        realtime_after.wait(REALTIME_WAIT_S)
    stream_part = run_stream(run_dir, log, domain_id)
    return {**path_part, "stream": stream_part}


def run_pick_and_place(run_dir: Path, log: Callable[[str], None], laws: Sequence[str], settle_s: float,
                       domain_id: int | None) -> dict[str, Any]:
    """The pick-and-place path out and back, one law a move, through a lockstep graph of the XYZ machine."""
    joints = list(MACHINE)
    names = [j.name for j in joints]
    scales, modes = true_modes(joints)
    bag = run_dir / "paths-bag"
    overrides = machine_overrides(joints, scales, bag, settle_s)
    per_joint = {"frequency_hz": [f for f, _ in modes], "damping_ratio": [z for _, z in modes]}
    ways = (PICK_PLACE, reversed_path(PICK_PLACE))
    moves: list[dict[str, Any]] = []
    graph = part_graph(overrides, run_dir, "paths", domain_id)
    with graph, GraphClient("flexaxis_demo_paths", watch=graph.check_alive, domain_id=domain_id) as client:
        client.wait_for_nodes(timeout_s=60.0)
        for k, law in enumerate(laws):
            set_parameters(client, "planner", {"law": law, **per_joint})
            client.reset_axis()
            path = ways[k % 2]
            move = client.send_path(path)
            reports = client.wait_report(move, timeout_s=60.0 + move.duration_s + settle_s)
            by_joint = {r.hardware_id: parse_report_values(r.values) for r in reports}
            deviation = [float(x) for x in str(move.extra["path_deviation_m"]).split(",")]
            for j, name in enumerate(names):
                v = by_joint[name]
                moves.append({"law": law, "way": "out" if k % 2 == 0 else "back", "joint": name,
                              "move_id": move.move_id, "duration_s": move.duration_s,
                              "residual_vibration_m": v.get("residual_vibration_m"),
                              "cycle_time_s": v.get("cycle_time_s"), "path_deviation_m": deviation[j],
                              "path_deviation_joint_space_m": float(move.extra["path_deviation_joint_space_m"]),
                              "path_points_passed_m": float(move.extra["path_points_passed_m"]),
                              "path_added_s": float(move.extra["path_added_s"]),
                              "lost_setpoints": v.get("lost_setpoints")})
            text = ", ".join(f"{n} {float(by_joint[n]['residual_vibration_m']) * 1e3:.4f}" for n in names)
            log(f"[paths] {law:>5}: path {path.times_s[-1]:.2f} s + {float(move.extra['path_added_s']):.3f} s, "
                f"deviation {float(move.extra['path_deviation_joint_space_m']) * 1e3:.2f} mm, residual (mm) {text}")
    unshaped = []
    for way, path in zip(("out", "back"), ways):
        samples = given_path(path).at(np.arange(int(round(path.times_s[-1] / DT)) + 1) * DT)
        for j, name in enumerate(names):
            residual, _, _ = offline_residual_m(samples[:, :, j], float(path.times_s[-1]), float(path.positions[-1, j]),
                                                modes[j], scales[j], settle_s)
            unshaped.append({"way": way, "joint": name, "residual_vibration_m": residual})
    return {
        "joints": [{"name": j.name, "frequency_hz": f, "damping_ratio": z, "stiffness_scale": s,
                    "max_velocity": j.max_velocity, "max_acceleration": j.max_acceleration}
                   for j, s, (f, z) in zip(joints, scales, modes)],
        "path": {"times_s": PICK_PLACE.times_s.tolist(), "positions": PICK_PLACE.positions.tolist(),
                 "velocities": PICK_PLACE.velocities.tolist()},
        "moves": moves,
        "unshaped_offline": unshaped,
        "settle_s": settle_s,
        "bag": str(bag),
    }


def run_stream(run_dir: Path, log: Callable[[str], None], domain_id: int | None,
               settle_s: float = STREAM_SETTLE_S) -> dict[str, Any]:
    """The teleop-like stream on X through a realtime graph (module docstring); its summary."""
    from flexaxis_planner.bases.timed_path import mean_delay_s

    bag = run_dir / "stream-bag"
    overrides = ["-p", "joints:=['x']", "-p", f"output_dir:={bag.parent}", "-p", f"bag_name:={bag.name}",
                 "-p", f"settle_s:={settle_s}", "-p", f"initial_position:=[{STREAM_START_M}]"]
    planner = ["-p", f"law:={STREAM_LAW}", "-p", "input:=stream_forward_command", "-p", f"stream_topic:={STREAM_TOPIC}",
               "-p", "stream_timeout_s:=0.2"]
    values = stream_commands()
    work = run_dir / "stream-teleop"
    work.mkdir(parents=True, exist_ok=True)
    (work / "commands.json").write_text(json.dumps(values), encoding="utf-8")
    sent_path = work / "sent.json"
    graph = part_graph(overrides, run_dir, "stream", domain_id, {"planner": planner})
    with graph, GraphClient("flexaxis_demo_teleop", watch=graph.check_alive, domain_id=domain_id) as client:
        client.wait_for_nodes(timeout_s=60.0)
        env = dict(os.environ) if domain_id is None else {**os.environ, "ROS_DOMAIN_ID": str(domain_id)}
        with (work / "teleop.log").open("w") as teleop_log:
            teleop = subprocess.Popen([sys.executable, "-m", "flexaxis_sim.graph.teleop", STREAM_TOPIC,
                                       str(work / "commands.json"), str(sent_path), repr(STREAM_PERIOD_S),
                                       repr(STREAM_START_M)],
                                      env=env, stdout=teleop_log, stderr=subprocess.STDOUT)
        try:
            def segment() -> MoveStart | None:
                if teleop.poll() is None:
                    return None
                if teleop.returncode != 0 or not sent_path.exists():
                    raise RuntimeError(f"the teleop ended with status {teleop.returncode}: "
                                       f"{(work / 'teleop.log').read_text()[-1000:]}")
                found = [m for m in map(move_start_from_report, client.statuses) if m is not None]
                return found[-1] if found else None

            move = client.spin_until(segment, 60.0, extend=client.late_s)
        finally:
            if teleop.poll() is None:
                teleop.terminate()
                teleop.wait(timeout=10.0)
        if move is None:
            raise RuntimeError("the teleop stream was not announced as a move")
        sent = json.loads(sent_path.read_text(encoding="utf-8"))
        (report,) = client.wait_report(move, timeout_s=30.0 + move.duration_s + settle_s)
        heartbeats = [r.values for r in client.statuses if r.values.get("event") == "heartbeat"]
        superseded = int(heartbeats[-1].get("stream_superseded", 0)) if heartbeats else -1
        segments = sum(1 for r in client.statuses if move_start_from_report(r) is not None)
    reported = parse_report_values(report.values)
    lag = stream_lag_s(bag, move, values, sent)
    shaper_delay = mean_delay_s(filter_of(STREAM_LAW))
    unshaped = stream_offline(values, None, settle_s)[0]
    shaped_offline = stream_offline(values, STREAM_LAW, settle_s)[0]
    log(f"[paths] stream ({STREAM_LAW}): residual {float(reported['residual_vibration_m']) * 1e3:.5f} mm through the "
        f"graph, {unshaped * 1e3:.5f} mm unshaped offline; lag {lag * 1e3:.2f} ms against "
        f"{(shaper_delay + STREAM_PERIOD_S - DT) * 1e3:.2f} ms (mean delay + hold), {superseded} superseded")
    return {"law": STREAM_LAW, "commands": len(values), "period_s": STREAM_PERIOD_S, "segments": segments,
            "move_id": move.move_id, "duration_s": move.duration_s,
            "residual_vibration_m": reported.get("residual_vibration_m"),
            "lost_setpoints": reported.get("lost_setpoints"),
            "worst_lateness_s": reported.get("worst_lateness_s"),  # the planner's ticks during the segment
            "unshaped_offline_residual_m": unshaped, "shaped_offline_residual_m": shaped_offline,
            "lag_s": lag, "filter_mean_delay_s": shaper_delay, "hold_s": STREAM_PERIOD_S - DT,
            "filter_duration_s": filter_of(STREAM_LAW).duration_s, "superseded": superseded,
            "first_command_to_segment_s": move.start_ns * 1e-9 - sent[0],
            "bag": str(bag), "sent_s": [t - sent[0] for t in sent]}


def filter_of(law: str):
    """The stream's shaper, tuned to X's mode (the shipped file's 9.8 Hz, 0.0132)."""
    from flexaxis_planner.filters.shapers import make_shaper

    return make_shaper(law, 9.8, 0.0132)


def stream_offline(values: Sequence[float], law: str | None, settle_s: float) -> tuple[float, np.ndarray, np.ndarray, float]:
    """The stream offline: the commands every ``STREAM_PERIOD_S`` into the planner's ``CommandStream`` (hold,
    tracker, the law's FIR or none) on the nominal two-mass axis; its residual, time axis and load position (from
    the first tick off rest) and when the output rests (s)."""
    from flexaxis_planner.command_stream import CommandStream
    from flexaxis_planner.envelope import Envelope
    from flexaxis_planner.filters.stream import filter_taps

    taps = np.array([1.0]) if law is None else filter_taps(filter_of(law), DT)
    stream = CommandStream(Envelope.of(["x"], [0.0], [1.0], [2.0], [4.0]), DT, [taps], [STREAM_START_M])
    every = round(STREAM_PERIOD_S / DT)
    ticks = len(values) * every + len(taps) + int(round(settle_s / DT)) + 10
    out = []
    for k in range(ticks):
        if k % every == 0 and k // every < len(values):
            stream.command([values[k // every]])
        out.append(stream.step()[:, 0])
    p = np.array(out)
    moving = np.nonzero(np.any(p[:, 1:] != 0.0, axis=1) | (p[:, 0] != p[-1, 0]))[0]
    first, last = int(moving[0]), int(moving[-1]) + 1
    residual, t, load = offline_residual_m(p[first:], (last - first) * DT, STREAM_END_M, (9.8, 0.0132), 1.0, settle_s)
    return residual, t, load, (last - first) * DT


def stream_lag_s(bag: Path, move: MoveStart, values: Sequence[float], sent: Sequence[float]) -> float:
    """How much later the recorded output's cruise line reaches a level than the commands' line: the setpoints'
    stamps against the commands' publish times, both on the system clock (no anchor: a late tick that took the first
    command shifts nothing)."""
    from flexaxis_planner.bases.timed_path import mean_delay_s
    from flexaxis_sim.analysis.recompute import analyze_bag

    analysis = analyze_bag(bag)
    (moved,) = [m for m in analysis.moves if m.move.move_id == move.move_id and m.joint == "x"]
    if moved.samples is None:
        raise RuntimeError(f"the stream's bag {bag} holds no samples of its segment")
    low = STREAM_START_M + STREAM_SPEED**2 / (2 * STREAM_ACCELERATION) + 0.01
    high = STREAM_END_M - STREAM_SPEED**2 / (2 * STREAM_ACCELERATION) - 0.01
    origin = float(sent[0])  # the times below from the first command's publication, s
    t_in = np.asarray(sent) - origin
    y_in = np.asarray(values, dtype=float)
    cruise_in = (y_in > low) & (y_in < high)
    window = mean_delay_s(filter_of(STREAM_LAW)) + filter_of(STREAM_LAW).duration_s + 0.02
    t_out, y_out = moved.samples.t + (move.start_ns * 1e-9 - origin), moved.samples.reference
    cruise_out = (y_out > low) & (y_out < high) & (t_out >= t_in[cruise_in][0] + window)
    level = 0.5 * (low + high)
    s_in, c_in = np.polyfit(t_in[cruise_in], y_in[cruise_in], 1)
    s_out, c_out = np.polyfit(t_out[cruise_out], y_out[cruise_out], 1)
    return float((level - c_out) / s_out - (level - c_in) / s_in)


def paths_table(part: dict[str, Any]) -> list[str]:
    """Markdown: per law, the time added, the path deviation and the residual per joint; the stream's line."""
    names = [j["name"] for j in part["joints"]]
    unshaped = {(u["way"], u["joint"]): u["residual_vibration_m"] for u in part["unshaped_offline"]}
    modes = ", ".join(f"{j['name']} {j['frequency_hz']:.2f} Hz" for j in part["joints"])
    lines = [f"Pick-and-place path with via points ({len(part['path']['times_s'])} points, "
             f"{part['path']['times_s'][-1]:.1f} s, cubic), every joint shaped to its own mode ({modes}). "
             "Residual vibration after the shaped path's end, mm; unshaped: the given path on the same plants "
             "offline (no law streams a path unshaped).", "",
             "| law | way | added (s) | deviation, joint space (mm) | via points passed within (mm) | "
             + " | ".join(f"{n}: deviation / residual (mm)" for n in names) + " |",
             "|---|---|---|---|---|" + "---|" * len(names)]
    by_law: dict[str, list[dict[str, Any]]] = {}
    for m in part["moves"]:
        by_law.setdefault(m["law"], []).append(m)
    for law, rows in by_law.items():
        first = rows[0]
        cells = [f"{m['path_deviation_m'] * 1e3:.2f} / {_mm(m['residual_vibration_m'])}" for m in rows]
        lines.append(f"| {law} | {first['way']} | {first['path_added_s']:.3f} | "
                     f"{first['path_deviation_joint_space_m'] * 1e3:.2f} | {first['path_points_passed_m'] * 1e3:.2f} | "
                     + " | ".join(cells) + " |")
    for way in ("out", "back"):
        lines.append(f"| unshaped (offline) | {way} | 0 | 0 | 0 | "
                     + " | ".join(f"0 / {_mm(unshaped.get((way, n)))}" for n in names) + " |")
    s = part["stream"]
    lines += ["", f"Teleop-like stream on X ({s['commands']} commands every {s['period_s'] * 1e3:.0f} ms, realtime): "
              f"{s['law']} leaves {_mm(s['residual_vibration_m'])} mm after the stream stops (offline twin "
              f"{_mm(s['shaped_offline_residual_m'])} mm), unshaped {_mm(s['unshaped_offline_residual_m'])} mm offline; "
              f"output lag {s['lag_s'] * 1e3:.2f} ms against the filter's mean delay {s['filter_mean_delay_s'] * 1e3:.2f} ms "
              f"+ the hold's {s['hold_s'] * 1e3:.0f} ms (filter duration {s['filter_duration_s'] * 1e3:.1f} ms); "
              f"{s['superseded']} command(s) superseded by late ticks."]
    return lines


def _mm(value: Any) -> str:
    return "—" if value is None or value != value else f"{float(value) * 1e3:.4f}"


def paths_figure(part: dict[str, Any], path: Path, law: str = "zvd") -> Path:
    """Top: each joint's given path, shaped path (recorded setpoints) and via points, and the stream's commands and
    output; bottom: the ringing after the end (load position - target), unshaped offline and shaped measured."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from flexaxis_sim.analysis.recompute import analyze_bag

    names = [j["name"] for j in part["joints"]]
    (move_id,) = {m["move_id"] for m in part["moves"] if m["law"] == law}
    way = next(m["way"] for m in part["moves"] if m["law"] == law)
    goal = PICK_PLACE if way == "out" else reversed_path(PICK_PLACE)
    given = given_path(goal)
    analysis = analyze_bag(Path(part["bag"]))
    shaped = {m.joint: m for m in analysis.moves if m.move.move_id == move_id}
    fig, axes = plt.subplots(2, len(names) + 1, figsize=(4.0 * (len(names) + 1), 6.0), squeeze=False)
    end_s = float(goal.times_s[-1])
    t_given = np.arange(int(round(end_s / DT)) + 1) * DT
    samples = given.at(t_given)
    for j, name in enumerate(names):
        top, bottom = axes[0][j], axes[1][j]
        m = shaped[name]
        assert m.samples is not None
        top.plot(t_given, samples[:, 0, j], "k--", lw=1.0, label="given (path, commands)")
        top.plot(m.samples.t, m.samples.reference, lw=1.2, color=SHAPED, label=f"shaped ({law}), through the graph")
        top.plot(goal.times_s[1:-1], goal.positions[1:-1, j], "o", ms=5, mfc="none", color="k", label="via points")
        top.set_title(f"{name} ({part['joints'][j]['frequency_hz']:.1f} Hz)")
        top.set_xlabel("t (s)")
        target = float(goal.positions[-1, j])
        _, t_off, load = offline_residual_m(samples[:, :, j], end_s, target,
                                            (part["joints"][j]["frequency_hz"], part["joints"][j]["damping_ratio"]),
                                            part["joints"][j]["stiffness_scale"], part["settle_s"])
        after = t_off >= end_s
        bottom.plot(t_off[after] - end_s, (load[after] - target) * 1e3, lw=0.8, color=UNSHAPED,
                    label="unshaped, load (offline, same plant)")
        tail = m.samples.t >= m.move.duration_s
        bottom.plot(m.samples.t[tail] - m.move.duration_s, (m.samples.position[tail] - target) * 1e3, lw=1.2,
                    color=SHAPED, label="shaped, load (measured through the graph)")
        bottom.set_xlabel("t after the end (s)")
        bottom.grid(True, alpha=0.3)
    axes[0][0].set_ylabel("position (m)")
    axes[1][0].set_ylabel("load - target (mm)")
    _stream_panels(part["stream"], axes[0][-1], axes[1][-1])
    handles, labels = [], []
    for ax in (axes[0][0], axes[1][0], axes[0][-1]):
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.suptitle("Timed path with via points on the XYZ machine, and a teleop stream on X: given and shaped", fontsize=10)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _stream_panels(stream: dict[str, Any], top: Any, bottom: Any) -> None:
    """The stream's commands and shaped output (recorded), and its ringing after the output rests."""
    from flexaxis_sim.analysis.recompute import analyze_bag

    analysis = analyze_bag(Path(stream["bag"]))
    (m,) = [a for a in analysis.moves if a.move.move_id == stream["move_id"] and a.joint == "x"]
    assert m.samples is not None
    values = stream_commands()
    top.plot(stream["sent_s"], values[:len(stream["sent_s"])], "k--", lw=1.0)
    top.plot(m.samples.t + stream["first_command_to_segment_s"], m.samples.reference, lw=1.2, color=SHAPED)
    top.set_title(f"x: teleop stream ({stream['law']})")
    top.set_xlabel("t (s)")
    _, t_off, load, rests_s = stream_offline(values, None, STREAM_SETTLE_S)
    after = t_off >= rests_s
    bottom.plot(t_off[after] - rests_s, (load[after] - STREAM_END_M) * 1e3, lw=0.8, color=UNSHAPED)
    tail = m.samples.t >= m.move.duration_s
    bottom.plot(m.samples.t[tail] - m.move.duration_s, (m.samples.position[tail] - STREAM_END_M) * 1e3, lw=1.2,
                color=SHAPED)
    bottom.set_xlabel("t after the output rests (s)")
    bottom.grid(True, alpha=0.3)
