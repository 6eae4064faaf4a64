"""Ruckig profiles (time-optimal, any start state) converted to the knot basis.

Third order (finite jerk): the 7-segment jerk-limited profile; each segment's constant
jerk becomes an order-3 knot. Second order (``max_jerk = inf``, supported by Ruckig
0.19): acceleration-limited; each segment's constant acceleration becomes an order-2
knot (the current acceleration is then free, as for a bang-bang base). Ruckig's brake
and accel pre-profiles are included. Multi-joint inputs are time-synchronised by Ruckig.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import ruckig

from flexaxis_planner.bases.knots import KnotProfile
from flexaxis_planner.machine import Limits

__all__ = ["RuckigMove", "ruckig_move", "ruckig_move_finishing", "ruckig_stop_position"]

_OK = (ruckig.Result.Working, ruckig.Result.Finished)


@dataclass(frozen=True)
class RuckigMove:
    """Per-joint knot profiles (absolute positions, time origin at the start) and the duration."""

    profiles: list[KnotProfile]
    duration_s: float
    trajectory: ruckig.Trajectory


def _segments(profile, second_order: bool) -> list[tuple[float, float]]:
    """(duration, constant jerk or acceleration) of every segment, brake and accel first."""
    out: list[tuple[float, float]] = []
    for pre in (profile.brake, profile.accel):
        for k in range(2):
            if pre.t[k] > 0.0:
                out.append((pre.t[k], pre.a[k] if second_order else pre.j[k]))
    for k in range(7):
        if profile.t[k] > 0.0:
            out.append((profile.t[k], profile.a[k] if second_order else profile.j[k]))
    return out


def ruckig_move(
    position: Sequence[float],
    velocity: Sequence[float],
    acceleration: Sequence[float],
    target: Sequence[float],
    limits: Sequence[Limits],
    *,
    second_order: bool,
    minimum_duration_s: float | None = None,
) -> RuckigMove:
    """Time-optimal move from (p, v, a) to ``target`` at rest, one Ruckig call for all joints.

    ``minimum_duration_s``: the move lasts at least this long (Ruckig's ``minimum_duration``).
    """
    n = len(position)
    otg = ruckig.Ruckig(n)
    inp = ruckig.InputParameter(n)
    inp.current_position = [float(x) for x in position]
    inp.current_velocity = [float(x) for x in velocity]
    inp.current_acceleration = [0.0] * n if second_order else [float(x) for x in acceleration]
    inp.target_position = [float(x) for x in target]
    inp.target_velocity = [0.0] * n
    inp.target_acceleration = [0.0] * n
    inp.max_velocity = [float(lim.max_velocity) for lim in limits]
    inp.max_acceleration = [float(lim.max_acceleration) for lim in limits]
    if second_order:
        inp.max_jerk = [math.inf] * n
    else:
        if any(lim.max_jerk is None for lim in limits):
            raise ValueError("max_jerk is required for a jerk-limited (third-order) profile")
        inp.max_jerk = [float(lim.max_jerk) for lim in limits]
    if minimum_duration_s is not None:
        inp.minimum_duration = float(minimum_duration_s)
    traj = ruckig.Trajectory(n)
    result = otg.calculate(inp, traj)
    if result not in _OK:
        raise ValueError(f"ruckig could not plan the move ({result.name}) from p={list(position)}, "
                         f"v={list(velocity)}, a={list(acceleration)} to {list(target)}")
    profiles = []
    for dof in range(n):
        segs = _segments(traj.profiles[0][dof], second_order)
        order = 2 if second_order else 3
        knots = [(0.0, 1, float(velocity[dof]))]
        if not second_order:
            knots.append((0.0, 2, float(acceleration[dof])))
        t = 0.0
        previous = 0.0
        for duration, level in segs:
            knots.append((t, order, level - previous))
            previous = level
            t += duration
        knots.append((t, order, -previous))
        prof = KnotProfile.build(float(position[dof]), knots)
        profiles.append(prof.closed(t, float(target[dof]), max_order=order))
    return RuckigMove(profiles, float(traj.duration), traj)


def ruckig_stop_position(
    position: Sequence[float],
    velocity: Sequence[float],
    acceleration: Sequence[float],
    limits: Sequence[Limits],
    *,
    second_order: bool,
) -> np.ndarray:
    """Where the time-optimal braking from (p, v, a) to rest (v = a = 0) ends, per joint (Ruckig's velocity interface)."""
    n = len(position)
    otg = ruckig.Ruckig(n)
    inp = ruckig.InputParameter(n)
    inp.control_interface = ruckig.ControlInterface.Velocity
    inp.current_position = [float(x) for x in position]
    inp.current_velocity = [float(x) for x in velocity]
    inp.current_acceleration = [0.0] * n if second_order else [float(x) for x in acceleration]
    inp.target_velocity = [0.0] * n
    inp.target_acceleration = [0.0] * n
    inp.max_velocity = [float(lim.max_velocity) for lim in limits]
    inp.max_acceleration = [float(lim.max_acceleration) for lim in limits]
    inp.max_jerk = [math.inf] * n if second_order else [float(lim.max_jerk) for lim in limits]
    traj = ruckig.Trajectory(n)
    result = otg.calculate(inp, traj)
    if result not in _OK:
        raise ValueError(f"ruckig could not plan the stop ({result.name}) from p={list(position)}, v={list(velocity)}")
    end, _, _ = traj.at_time(traj.duration)
    return np.array(end, dtype=float)


def ruckig_move_finishing(
    position: Sequence[float],
    target: Sequence[float],
    limits: Sequence[Limits],
    durations_s: Sequence[float],
    velocity: Sequence[float] | None = None,
    acceleration: Sequence[float] | None = None,
    *,
    second_order: bool = False,
) -> "JointMoves":
    """Each joint alone, lasting at least ``durations_s[j]`` (from rest unless velocity/acceleration are given).

    Joints with their own filters end their bases at their own times so that base + filter
    ends together; ``JointMoves.durations_s`` holds each joint's (Ruckig may need a little longer
    when the exact duration is blocked).
    """
    n = len(position)
    velocity = [0.0] * n if velocity is None else velocity
    acceleration = [0.0] * n if acceleration is None else acceleration
    moves = [ruckig_move([position[j]], [velocity[j]], [acceleration[j]], [target[j]], [limits[j]],
                         second_order=second_order, minimum_duration_s=max(float(durations_s[j]), 0.0))
             for j in range(n)]
    return JointMoves([m.profiles[0] for m in moves], [m.duration_s for m in moves])


@dataclass(frozen=True)
class JointMoves:
    """Per-joint Ruckig profiles, each with its own duration."""

    profiles: list[KnotProfile]
    durations_s: list[float]


def trajectory_state(move: RuckigMove, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Ruckig's own (p, v, a) at ``t`` (for cross-checks)."""
    p, v, a = move.trajectory.at_time(float(t))
    return np.array(p), np.array(v), np.array(a)
