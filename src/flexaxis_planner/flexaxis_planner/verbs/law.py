"""`flexaxis law NAME --frequency HZ [--damping Z] [--distance M] [--velocity V] [--acceleration A] [--jerk J]
[--dt S] [--tolerance V] [--band-fraction F | --band LO HI] [--json]`.

Plans one rest-to-rest move with a law and prints its duration T_f and its worst residual over a band of
mode frequencies (``band_residual``: the residual amplitude after the move in units of a_max/ω², on the
samples as streamed at ``--dt``, at 241 frequencies). The band is ``--band`` or ± ``--band-fraction`` (default
±20 %) of the mode; a law that takes a tolerance or a band (``si``, ``optimal_robust``, the EI family) is
designed with them. ``--json`` prints one object.
"""

from __future__ import annotations

import argparse
import time

from flexaxis_msgs_py.checks import require_positive, require_tolerance
from flexaxis_msgs_py.json_rules import print_json
from flexaxis_planner.band_residual import CHECK_FREQUENCIES, worst_band_residual
from flexaxis_planner.filters.shapers import DEFAULT_BAND_FRACTION, DEFAULT_TOLERANCE, si_band
from flexaxis_planner.law_table import LAWS, law_row
from flexaxis_planner.laws import plan
from flexaxis_planner.machine import Limits, Mode

DESCRIPTION = "Plan one move with a law: its duration and its worst residual over a band of the mode."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", help=f"law: {', '.join(LAWS)}")
    parser.add_argument("--frequency", type=float, required=True, metavar="HZ", help="mode frequency, Hz")
    parser.add_argument("--damping", type=float, default=0.0, metavar="Z", help="mode damping ratio in [0, 1)")
    parser.add_argument("--distance", type=float, default=0.9, metavar="M", help="move distance, m (default 0.9)")
    parser.add_argument("--velocity", type=float, default=2.0, metavar="V", help="v_max, m/s (default 2)")
    parser.add_argument("--acceleration", type=float, default=4.0, metavar="A", help="a_max, m/s^2 (default 4)")
    parser.add_argument("--jerk", type=float, default=None, metavar="J", help="j_max, m/s^3 (default none)")
    parser.add_argument("--dt", type=float, default=1e-3, metavar="S", help="servo period, s (default 0.001)")
    parser.add_argument("--tolerance", type=float, default=None, metavar="V",
                        help=f"residual tolerance in (0, 1) of the laws that take one (default {DEFAULT_TOLERANCE})")
    band = parser.add_mutually_exclusive_group()
    band.add_argument("--band-fraction", type=float, default=None, metavar="F",
                      help=f"band ±F of the mode (default {DEFAULT_BAND_FRACTION})")
    band.add_argument("--band", type=float, nargs=2, default=None, metavar=("LO", "HI"), help="band, Hz")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def main(args: argparse.Namespace) -> int:
    row = law_row(args.name)
    mode = Mode(args.frequency, args.damping)
    band_hz = si_band(mode.frequency_hz, None if args.band is None else tuple(args.band), args.band_fraction)
    options: dict = {}
    if args.tolerance is not None:
        if not row.takes_tolerance:
            raise ValueError(f"--tolerance applies to the laws that take one, not {args.name!r}")
        options["tolerance"] = require_tolerance("tolerance", args.tolerance)
    if row.takes_band:
        options["band_hz" if args.band is not None else "band_fraction"] = (
            tuple(args.band) if args.band is not None else (args.band_fraction or DEFAULT_BAND_FRACTION))
    limits = Limits(require_positive("velocity", args.velocity), require_positive("acceleration", args.acceleration),
                    None if args.jerk is None else require_positive("jerk", args.jerk))
    start = time.perf_counter()
    traj = plan(args.name, 0.0, require_positive("distance", args.distance), limits,
                mode if row.uses_mode else None, args.dt, **options)
    planning_s = time.perf_counter() - start
    worst = worst_band_residual(traj.position, args.dt, [(*band_hz, mode.damping_ratio)], limits.max_acceleration)
    fallback = traj.metadata.get("fallback")
    if args.json:
        print_json({"name": args.name, "frequency_hz": mode.frequency_hz, "damping_ratio": mode.damping_ratio,
                    "options": options, "duration_s": traj.duration_s, "band_hz": band_hz,
                    "worst_residual": worst, "frequencies": CHECK_FREQUENCIES, "planning_time_s": planning_s,
                    "fallback": fallback})
        return 0
    lo, hi = band_hz
    f = mode.frequency_hz
    print(f"{args.name} on a {args.distance:g} m move ({limits.max_velocity:g} m/s, {limits.max_acceleration:g} m/s^2"
          f"{'' if args.jerk is None else f', {args.jerk:g} m/s^3'}), mode {f:g} Hz, damping ratio {mode.damping_ratio:g}")
    print(f"duration: {traj.duration_s:.6f} s (planned in {planning_s * 1e3:.1f} ms)")
    print(f"worst residual over {lo:.4f} .. {hi:.4f} Hz ({100 * (lo / f - 1):+.1f} % .. {100 * (hi / f - 1):+.1f} %): "
          f"{worst:.4f} a_max/omega^2 ({CHECK_FREQUENCIES} frequencies, the samples as streamed)")
    if fallback:
        print(f"note: fell back on {fallback['law']}: {fallback['reason']}")
    return 0
