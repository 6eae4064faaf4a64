"""`flexaxis identify BAG`: the modes of each joint of any rosbag2 recording, and optionally the law to use.

Exit status: 0 on success (1 when the recording is damaged: the outputs hold what could be
read and the problems are listed), 2 with one error line when the input cannot be used
(no such topic, a topic of another type, no message, no move found) or the outputs cannot
be written.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from flexaxis_sim.verbs._common import report_damage, report_error

DESCRIPTION = (
    "Identify the modes (frequency, damping, uncertainty) of each joint from the free response after each move "
    "of any rosbag2 recording (.mcap, .db3, directory); --recommend: the law to use and its planner parameters; "
    "--sweep: the frequency response of a recorded excitation, its modes and every law scored on it."
)


def _band(text: str) -> tuple[float, float]:
    try:
        low, high = (float(x) for x in text.replace(":", ",").split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--band must be LOW,HIGH in Hz, got {text!r}") from None
    return low, high


def add_arguments(parser: argparse.ArgumentParser, recommend_default: bool = False) -> None:
    parser.add_argument("bag", type=Path, help="rosbag2 directory (with or without metadata.yaml), .mcap or .db3 file")
    parser.add_argument("--topic", default=None, help="sensor_msgs/JointState topic (default: the first recorded)")
    parser.add_argument("--joint", action="append", default=None, metavar="NAME",
                        help="joint to identify (repeat for several; default: all)")
    parser.add_argument("--field", default="position", choices=("position", "velocity", "effort"),
                        help="JointState field identified (default: position; the moves are found in positions)")
    parser.add_argument("--imu", default=None, metavar="TOPIC", help="identify a sensor_msgs/Imu accelerometer instead")
    parser.add_argument("--axis", default="x", choices=("x", "y", "z"), help="Imu acceleration axis (default: x)")
    parser.add_argument("--from", dest="t_from", type=float, default=None, metavar="S",
                        help="ignore moves before S seconds from the first sample")
    parser.add_argument("--to", dest="t_to", type=float, default=None, metavar="S",
                        help="ignore what follows S seconds from the first sample")
    parser.add_argument("--modes", type=int, default=3, help="at most this many modes per move (default 3)")
    parser.add_argument("--window", type=float, default=2.0, metavar="S",
                        help="longest free response used after a move found in the data, s (default 2)")
    parser.add_argument("--max-hz", type=float, default=math.inf, help="highest mode frequency considered, Hz")
    parser.add_argument("--out", type=Path, default=None,
                        help="output directory (default: BAG/identify, or <name>_identify next to a file)")
    parser.add_argument("--json", action="store_true", help="print identify.json instead of the table")
    parser.add_argument("--no-figures", action="store_true", help="write no PNG figures")
    sweep = parser.add_argument_group("frequency response of a recorded sweep (--sweep)")
    sweep.add_argument("--sweep", action="store_true",
                       help="analyse a recorded excitation: H1 and coherence of --topic over the setpoints, its modes, "
                            "every law scored on the measured response; writes the planner file of the fastest")
    sweep.add_argument("--setpoint-topic", default=None, metavar="TOPIC",
                       help="commanded positions, a JointTrajectory or JointState topic (default: flexaxis/setpoint)")
    sweep.add_argument("--resolution", type=float, default=0.1, metavar="HZ",
                       help="frequency resolution, Hz: Welch segments of 1/HZ s (default 0.1)")
    sweep.add_argument("--delay", type=float, default=None, metavar="S",
                       help="transport delay of the measurement after the setpoint, s (default: half a period, the hold)")
    sweep.add_argument("--margin", type=float, default=0.8,
                       help="a law is recommended when it leaves at most margin * tolerance (default 0.8)")
    group = parser.add_argument_group("recommendation")
    if not recommend_default:
        group.add_argument("--recommend", action="store_true",
                           help="recommend a law per joint and write its planner parameter file")
    group.add_argument("--distance", type=float, default=0.5, help="reference move, m (default 0.5)")
    group.add_argument("--max-velocity", type=float, default=1.0, help="reference move's velocity limit, m/s (default 1)")
    group.add_argument("--max-acceleration", type=float, default=4.0, help="its acceleration limit, m/s^2 (default 4)")
    group.add_argument("--max-jerk", type=float, default=100.0, help="its jerk limit, m/s^3 (default 100)")
    group.add_argument("--tolerance", type=float, default=0.05, help="largest residual V over the band (default 0.05)")
    group.add_argument("--band", type=_band, default=None, metavar="LOW,HIGH",
                       help="frequency band, Hz (default: each mode's identified uncertainty band)")


def default_out_dir(bag: Path) -> Path:
    return bag / "identify" if bag.is_dir() else bag.with_name(f"{bag.stem}_identify")


def _sweep_main(args: argparse.Namespace, verb: str) -> int:
    """``--sweep``: the frequency response of a recorded excitation, its modes, the laws scored on it."""
    from flexaxis_sim.identify.recommend import response_recommendation
    from flexaxis_sim.identify.report import format_sweep, sweep_json, write_sweep_outputs
    from flexaxis_sim.identify.sweep import SweepOptions, identify_sweep

    options = SweepOptions(setpoint_topic=args.setpoint_topic, topic=args.topic, joints=tuple(args.joint or ()),
                           t_from=args.t_from, t_to=args.t_to, resolution_hz=args.resolution, band_hz=args.band,
                           delay_s=args.delay, tolerance=args.tolerance, margin=args.margin)
    try:
        ident = identify_sweep(args.bag, options)
        recommendations = [
            response_recommendation(name, result.modes, result.best, tolerance=args.tolerance, distance_m=args.distance,
                                    max_velocity=args.max_velocity, max_acceleration=args.max_acceleration,
                                    max_jerk=args.max_jerk)
            for name, result in ident.joints.items() if result.modes]
    except (ValueError, OSError) as exc:
        return report_error(verb, str(exc))
    except Exception as exc:  # never a traceback for a bad input: name what failed
        return report_error(verb, f"cannot analyse {args.bag}: {type(exc).__name__}: {exc}")
    out = args.out if args.out is not None else default_out_dir(args.bag)
    try:
        files = write_sweep_outputs(ident, out, recommendations, figures=not args.no_figures)
    except (ValueError, OSError) as exc:
        return report_error(verb, f"cannot write the outputs to {out}: {exc}")
    if args.json:
        print(json.dumps(sweep_json(ident, recommendations, files), indent=2, allow_nan=False))
    else:
        print(format_sweep(ident))
        for joint, path in files["params"].items():
            print(f"{joint}: planner parameters in {path} (flexaxis launch --params {path})")
        print(f"\nwrote {files['json']} and {len(files['figures'])} figures")
    if not any(r.modes for r in ident.joints.values()):
        return report_error(verb, "no mode found in any joint's response: " +
                            "; ".join(f"{n}: {r.note}" for n, r in ident.joints.items()))
    return 0


def main(args: argparse.Namespace, verb: str = "identify") -> int:
    from flexaxis_sim.identify.recommend import recommend
    from flexaxis_sim.identify.report import format_recommendations, format_table, identification_json, write_outputs
    from flexaxis_sim.identify.run import IdentifyOptions, identify_recording

    if getattr(args, "sweep", False):
        return _sweep_main(args, verb)
    if not args.max_hz > 0.1:
        return report_error(verb, f"--max-hz must be > 0.1 Hz, got {args.max_hz!r}")
    options = IdentifyOptions(topic=args.topic, joints=tuple(args.joint or ()), quantity=args.field, imu=args.imu,
                              axis=args.axis, t_from=args.t_from, t_to=args.t_to, max_modes=args.modes,
                              frequency_range_hz=(0.1, args.max_hz), window_s=args.window)
    try:
        ident = identify_recording(args.bag, options)
    except (ValueError, OSError) as exc:  # BagError, NoMoveError and the option checks are ValueErrors
        return report_error(verb, str(exc))
    except Exception as exc:  # never a traceback for a bad input: name what failed
        return report_error(verb, f"cannot identify {args.bag}: {type(exc).__name__}: {exc}")

    recommendations = None
    if getattr(args, "recommend", True):
        recommendations = []
        for name, result in ident.joints.items():
            if not result.modes:
                continue
            mode = result.modes[0]
            try:
                recommendations.append(recommend(
                    name, mode.frequency_hz, mode.damping_ratio, args.band or mode.band_hz, tolerance=args.tolerance,
                    distance_m=args.distance, max_velocity=args.max_velocity,
                    max_acceleration=args.max_acceleration, max_jerk=args.max_jerk,
                    other_modes=tuple((m.frequency_hz, m.damping_ratio) for m in result.modes[1:])))
            except ValueError as exc:
                return report_error(verb, f"{name}: {exc}")
    out = args.out if args.out is not None else default_out_dir(args.bag)
    try:
        files = write_outputs(ident, out, recommendations, figures=not args.no_figures)
    except (ValueError, OSError) as exc:
        return report_error(verb, f"cannot write the outputs to {out}: {exc}")
    if args.json:
        print(json.dumps(identification_json(ident, recommendations, files), indent=2, allow_nan=False))
    else:
        print(format_table(ident))
        if recommendations is not None:
            print(format_recommendations(recommendations))
            for joint, path in files["params"].items():
                print(f"{joint}: planner parameters in {path} (flexaxis launch --params {path})")
        print(f"\nwrote {files['json']} and {len(files['figures'])} figures")
    if ident.problems and ident.reader == "tolerant":
        return report_damage(verb, args.bag, ident.problems, "the outputs hold what could be read")
    for problem in ident.problems:
        print(f"note: {problem}", file=sys.stderr)
    return 0
