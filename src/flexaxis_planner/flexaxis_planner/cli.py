"""The `flexaxis` command: a thin dispatcher over verbs registered as entry points.

Like ros2cli, every package adds verbs through the ``flexaxis.verbs`` entry-point
group. A verb is a module with ``DESCRIPTION``, ``add_arguments(parser)`` and
``main(args) -> int``.
"""

from __future__ import annotations

import argparse
import sys
from importlib.metadata import entry_points
from types import ModuleType


def _verbs() -> dict[str, object]:
    return {ep.name: ep for ep in entry_points(group="flexaxis.verbs")}


def build_parser() -> tuple[argparse.ArgumentParser, dict[str, ModuleType]]:
    parser = argparse.ArgumentParser(
        prog="flexaxis",
        description="Plan, simulate and analyse vibration-free moves of flexible axes.",
    )
    sub = parser.add_subparsers(dest="verb", metavar="VERB")
    loaded: dict[str, ModuleType] = {}
    for name, ep in sorted(_verbs().items()):
        try:
            module = ep.load()
        except ImportError as exc:  # one broken verb must not take the others down
            sub.add_parser(name, help=f"(unavailable: {exc})")
            continue
        loaded[name] = module
        verb_parser = sub.add_parser(name, help=module.DESCRIPTION, description=module.DESCRIPTION)
        module.add_arguments(verb_parser)
    return parser, loaded


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    # Everything from --ros-args on belongs to rclpy (verbs that start nodes pass it on).
    cut = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    parser, verbs = build_parser()
    args = parser.parse_args(argv[:cut])
    args.ros_args = argv[cut + 1 :]
    if args.verb is None:
        parser.print_help()
        return 2
    if args.verb not in verbs:
        parser.error(f"verb {args.verb!r} is unavailable in this install")
    try:
        return int(verbs[args.verb].main(args) or 0)
    except ValueError as exc:
        print(f"flexaxis {args.verb}: error: {exc}", file=sys.stderr)
        return 2
    except (TimeoutError, RuntimeError, OSError) as exc:
        print(f"flexaxis {args.verb}: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
