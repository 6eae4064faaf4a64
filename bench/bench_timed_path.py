"""Timed paths (issue 29): what shaping costs a path, what it removes, and how long a long path takes to plan.

- the graph test's path (one joint, 0.6 m, three via points, cubic; the shipped 9.8 Hz, ζ 0.0132 axis):
  per law, T_f, the path deviation (joint space) and the residual on the two-mass axis (load side, as the
  monitor measures it over 1 s after the end), against the unshaped path's (``shape_path`` with no filter);
- planning a 1000-point quintic path with ``zvd`` (``PathStart.plan``: interpolation, refusal checks,
  shaping, sampling, deviation), median of ``--repeats`` in wall-clock and in CPU time (the process's: what
  the plan costs when the machine is shared), against a ZVD point move of 0.6 m planned in the same run,
  interleaved (ratio path / point move); issue 29's figure: under 50 ms median on a quiet machine;
- streaming each of them through ``SafeStream.step`` (the streamer's tick and the last check before a
  setpoint is sent, as the node ticks), µs per tick, best of ``--repeats``, the ratio path / point move
  (issue 29: the same tick cost as a move's: the samples are planned whole, a tick reads one);
- ``--profile``: where a path's plan spends its time, by function (cProfile, cumulative).

Run: ``.venv/bin/python bench/bench_timed_path.py [--repeats N] [--profile]``.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import statistics
import time
from collections.abc import Callable

import numpy as np

from flexaxis_msgs_py.moves import MoveStart
from flexaxis_planner.bases.timed_path import PathPoints, shape_path, timed_path
from flexaxis_planner.ros.planner_params import PLANNER_PARAMS, build_streamer
from flexaxis_planner.safe_stream import SafeStream
from flexaxis_planner.streamer import SetpointStreamer
from flexaxis_sim.measure.move_tracker import measure_move
from flexaxis_sim.plant import TwoMassAxis

DEFAULTS = {p.name: p.default for p in PLANNER_PARAMS}
DT, SETTLE_S, BAND_M = 1e-3, 1.0, 2e-4
VIA = PathPoints(np.array([0.5, 1.1, 1.7, 2.4]), np.array([[0.2], [0.5], [0.35], [0.6]]),
                 np.array([[0.5], [0.0], [0.0], [0.0]]))
LAWS = ("zv", "zvd", "ei", "jerk", "damped_jerk")


def residual_m(samples: np.ndarray, law: str) -> float:
    """The monitor's residual of a one-joint reference (n, 3, 1) on the two-mass axis, held 1 s after its end."""
    hold = round(SETTLE_S / DT)
    end = samples[-1, 0, 0]
    fields = [np.concatenate([samples[:, k, 0], np.full(hold, end if k == 0 else 0.0)]) for k in range(3)]
    reference = type("Reference", (), dict(zip(("position", "velocity", "acceleration"), fields)))
    load = TwoMassAxis().simulate(reference, DT, output="load")
    move = MoveStart(1, law, 0, (samples.shape[0] - 1) * DT, ("x",), np.array([end]), frequency_hz=9.8,
                     damping_ratio=0.0132)
    return float(measure_move(np.arange(fields[0].size) * DT, fields[0], load, move, 0, BAND_M, kv=14.0)
                 ["residual_vibration_m"])


def costs() -> None:
    path = timed_path(VIA.times_s, VIA.positions, VIA.velocities, start=np.zeros((3, 1)))
    unshaped = residual_m(shape_path(path, [None], DT), "none")
    print(f"{'law':12s} {'T_f (s)':>8s} {'deviation (mm)':>15s} {'residual (mm)':>14s} {'of unshaped':>12s}")
    print(f"{'(unshaped)':12s} {path.duration_s:8.3f} {0.0:15.3f} {unshaped * 1e3:14.2e} {'100 %':>12s}")
    for law in LAWS:
        streamer = build_streamer({**DEFAULTS, "law": law})
        streamer.set_path(VIA)
        deviation = streamer.motion.metadata["timed_path"]["deviation_joint_space_m"]
        samples = []
        while streamer.is_moving:
            samples.append(np.stack(streamer.step()))
        left = residual_m(np.array(samples), law)
        print(f"{law:12s} {(len(samples) - 1) * DT:8.3f} {deviation * 1e3:15.3f} {left * 1e3:14.2e} "
              f"{100 * left / unshaped:11.3f} %")


def long_path() -> PathPoints:
    """1000 quintic points of a slow cosine over 10 s (0.2 Hz, ±0.3 m), at rest at its last point."""
    t = np.linspace(0.01, 10.0, 1000)
    w = 2 * np.pi * 0.2
    p, v, a = 0.5 - 0.3 * np.cos(w * t), 0.3 * w * np.sin(w * t), 0.3 * w * w * np.cos(w * t)
    p[-1], v[-1], a[-1] = p[-2], 0.0, 0.0
    return PathPoints(t, p[:, None], v[:, None], a[:, None])


def _timed(fn: Callable[[], object]) -> tuple[float, float]:
    """(wall, CPU) seconds of one call."""
    wall, cpu = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - wall, time.process_time() - cpu


def _streamer() -> SetpointStreamer:
    return build_streamer({**DEFAULTS, "law": "zvd", "initial_position": [0.2]})


def planning(repeats: int) -> None:
    streamer = _streamer()
    request = streamer.path_start(long_path())
    point = streamer.start_request([0.8])
    assert request is not None and point is not None
    path_s, point_s = [], []
    for _ in range(repeats):  # interleaved: the machine's load is in both
        path_s.append(_timed(request.plan))
        point_s.append(_timed(point.plan))
    for k, clock in enumerate(("wall", "CPU")):
        path_median = statistics.median(t[k] for t in path_s)
        point_median = statistics.median(t[k] for t in point_s)
        print(f"1000-point zvd path: plan median {path_median * 1e3:.1f} ms {clock} (target < 50 ms on a quiet "
              f"machine); a zvd point move of 0.6 m {point_median * 1e3:.2f} ms (ratio {path_median / point_median:.1f})")


def _tick_us(start: Callable[[SetpointStreamer], object]) -> float:
    """µs per tick of ``SafeStream.step`` over a whole move begun by ``start`` on a fresh streamer."""
    streamer = _streamer()
    guard = SafeStream(streamer, streamer.envelope)  # type: ignore[arg-type]
    start(streamer)
    ticks, began = 0, time.perf_counter()
    while streamer.is_moving:
        guard.step()
        ticks += 1
    assert not guard.trips, guard.trips
    return (time.perf_counter() - began) / ticks * 1e6


def streaming(repeats: int) -> None:
    path_points = long_path()
    path_us, point_us = [], []
    for _ in range(repeats):
        path_us.append(_tick_us(lambda s: s.set_path(path_points)))
        point_us.append(_tick_us(lambda s: s.set_goal([0.8])))
    path_best, point_best = min(path_us), min(point_us)
    print(f"streaming (SafeStream.step): the path {path_best:.2f} µs/tick, the point move {point_best:.2f} µs/tick "
          f"(ratio {path_best / point_best:.2f})")


def profile() -> None:
    """The plan's time by function, cumulative (the top 25)."""
    request = _streamer().path_start(long_path())
    assert request is not None
    request.plan()
    profiler = cProfile.Profile()
    profiler.runcall(lambda: [request.plan() for _ in range(5)])
    pstats.Stats(profiler).sort_stats("cumulative").print_stats(25)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--profile", action="store_true", help="print where a path's plan spends its time")
    args = parser.parse_args()
    costs()
    planning(args.repeats)
    streaming(max(3, args.repeats // 2))
    if args.profile:
        profile()


if __name__ == "__main__":
    main()
