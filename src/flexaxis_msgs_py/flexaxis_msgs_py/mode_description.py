"""The machine's modes, per joint: one description read by the planner (to tune) and the axis (to ring).

Parameters (ROS parameters of both nodes, or one YAML file under ``/**``):

- ``frequency_hz``, ``damping_ratio``: one value for every joint, or one per joint;
- ``modes.<joint>.frequency_hz`` (list), ``modes.<joint>.damping_ratio`` (list, or one value): every
  mode of that joint, cascaded one filter per mode; given, they replace the two above for that joint;
- ``modes.<joint>.participation`` (list, or one value): the simulated axis's share of the tool's motion
  carried by each mode after the first (the first is the drive train's, the others structural modes of
  the load), each in [0, 1], summing to at most 1; default ``DEFAULT_PARTICIPATION`` each. The planner
  shapes every mode whatever its participation;
- ``mode_table.<joint>.position`` (m, strictly increasing), ``mode_table.<joint>.frequency_hz``,
  ``mode_table.<joint>.damping_ratio`` (one value, or one per position): the joint's first mode as a
  function of position, interpolated linearly and held beyond the table's ends (a beam whose mode drops
  as the carriage moves out). The other modes of the joint do not move.

Every value is checked here; a ValueError names the parameter and the rule.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from flexaxis_msgs_py.checks import require_damping, require_frequency, require_in_range
from flexaxis_msgs_py.runtime.parameters import Param

__all__ = ["ModeTable", "JointModes", "joint_modes_from_parameters", "mode_params",
           "MAX_MODES", "MAX_TABLE", "DEFAULT_PARTICIPATION"]

MAX_MODES = 8
"""Modes a joint may have (one filter each)."""
MAX_TABLE = 1000
"""Entries a position table may have."""
DEFAULT_PARTICIPATION = 0.3
"""Participation of a mode after the first when ``modes.<joint>.participation`` is not given."""

FrequencyDamping = tuple[float, float]


def _values(name: str, value: Any) -> list[Any]:
    if isinstance(value, (str, bytes)) or value is None:
        raise ValueError(f"{name} must be a number or a list of numbers, got {value!r}")
    if np.ndim(value) == 0:
        return [value]
    return list(value)


def _frequencies(name: str, value: Any, count: int | None = None) -> list[float]:
    values = [require_frequency(name, v) for v in _values(name, value)]
    _check_count(name, values, count)
    return values


def _dampings(name: str, value: Any, count: int) -> list[float]:
    values = [require_damping(name, v) for v in _values(name, value)]
    if len(values) == 1:
        return values * count
    _check_count(name, values, count)
    return values


def _participations(name: str, value: Any, count: int) -> list[float]:
    values = [require_in_range(name, v, 0.0, 1.0) for v in _values(name, value)]
    if len(values) == 1:
        values = values * count
    _check_count(name, values, count)
    total = math.fsum(values)
    if total > 1.0 + 1e-12:
        raise ValueError(f"{name} must sum to at most 1 (each mode's share of the tool's motion), got {total:g}")
    return values


def _check_count(name: str, values: Sequence[Any], count: int | None) -> None:
    if not values:
        raise ValueError(f"{name} must hold at least one value")
    if count is not None and len(values) != count:
        raise ValueError(f"{name} must hold 1 or {count} values, got {len(values)}")


@dataclass(frozen=True)
class ModeTable:
    """A mode that moves with position: (position_m[i], frequency_hz[i], damping_ratio[i]), positions increasing."""

    position_m: tuple[float, ...]
    frequency_hz: tuple[float, ...]
    damping_ratio: tuple[float, ...]

    @classmethod
    def checked(cls, prefix: str, position: Any, frequency_hz: Any, damping_ratio: Any) -> "ModeTable":
        """The table of parameters ``<prefix>.position``, ``.frequency_hz``, ``.damping_ratio``; ValueError names the one at fault."""
        name = f"{prefix}.position"
        raw = _values(name, position)
        if not 1 <= len(raw) <= MAX_TABLE:
            raise ValueError(f"{name} must hold 1 to {MAX_TABLE} positions, got {len(raw)}")
        positions = []
        for v in raw:
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(v):
                raise ValueError(f"{name} must hold finite numbers (m), got {v!r}")
            positions.append(float(v))
        if any(b <= a for a, b in zip(positions, positions[1:])):
            raise ValueError(f"{name} must be strictly increasing, got {positions}")
        freqs = _frequencies(f"{prefix}.frequency_hz", frequency_hz)
        if len(freqs) == 1:
            freqs = freqs * len(positions)
        _check_count(f"{prefix}.frequency_hz", freqs, len(positions))
        damps = _dampings(f"{prefix}.damping_ratio", damping_ratio, len(positions))
        return cls(tuple(positions), tuple(freqs), tuple(damps))

    def at(self, position_m: float) -> FrequencyDamping:
        """(frequency_hz, damping_ratio) at ``position_m``: linear between entries, held beyond the ends."""
        x = float(position_m)
        return (float(np.interp(x, self.position_m, self.frequency_hz)),
                float(np.interp(x, self.position_m, self.damping_ratio)))

    def frequency_range_hz(self, low_m: float, high_m: float) -> tuple[float, float]:
        """(lowest, highest) frequency the mode takes over the positions [low_m, high_m] (either order)."""
        lo, hi = sorted((float(low_m), float(high_m)))
        inside = [f for p, f in zip(self.position_m, self.frequency_hz) if lo < p < hi]
        ends = [self.at(lo)[0], self.at(hi)[0]]
        values = ends + inside
        return min(values), max(values)

    def with_entry(self, index: int, frequency_hz: float, damping_ratio: float) -> "ModeTable":
        """The same table with entry ``index`` replaced (checked)."""
        f = list(self.frequency_hz)
        z = list(self.damping_ratio)
        f[index] = require_frequency("frequency_hz", frequency_hz)
        z[index] = require_damping("damping_ratio", damping_ratio)
        return ModeTable(self.position_m, tuple(f), tuple(z))

    def nearest_index(self, position_m: float) -> int:
        """Index of the entry nearest ``position_m``."""
        return int(np.argmin(np.abs(np.asarray(self.position_m) - float(position_m))))


@dataclass(frozen=True)
class JointModes:
    """The modes of one joint: ``modes`` (each (frequency_hz, damping_ratio)), the first moved by ``table`` if any;
    ``participation``: each later mode's share of the tool's motion (what the simulated axis rings with)."""

    joint: str
    modes: tuple[FrequencyDamping, ...]
    table: ModeTable | None = None
    participation: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if not self.participation and len(self.modes) > 1:
            object.__setattr__(self, "participation", (DEFAULT_PARTICIPATION,) * (len(self.modes) - 1))
        if len(self.participation) != len(self.modes) - 1:
            raise ValueError(f"participation must hold one value per mode after the first ({len(self.modes) - 1}), "
                             f"got {len(self.participation)}")

    def at(self, position_m: float) -> tuple[FrequencyDamping, ...]:
        """The joint's modes with the carriage at ``position_m``."""
        if self.table is None:
            return self.modes
        return (self.table.at(position_m),) + self.modes[1:]

    @property
    def first(self) -> FrequencyDamping:
        return self.modes[0]


_MODE_PARAM_TEXT = {
    "modes.{j}.frequency_hz": "Every mode of joint {j}, Hz (one filter per mode, cascaded); replaces frequency_hz for that joint.",
    "modes.{j}.damping_ratio": "Damping ratio of each mode of joint {j} (one value, or one per mode).",
    "modes.{j}.participation": "Simulated axis: share of joint {j}'s tool motion carried by each mode after the first (structural modes of the load), each in [0, 1], summing to at most 1 (one value, or one per mode after the first; default 0.3).",
    "mode_table.{j}.position": "Positions of joint {j}'s mode table, m, strictly increasing.",
    "mode_table.{j}.frequency_hz": "Joint {j}'s first mode at each table position, Hz (interpolated, held beyond the ends).",
    "mode_table.{j}.damping_ratio": "Joint {j}'s first-mode damping ratio at each table position (one value, or one per position).",
}


def mode_params(joints: Sequence[str]) -> list[Param]:
    """The per-joint mode parameters of ``joints`` (unset by default; each a number or a list), with descriptors.

    ``joints=["<joint>"]`` gives the templates a ``--help`` lists.
    """
    return [Param(name.format(j=j), None, text.format(j=j), dynamic=True)
            for j in joints for name, text in _MODE_PARAM_TEXT.items()]


def _given(values: Mapping[str, Any], name: str) -> bool:
    v = values.get(name)
    return v is not None and not (np.ndim(v) == 1 and len(v) == 0)


def joint_modes_from_parameters(joints: Sequence[str], values: Mapping[str, Any]) -> list[JointModes]:
    """Every joint's modes from the parameters above (``values``: name -> value; absent or empty = not given).

    ValueError names the parameter and its rule: frequencies > 0, damping in [0, 1), one value or one per
    joint (per mode, per position), positions finite and strictly increasing, at most MAX_MODES modes.
    """
    joints = list(joints)
    count = len(joints)
    top_f = _frequencies("frequency_hz", values["frequency_hz"])
    if len(top_f) == 1:
        top_f = top_f * count
    _check_count("frequency_hz", top_f, count)
    top_z = _dampings("damping_ratio", values["damping_ratio"], count)
    result = []
    for i, joint in enumerate(joints):
        f_name, z_name = f"modes.{joint}.frequency_hz", f"modes.{joint}.damping_ratio"
        p_name = f"modes.{joint}.participation"
        participation: list[float] = []
        if _given(values, f_name):
            freqs = _frequencies(f_name, values[f_name])
            if len(freqs) > MAX_MODES:
                raise ValueError(f"{f_name} must hold 1 to {MAX_MODES} modes, got {len(freqs)}")
            damps = _dampings(z_name, values[z_name], len(freqs)) if _given(values, z_name) else [top_z[i]] * len(freqs)
            modes = tuple(zip(freqs, damps))
            if _given(values, p_name):
                if len(freqs) == 1:
                    raise ValueError(f"{p_name} is given for a joint of one mode (it weighs the modes after the first)")
                participation = _participations(p_name, values[p_name], len(freqs) - 1)
        elif _given(values, z_name) or _given(values, p_name):
            raise ValueError(f"{z_name if _given(values, z_name) else p_name} is given without {f_name}")
        else:
            modes = ((top_f[i], top_z[i]),)
        prefix = f"mode_table.{joint}"
        table_names = [f"{prefix}.position", f"{prefix}.frequency_hz", f"{prefix}.damping_ratio"]
        given = [_given(values, n) for n in table_names]
        table = None
        if given[0] or given[1]:
            if not (given[0] and given[1]):
                missing = table_names[0] if not given[0] else table_names[1]
                raise ValueError(f"{missing} is required with the other {prefix} parameters")
            damping = values[table_names[2]] if given[2] else [modes[0][1]]
            table = ModeTable.checked(prefix, values[table_names[0]], values[table_names[1]], damping)
        elif given[2]:
            raise ValueError(f"{table_names[2]} is given without {table_names[0]} and {table_names[1]}")
        result.append(JointModes(joint, modes, table, tuple(participation)))
    return result
