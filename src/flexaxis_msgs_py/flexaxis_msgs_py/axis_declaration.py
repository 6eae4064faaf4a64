"""The axis's declaration of the drive it stands for: stroke and limits per joint, and where it holds.

The axis owns the drive's limits (its ``min_position``, ``max_position``, ``max_velocity``,
``max_acceleration``, ``max_jerk`` parameters) and publishes them on ``flexaxis/axis_limits``
(latched: transient local, depth 1), again whenever they change or the axis starts or ends a hold,
with the position it holds at rest (none while it follows a stream or stops). A planner reads it: it
refuses limits beyond the axis's (:func:`limits_beyond`) and, idle, starts where the axis holds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from flexaxis_msgs_py.checks import ContractError
from flexaxis_msgs_py.convert import Report

AXIS_LIMITS_NAME = "flexaxis/axis_limits"
"""The status name of the declaration (one per message)."""
LIMIT_NAMES = ("max_velocity", "max_acceleration", "max_jerk")
UNITS = {"max_velocity": "m/s", "max_acceleration": "m/s^2", "max_jerk": "m/s^3", "min_position": "m", "max_position": "m"}


def _floats(text: str, key: str, count: int) -> tuple[float, ...]:
    try:
        values = tuple(float(x) for x in text.split(",")) if text else ()
    except ValueError:
        raise ContractError(f"axis declaration {key} must be comma-separated numbers, got {text[:80]!r}") from None
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise ContractError(f"axis declaration {key} must hold {count} finite value(s), got {text[:80]!r}")
    return values


def _text(values: Sequence[float]) -> str:
    return ",".join(repr(float(v)) for v in values)


@dataclass(frozen=True)
class AxisDeclaration:
    """Per joint: the stroke, the limits (``max_jerk`` None: no jerk limit) and the position held at rest."""

    joints: tuple[str, ...]
    min_position: tuple[float, ...]
    max_position: tuple[float, ...]
    max_velocity: tuple[float, ...]
    max_acceleration: tuple[float, ...]
    max_jerk: tuple[float, ...] | None
    held_position: tuple[float, ...] | None

    def to_report(self) -> Report:
        values = {name: _text(getattr(self, name)) for name in ("min_position", "max_position", "max_velocity",
                                                                "max_acceleration")}
        values["max_jerk"] = "" if self.max_jerk is None else _text(self.max_jerk)
        values["held_position"] = "" if self.held_position is None else _text(self.held_position)
        state = "holding" if self.held_position is not None else "following"
        return Report(AXIS_LIMITS_NAME, state, "ok", ",".join(self.joints), values)

    @classmethod
    def from_report(cls, report: Report) -> AxisDeclaration:
        """ContractError names the key at fault."""
        joints = tuple(j for j in report.hardware_id.split(",") if j)
        if not joints or len(joints) > 1000:
            raise ContractError(f"axis declaration hardware_id must name 1..1000 joints, got {report.hardware_id[:80]!r}")
        n, v = len(joints), report.values
        got = {k: _floats(str(v.get(k, "")), k, n) for k in ("min_position", "max_position", "max_velocity", "max_acceleration")}
        jerk = str(v.get("max_jerk", ""))
        held = str(v.get("held_position", ""))
        return cls(joints, got["min_position"], got["max_position"], got["max_velocity"], got["max_acceleration"],
                   _floats(jerk, "max_jerk", n) if jerk else None, _floats(held, "held_position", n) if held else None)


def limits_beyond(declaration: AxisDeclaration, joints: Sequence[str], values: dict[str, Sequence[float]]) -> str | None:
    """None if a planner's stroke and limits (``values``: each name of ``UNITS`` to one value per joint of
    ``joints``; max_jerk 0: none) lie within the axis's declaration, else the first one beyond it, as one line
    naming the parameter and its allowed range."""
    found = every_limit_beyond(declaration, joints, values)
    return found[0][1] if found else None


def every_limit_beyond(declaration: AxisDeclaration, joints: Sequence[str],
                       values: dict[str, Sequence[float]]) -> list[tuple[str, str]]:
    """Each (parameter name, one line) of :func:`limits_beyond`, in order."""
    return list(_beyond(declaration, joints, values))


def _beyond(declaration: AxisDeclaration, joints: Sequence[str], values: dict[str, Sequence[float]]):
    for j, joint in enumerate(joints):
        if joint not in declaration.joints:
            yield "joints", f"joint {joint!r} is not one the axis declares ({list(declaration.joints)})"
            continue
        k = declaration.joints.index(joint)
        low, high = declaration.min_position[k], declaration.max_position[k]
        for name in ("min_position", "max_position"):
            x = float(values[name][j])
            if not low <= x <= high:
                yield name, (f"{name} of joint {joint!r} is {x:g} m, beyond the axis's stroke: allowed [{low:g}, {high:g}] m "
                        "(the axis's min_position/max_position)")
        for name in LIMIT_NAMES:
            x = float(values[name][j])
            declared = None if name == "max_jerk" and declaration.max_jerk is None else getattr(declaration, name)[k]
            if declared is None:
                continue  # the axis has no jerk limit: any (0 included) holds
            if name == "max_jerk" and x == 0.0:
                yield name, (f"max_jerk of joint {joint!r} is 0 (no jerk limit) but the axis declares {declared:g} m/s^3: "
                        f"allowed (0, {declared:g}] m/s^3")
            elif not 0.0 < x <= declared:
                yield name, (f"{name} of joint {joint!r} is {x:g} {UNITS[name]}, beyond what the axis declares: allowed "
                        f"(0, {declared:g}] {UNITS[name]}")
