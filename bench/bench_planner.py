"""Cost of the motion-law library: whole moves, the jerk law against Ruckig, streaming per tick.

- ``plan``: planning and sampling a 900 mm move at 1 kHz (v_max 2 m/s, a_max 4 m/s², the
  paper's 9.8 Hz / 0.0132 mode) for every law: median over ``repeats`` calls, designs cached
  (the first, cold call of the EI family and SI is reported apart: it solves the design).
- ``jerk vs ruckig``: the jerk law (plan + sample) against Ruckig's own ``calculate()`` for
  the same limits (j_max = a_max/T_j), and against ``calculate()`` plus sampling with
  ``at_time`` at every tick; ratios are ours / Ruckig's, measured in the same run.
- ``streaming``: ``StreamingFilter.push`` per tick (ZVD taps, 1 and 3 joints) against
  ``scipy.signal.lfilter`` with carried state, one sample per call (the usual online FIR);
  ``SetpointStreamer.step`` per tick; ``set_goal`` preempting mid-move.

Targets: < 1 ms per whole move, < 20 µs per streamed tick.

Run: ``.venv/bin/python bench/bench_planner.py [--repeats N]``
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time
from collections.abc import Callable

import numpy as np
import ruckig
from scipy.signal import lfilter

from flexaxis_planner.filters.shaper_design import ei_family, specified_insensitivity
from flexaxis_planner.filters.shapers import make_shaper
from flexaxis_planner.filters.stream import StreamingFilter
from flexaxis_planner.laws import LAW_NAMES, build_motion, plan, validate_move
from flexaxis_planner.machine import Limits, Mode
from flexaxis_planner.streamer import SetpointStreamer

DISTANCE = 0.9
DT = 1e-3
LIMITS = Limits(2.0, 4.0)
MODE = Mode(9.8, 0.0132)


def _timings_s(fn: Callable[[], object], repeats: int) -> list[float]:
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - start)
    return samples


def _median_s(fn: Callable[[], object], repeats: int) -> float:
    return statistics.median(_timings_s(fn, repeats))


def _ruckig_calculate(jerk: float) -> tuple[Callable[[], object], Callable[[], object]]:
    otg = ruckig.Ruckig(1)
    inp = ruckig.InputParameter(1)
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [0.0], [0.0]
    inp.target_position, inp.target_velocity, inp.target_acceleration = [DISTANCE], [0.0], [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [2.0], [4.0], [jerk]
    traj = ruckig.Trajectory(1)

    def calculate() -> object:
        return otg.calculate(inp, traj)

    def calculate_and_sample() -> object:
        otg.calculate(inp, traj)
        n = int(math.ceil(traj.duration / DT))
        return [traj.at_time(k * DT) for k in range(n + 1)]

    return calculate, calculate_and_sample


def _per_tick_us(fn: Callable[[int], object], ticks: int, repeats: int) -> float:
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for k in range(ticks):
            fn(k)
        best = min(best, time.perf_counter() - start)
    return best / ticks * 1e6


def run(repeats: int = 50) -> dict[str, float]:
    """Median milliseconds per move for each law, the Ruckig ratios, and µs per streamed tick."""
    out: dict[str, float] = {}
    # cold design cost (cache cleared), then warm medians
    for name, fn in (("ei", lambda: make_shaper("ei", 9.8, 0.0132)),
                     ("si", lambda: make_shaper("si", 9.8, 0.0132))):
        ei_family.cache_clear()
        specified_insensitivity.cache_clear()
        out[f"design_cold_ms[{name}]"] = _median_s(fn, 1) * 1e3
    for law in LAW_NAMES:
        plan(law, 0.0, DISTANCE, LIMITS, MODE, DT)
        samples = _timings_s(lambda law=law: plan(law, 0.0, DISTANCE, LIMITS, MODE, DT), repeats)
        out[f"plan_ms[{law}]"] = statistics.median(samples) * 1e3
        out[f"plan_min_ms[{law}]"] = min(samples) * 1e3

    start, target, per_joint, _ = validate_move(0.0, DISTANCE, LIMITS)
    out["jerk_plan_only_ms"] = _median_s(lambda: build_motion("jerk", start, target, per_joint, [MODE], {}),
                                         repeats) * 1e3
    jerk = 4.0 * MODE.frequency_hz  # a_max / T_j with T_j = 1/f
    calculate, calculate_and_sample = _ruckig_calculate(jerk)
    out["ruckig_calculate_ms"] = _median_s(calculate, repeats * 4) * 1e3
    out["ruckig_calculate_and_sample_ms"] = _median_s(calculate_and_sample, repeats) * 1e3
    out["jerk_over_ruckig_calculate"] = out["plan_ms[jerk]"] / out["ruckig_calculate_ms"]
    out["jerk_plan_only_over_ruckig_calculate"] = out["jerk_plan_only_ms"] / out["ruckig_calculate_ms"]
    out["jerk_over_ruckig_calculate_and_sample"] = out["plan_ms[jerk]"] / out["ruckig_calculate_and_sample_ms"]

    rng = np.random.default_rng(0)
    ticks = 5000
    taps = StreamingFilter.from_filter(make_shaper("zvd", 9.8, 0.0132), DT).taps
    for joints in (1, 3):
        x = rng.normal(size=(ticks, joints))
        sf = StreamingFilter(taps, joints)
        out[f"stream_filter_us[{joints}j]"] = _per_tick_us(lambda k: sf.push(x[k]), ticks, 3)
        zi = [np.zeros(taps.size - 1) for _ in range(joints)]

        def peer(k: int) -> None:
            for j in range(joints):
                _, zi[j] = lfilter(taps, [1.0], x[k, j:j + 1], zi=zi[j])

        out[f"lfilter_us[{joints}j]"] = _per_tick_us(peer, ticks, 3)
        out[f"lfilter_over_stream_filter[{joints}j]"] = out[f"lfilter_us[{joints}j]"] / out[f"stream_filter_us[{joints}j]"]

    for law in ("jerk", "zvd"):
        best = math.inf
        for _ in range(3):
            streamer = SetpointStreamer(law, 0.0, LIMITS, MODE, DT)
            streamer.set_goal(DISTANCE)
            count = 0
            start = time.perf_counter()
            while streamer.is_moving:
                streamer.step()
                count += 1
            best = min(best, (time.perf_counter() - start) / count)
        out[f"streamer_step_us[{law}]"] = best * 1e6
        times = []
        for r in range(max(repeats // 5, 5)):
            s = SetpointStreamer(law, 0.0, LIMITS, MODE, DT)
            s.set_goal(DISTANCE)
            for _ in range(300 + 7 * r):
                s.step()
            start = time.perf_counter()
            s.set_goal(0.2)
            times.append(time.perf_counter() - start)
        out[f"preempt_set_goal_ms[{law}]"] = statistics.median(times) * 1e3
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=50)
    args = parser.parse_args()
    res = run(args.repeats)
    print(f"planner benchmark: {DISTANCE * 1e3:.0f} mm move, dt = {DT * 1e3:g} ms, median of {args.repeats} "
          f"(load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores)")
    print(f"{'law':<14}{'median [ms]':>13}{'min [ms]':>10}")
    for law in LAW_NAMES:
        print(f"{law:<14}{res[f'plan_ms[{law}]']:>13.3f}{res[f'plan_min_ms[{law}]']:>10.3f}")
    print(f"cold design: ei {res['design_cold_ms[ei]']:.1f} ms, si {res['design_cold_ms[si]']:.1f} ms (cached afterwards)")
    print(f"ruckig calculate():            {res['ruckig_calculate_ms'] * 1e3:8.1f} µs  "
          f"jerk law (plan+sample) / ruckig = {res['jerk_over_ruckig_calculate']:.0f}, "
          f"jerk law (plan only, {res['jerk_plan_only_ms'] * 1e3:.0f} µs) / ruckig = "
          f"{res['jerk_plan_only_over_ruckig_calculate']:.0f}")
    print(f"ruckig calculate()+at_time:    {res['ruckig_calculate_and_sample_ms']:8.3f} ms  "
          f"jerk law / ruckig = {res['jerk_over_ruckig_calculate_and_sample']:.2f}")
    for j in (1, 3):
        print(f"StreamingFilter.push [{j} joint(s)]: {res[f'stream_filter_us[{j}j]']:6.2f} µs/tick   "
              f"lfilter peer {res[f'lfilter_us[{j}j]']:6.2f} µs/tick (x{res[f'lfilter_over_stream_filter[{j}j]']:.1f})")
    for law in ("jerk", "zvd"):
        print(f"SetpointStreamer[{law}]: step {res[f'streamer_step_us[{law}]']:6.2f} µs/tick, "
              f"preempting set_goal {res[f'preempt_set_goal_ms[{law}]']:.2f} ms")


if __name__ == "__main__":
    main()
