"""What joint_trajectory_controller's interpolation does to each law: residual vibration through JTC
at several trajectory rates, against the same law streamed at servo rate.

The move is the paper's (section 3.1) on eq. (1). The servo stream is the law sampled at the servo
period; the JTC path is the law sampled at ``rate_hz`` as JointTrajectory points with p, v and a
(:func:`flexaxis_planner.outputs.jtc.trajectory_points`), interpolated back to the servo period the
way JTC does (quintic segments, :func:`~flexaxis_planner.outputs.jtc.jtc_interpolate`), then simulated
on the same plant and measured the same way (:func:`flexaxis_sim.study.measurement.measure`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from flexaxis_planner.laws import Motion, Trajectory, build_motion
from flexaxis_planner.outputs.jtc import jtc_interpolate, trajectory_points
from flexaxis_sim.study.measurement import measure
from flexaxis_sim.study.scenario import Scenario

__all__ = ["JTC_LAWS", "JTC_RATES_HZ", "jtc_reference", "jtc_residual_table", "format_jtc_table", "JtcGraphTwin",
           "jtc_graph_twin"]

JTC_LAWS = ("bangbang", "jerk", "zv", "zvd", "ei", "si", "sine")
JTC_RATES_HZ = (50.0, 100.0, 250.0, 500.0)


def jtc_reference(motion: Motion, stream: Trajectory, rate_hz: float, interpolation: str = "quintic") -> Trajectory:
    """What JTC commands at the servo instants of ``stream`` when sent the move's points at ``rate_hz``."""
    points = trajectory_points(motion, rate_hz)
    p, v, a = jtc_interpolate(points, stream.t, interpolation=interpolation)
    shape = stream.position.shape
    return Trajectory(stream.t, p.reshape(shape), v.reshape(shape), a.reshape(shape), np.zeros(shape),
                      stream.duration_s, stream.law, stream.dt, {"jtc_rate_hz": rate_hz})


def jtc_residual_table(scenario: Scenario, laws: Sequence[str] = JTC_LAWS,
                       rates_hz: Sequence[float] = JTC_RATES_HZ) -> dict[str, Any]:
    """Residual (m) per law: the servo stream and JTC at each rate; the worst command deviation (m) too."""
    plant = scenario.plant()
    rows: dict[str, Any] = {}
    for law in laws:
        motion = build_motion(law, np.array([0.0]), np.array([scenario.distance_m]), [scenario.limits],
                              [scenario.mode], {})
        stream = motion.sample(scenario.dt, scalar=True)
        references = [stream] + [jtc_reference(motion, stream, rate) for rate in rates_hz]
        measured, _ = measure([plant], references, scenario)
        residuals = [m.residual_m for m in measured[0]]
        rows[law] = {
            "duration_s": stream.duration_s,
            "stream_residual_m": residuals[0],
            "jtc_residual_m": dict(zip((f"{r:g}" for r in rates_hz), residuals[1:])),
            "jtc_deviation_m": {f"{r:g}": float(np.max(np.abs(ref.position - stream.position)))
                                for r, ref in zip(rates_hz, references[1:])},
        }
    return {"scenario": scenario.as_dict(), "rates_hz": list(rates_hz), "laws": rows}


def format_jtc_table(table: dict[str, Any]) -> str:
    """A Markdown table: residual in mm for the servo stream and each JTC rate."""
    rates = [f"{r:g}" for r in table["rates_hz"]]
    head = "| law | T_f (s) | servo stream | " + " | ".join(f"JTC {r} Hz" for r in rates) + " |"
    rule = "|---|---:|---:|" + "---:|" * len(rates)
    lines = [head, rule]
    for law, row in table["laws"].items():
        cells = [f"{row['stream_residual_m'] * 1e3:.4f}"] + [f"{row['jtc_residual_m'][r] * 1e3:.4f}" for r in rates]
        lines.append(f"| {law} | {row['duration_s']:.3f} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


@dataclass(frozen=True)
class JtcGraphTwin:
    """The offline twin of one move through a joint_trajectory controller (:func:`jtc_graph_twin`)."""

    residual_m: float
    t: np.ndarray
    """s from the move's first setpoint, on the setpoint grid"""
    reference: np.ndarray
    """the planner's setpoints (m)"""
    measured: np.ndarray
    """the encoder, interpolated onto the setpoint grid (m)"""


def jtc_graph_twin(motion: Motion, rate_hz: float, start_ns: int, period_ns: int, settle_s: float, plant: Any,
                   band_m: float, kv: float, mode: tuple[float, float], joint: int = 0,
                   held_ns: int = 0, from_s: float = 0.0) -> JtcGraphTwin:
    """What the graph measures of ``motion`` sent as one JointTrajectory at ``rate_hz`` (stamped ``start_ns``, the
    move's first setpoint) to a controller that ticks on the wall-clock grid k·``period_ns``, as the simulated axis
    does, with its encoder resampled onto the setpoint grid start_ns + j·period as the monitor does.

    Each controller tick g_k ≥ start_ns commands JTC's interpolation at g_k − start_ns (quintic), earlier ticks
    hold the start, as do the ticks less than ``held_ns`` after it (a trajectory that arrived late: the axis's
    ``trajectory_last_start_late_ns``); the plant steps once per tick; the encoder sample of g_k (before that
    tick's command acts) is
    interpolated linearly onto the setpoint stamps; the residual is the monitor's metric
    (:func:`~flexaxis_sim.measure.move_tracker.measure_move`). The grid's phase against the setpoints
    ((−start_ns) mod period) is what makes the twin differ from :func:`jtc_reference` (which samples JTC on the
    setpoint grid itself). ``from_s``: the move's first tick is this far into ``motion`` (a move begun late is
    announced, and sent, from the tick it begins: the remainder)."""
    from flexaxis_msgs_py.moves import MoveStart
    from flexaxis_sim.measure.move_tracker import measure_move

    dt = period_ns * 1e-9
    points = trajectory_points(motion, rate_hz, from_s)
    duration = motion.duration_s - from_s
    count = int(round((duration + settle_s) / dt)) + 1
    first_tick = start_ns // period_ns  # the controller tick at or before the move's first setpoint
    ticks = (first_tick + np.arange(count + 2)) * period_ns
    rel = (ticks - start_ns) * 1e-9
    p, v, a = jtc_interpolate(points, np.maximum(rel, 0.0))
    start = points.positions[0]
    before = (rel < 0.0) | ((ticks - start_ns) < held_ns)
    p[before], v[before], a[before] = start, 0.0, 0.0
    reference = type("Commanded", (), {"position": p[:, joint], "velocity": v[:, joint], "acceleration": a[:, joint]})
    encoder = plant.simulate(reference, dt, output="motor")
    grid = start_ns + np.arange(count) * period_ns
    measured = np.interp((grid - ticks[0]) * 1e-9, (ticks - ticks[0]) * 1e-9, encoder)
    t = np.arange(count) * dt
    setpoints = motion.at_time(t + from_s)[0].reshape(count, -1)[:, joint]
    target = float(motion.at_time(np.array([motion.duration_s]))[0].reshape(-1)[joint])
    move = MoveStart(0, "twin", 0, duration, ("j",), np.array([target]), frequency_hz=mode[0], damping_ratio=mode[1])
    residual = float(measure_move(t, setpoints, measured, move, 0, band_m, kv=kv)["residual_vibration_m"])
    return JtcGraphTwin(residual, t, setpoints, measured)
