"""`flexaxis recommend BAG`: `flexaxis identify BAG --recommend` (the law per joint and its planner parameter file)."""

from __future__ import annotations

import argparse

from flexaxis_sim.verbs import identify

DESCRIPTION = (
    "Identify each joint's mode in any rosbag2 recording, then recommend the fastest law whose residual stays "
    "below --tolerance over the band, and write its planner parameter file."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    identify.add_arguments(parser, recommend_default=True)


def main(args: argparse.Namespace) -> int:
    return identify.main(args, verb="recommend")
