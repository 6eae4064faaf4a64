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
from typing import Any

import numpy as np

from flexaxis_planner.laws import Motion, Trajectory, build_motion
from flexaxis_planner.outputs.jtc import jtc_interpolate, trajectory_points
from flexaxis_sim.study.measurement import measure
from flexaxis_sim.study.scenario import Scenario

__all__ = ["JTC_LAWS", "JTC_RATES_HZ", "jtc_reference", "jtc_residual_table", "format_jtc_table"]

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
