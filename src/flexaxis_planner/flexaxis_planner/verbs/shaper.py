"""`flexaxis shaper NAME --frequency HZ [--damping Z] [--tolerance V] [--band LO HI] [--json]`.

Designs an input shaper and prints its impulses, its duration (the time it adds to a
move) and its insensitivity band (where the residual vibration stays at or below the
tolerance). ``--json`` prints one object with keys amplitudes, times, duration_s, band_hz.
"""

from __future__ import annotations

import argparse

from flexaxis_msgs_py.checks import require_tolerance
from flexaxis_msgs_py.json_rules import print_json
from flexaxis_planner.filters.shapers import DEFAULT_TOLERANCE, SHAPER_NAMES, make_shaper, shaper_options
from flexaxis_planner.tuning import insensitivity_band

DESCRIPTION = "Design an input shaper: impulses, duration and insensitivity band."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", help=f"shaper: {', '.join(SHAPER_NAMES)}")
    parser.add_argument("--frequency", type=float, required=True, metavar="HZ", help="mode frequency, Hz")
    parser.add_argument("--damping", type=float, default=0.0, metavar="Z", help="mode damping ratio in [0, 1)")
    parser.add_argument("--tolerance", type=float, default=DEFAULT_TOLERANCE, metavar="V",
                        help="vibration tolerance in (0, 1): designs EI/SI and defines the band (default 0.05)")
    parser.add_argument("--band", type=float, nargs=2, metavar=("LO", "HI"),
                        help="SI only: frequency band to keep below the tolerance, Hz (default ±20 %%)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def main(args: argparse.Namespace) -> int:
    tolerance = require_tolerance("tolerance", args.tolerance)
    if args.name not in SHAPER_NAMES:
        raise ValueError(f"shaper must be one of {', '.join(SHAPER_NAMES)}; got {args.name!r}")
    options: dict = {}
    allowed = shaper_options(args.name)
    if "tolerance" in allowed:
        options["tolerance"] = tolerance
    if args.band is not None:
        if "band_hz" not in allowed:
            raise ValueError(f"--band applies to the si shaper only, not {args.name!r}")
        options["band_hz"] = tuple(args.band)
    shaper = make_shaper(args.name, args.frequency, args.damping, **options)
    band = insensitivity_band(shaper, args.frequency, args.damping, tolerance)
    if args.json:
        print_json({
            "name": args.name,
            "frequency_hz": args.frequency,
            "damping_ratio": args.damping,
            "tolerance": tolerance,
            "amplitudes": shaper.amplitudes,
            "times": shaper.times,
            "duration_s": shaper.duration_s,
            "band_hz": band,
            "needs_headroom": shaper.needs_headroom,
        })
        return 0
    print(f"{args.name} shaper for {args.frequency:g} Hz, damping ratio {args.damping:g}")
    print(f"{'impulse':>7}  {'time [s]':>12}  {'amplitude':>12}")
    for i, (t, a) in enumerate(zip(shaper.times, shaper.amplitudes)):
        print(f"{i:>7}  {t:>12.6f}  {a:>12.6f}")
    print(f"duration: {shaper.duration_s:.6f} s")
    if band is None:
        print(f"insensitivity band (V <= {tolerance:g}): none (V at the design frequency exceeds it)")
    else:
        lo, hi = band
        f = args.frequency
        print(f"insensitivity band (V <= {tolerance:g}): {lo:.4f} .. {hi:.4f} Hz "
              f"({100 * (lo / f - 1):+.1f} % .. {100 * (hi / f - 1):+.1f} %)")
    if shaper.needs_headroom:
        print("note: negative impulses; the shaped command can exceed the base's limits (needs actuator headroom)")
    return 0
