"""Benchmark of the simulator core (flexaxis_sim): throughput, a frequency sweep, streaming cost.

Run: .venv/bin/python bench/bench_sim.py   (or via ``make bench``; ``run()`` returns the numbers).

- throughput: 4 s of a 900 mm move at 10 kHz (40 000 samples) through ReducedModel,
  against python-control's forced_response on the same ZOH model and input, same run;
- sweep: 8 laws x 200 true-frequency ratios (0.5 to 1.5) of closed-loop simulation;
- streaming: cost per sample of the stepper, and the per-step (nonlinear) path;
- identification: the mode found on the default two-mass axis's encoder after a
  bang-bang move, against its closed-loop mode, at stiffness scales 0.7, 1.0, 1.3.

Reference moves come from test/sim/sim_moves.py (plain numpy, independent of the planner).
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import Callable

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "test" / "sim"))

from sim_moves import Move, box_smooth, impulse_shape, min_jerk, trapezoid  # noqa: E402

from flexaxis_sim.measure.identification import identify_mode  # noqa: E402
from flexaxis_sim.measure.metrics import final_time_index, fit_residual_vibration  # noqa: E402
from flexaxis_sim.plant import ReducedModel, TwoMassAxis, simulate_many  # noqa: E402

F_HZ, ZETA, KV = 9.8, 0.0132, 14.0


def best_time(fn: Callable[[], object], repeat: int) -> float:
    """Smallest wall time of ``repeat`` calls (s)."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def laws(dt: float, duration: float) -> dict[str, np.ndarray]:
    """Eight 900 mm laws designed for the nominal 9.8 Hz mode (bang-bang base at 2 m/s, 4 m/s^2)."""
    base = trapezoid(0.9, 2.0, 4.0, dt, duration)
    period = 1.0 / F_HZ
    k = math.exp(-ZETA * math.pi / math.sqrt(1 - ZETA**2))
    half = period / (2 * math.sqrt(1 - ZETA**2))

    def binomial(n: int) -> np.ndarray:
        amplitudes = [math.comb(n, i) * k**i for i in range(n + 1)]
        return impulse_shape(base, [a / sum(amplitudes) for a in amplitudes], [i * half for i in range(n + 1)], dt)

    v = 0.05
    zv_once = Move(base.t, binomial(1), base.velocity, base.acceleration, base.final_time)
    return {
        "bang-bang": base.position,
        "jerk (box 1/f)": box_smooth(base, period, dt),
        "ZV": binomial(1),
        "ZVD": binomial(2),
        "ZVDD": binomial(3),
        "EI 5%": impulse_shape(base, [0.25 * (1 + v), 0.5 * (1 - v), 0.25 * (1 + v)], [0, half, 2 * half], dt),
        "min-jerk": min_jerk(0.9, base.final_time + period, dt, duration).position,
        "box + ZV": box_smooth(zv_once, period, dt),
    }


def throughput() -> dict[str, float]:
    import control

    dt, duration = 1e-4, 4.0
    move = trapezoid(0.9, 2.0, 4.0, dt, duration)
    model = ReducedModel(F_HZ, ZETA, KV, 1.0)
    model.simulate(move.position, dt)  # discretise once (cached), as a running axis would
    ours = best_time(lambda: model.simulate(move.position, dt), repeat=10)
    num, den = model.transfer_function()
    discrete = control.c2d(control.ss(control.tf(num, den)), dt, method="zoh")
    theirs = best_time(lambda: control.forced_response(discrete, move.t, move.position), repeat=3)
    difference = np.max(np.abs(control.forced_response(discrete, move.t, move.position).outputs
                               - model.simulate(move.position, dt)))
    axis = TwoMassAxis()
    axis.simulate(move, dt)
    two_mass = best_time(lambda: axis.simulate(move, dt), repeat=5)
    return {
        "samples": float(move.t.size),
        "reduced_model_s": ours,
        "python_control_forced_response_s": theirs,
        "speedup_vs_python_control": theirs / ours,
        "max_abs_difference_m": float(difference),
        "two_mass_s": two_mass,
    }


def sweep() -> dict[str, float]:
    dt, duration = 1e-3, 4.0
    references = np.stack(list(laws(dt, duration).values()))
    ratios = np.linspace(0.5, 1.5, 200)
    t = np.arange(references.shape[1]) * dt

    def reduced() -> np.ndarray:
        return simulate_many([ReducedModel(F_HZ * r, ZETA, KV, 1.0) for r in ratios], references, dt)

    def two_mass() -> np.ndarray:
        return simulate_many([TwoMassAxis(stiffness_scale=r**2) for r in ratios], references, dt)

    reduced_s = best_time(reduced, repeat=2)
    start = time.perf_counter()
    responses = reduced()
    i_final = max(final_time_index(row) for row in references)
    tau = t[i_final:] - t[i_final]
    residual = np.empty(responses.shape[:2])
    for p, r in enumerate(ratios):
        for m in range(references.shape[0]):
            error = references[m, i_final:] - responses[p, m, i_final:]
            residual[p, m] = fit_residual_vibration(tau, error, F_HZ * r, ZETA, [])["residual_vibration_m"]
    with_metrics_s = time.perf_counter() - start
    two_mass_s = best_time(two_mass, repeat=1)
    worst = residual[(ratios >= 0.8) & (ratios <= 1.2)].max(axis=0) / residual[(ratios >= 0.8) & (ratios <= 1.2), 0].max()
    return {
        "simulations": float(references.shape[0] * ratios.size),
        "samples_each": float(references.shape[1]),
        "reduced_model_sweep_s": reduced_s,
        "reduced_model_sweep_with_residual_fit_s": with_metrics_s,
        "two_mass_sweep_s": two_mass_s,
        **{f"worst_residual_vs_bang_bang_pm20pct[{name}]": float(w) for name, w in zip(laws(dt, duration), worst)},
    }


def streaming() -> dict[str, float]:
    dt = 1e-3
    move = trapezoid(0.9, 2.0, 4.0, dt, duration=4.0)
    n = move.t.size
    out: dict[str, float] = {}
    for name, model in (("reduced_model", ReducedModel()), ("two_mass", TwoMassAxis())):
        stepper = model.stepper(dt)

        def run(stepper=stepper) -> None:
            stepper.reset(0.0)
            for p, v, a in zip(move.position.tolist(), move.velocity.tolist(), move.acceleration.tolist()):
                stepper.step(p, v, a)

        per_sample = best_time(run, repeat=3) / n
        out[f"{name}_step_us"] = per_sample * 1e6
        out[f"{name}_step_realtime_factor_1khz"] = dt / per_sample
    nonlinear = TwoMassAxis(torque_limit_nm=1.2, coulomb_friction_n=15.0, stiffness_variation=0.3)
    nonlinear.simulate(move, dt)
    elapsed = best_time(lambda: nonlinear.simulate(move, dt), repeat=3)
    out["two_mass_nonlinear_per_step_us"] = elapsed / n * 1e6
    out["two_mass_nonlinear_realtime_factor_1khz"] = (n * dt) / elapsed
    return out


def identification() -> dict[str, float]:
    dt = 1e-3
    move = trapezoid(0.9, 2.0, 4.0, dt, duration=5.0)
    after = move.t >= move.final_time
    out: dict[str, float] = {}
    for scale in (0.7, 1.0, 1.3):
        axis = TwoMassAxis(stiffness_scale=scale)
        error = move.position - axis.simulate(move, dt)
        start = time.perf_counter()
        mode = identify_mode(move.t[after], error[after])
        elapsed = time.perf_counter() - start
        f_true, zeta_true = axis.closed_loop_mode()
        out[f"scale_{scale}_true_frequency_hz"] = f_true
        out[f"scale_{scale}_identified_frequency_hz"] = mode.frequency_hz
        out[f"scale_{scale}_frequency_std_hz"] = mode.frequency_std_hz
        out[f"scale_{scale}_true_damping_ratio"] = zeta_true
        out[f"scale_{scale}_identified_damping_ratio"] = mode.damping_ratio
        out[f"scale_{scale}_damping_std"] = mode.damping_std
        out[f"scale_{scale}_identify_s"] = elapsed
    return out


def run() -> dict[str, float]:
    """All benchmark numbers, flat: {name: value}."""
    results: dict[str, float] = {}
    for section, fn in (("throughput", throughput), ("sweep", sweep), ("streaming", streaming),
                        ("identification", identification)):
        for key, value in fn().items():
            results[f"{section}.{key}"] = value
    return results


def main() -> None:
    results = run()
    width = max(len(k) for k in results)
    print("flexaxis_sim benchmark")
    for key, value in results.items():
        print(f"  {key:<{width}}  {value:12.6g}")
    print()
    print(f"  throughput target >= 100x python-control: {results['throughput.speedup_vs_python_control']:.0f}x")
    print(f"  sweep target < 2 s (8 laws x 200 ratios):  {results['sweep.reduced_model_sweep_s']:.2f} s reduced model, "
          f"{results['sweep.two_mass_sweep_s']:.2f} s two-mass")
    print(f"  per-step path target > 20x real time:      {results['streaming.two_mass_nonlinear_realtime_factor_1khz']:.0f}x")


if __name__ == "__main__":
    main()
