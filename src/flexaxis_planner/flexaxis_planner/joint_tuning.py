"""Per-joint tuning of one move: each joint's modes (one filter per mode, cascaded) and its law options.

The ``mode`` argument of ``plan`` and ``SetpointStreamer`` (``ModeSpec``) is one of:

- a ``Mode``, or a sequence of ``Mode``: shared by every joint (several modes cascade, one filter each);
- ``PerJoint(entries)``, or a sequence holding at least one sequence (e.g. ``[[m_x], [m_y1, m_y2], m_z]``):
  one entry per joint, each a ``Mode`` or a sequence of ``Mode``;
- a sequence of ``JointModes`` (``flexaxis_msgs_py.mode_description``), one per joint: each joint is
  tuned to its modes at its own end point, ``JointModes.at(target_j)`` (the residual vibration happens
  there); for ``si`` on a joint with a position table, the band also covers the frequency range the
  joint crosses (``ModeTable.frequency_range_hz(start_j, target_j)``), widened to the insensitivity band
  (± ``band_fraction``, or ``band_hz``) around the end point's frequency: robust over the range where the
  law allows it;
- None, for the unfiltered laws.

Options in ``PER_JOINT_OPTIONS`` take one value for every joint or a list with one value per joint
(``band_hz``: one (low, high) pair, or one pair per joint).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Union

import numpy as np

from flexaxis_msgs_py.mode_description import JointModes
from flexaxis_planner.filters.shapers import DEFAULT_BAND_FRACTION
from flexaxis_planner.law_table import law_row
from flexaxis_planner.machine import Mode

__all__ = ["PerJoint", "JointTuning", "ModeSpec", "PER_JOINT_OPTIONS", "joint_tunings", "shared_tuning",
           "modes_of_joint"]

PER_JOINT_OPTIONS: tuple[str, ...] = ("jerk_multiple", "tolerance", "band_fraction", "band_hz")


@dataclass(frozen=True)
class PerJoint:
    """One entry per joint, each a ``Mode`` or a sequence of ``Mode`` (that joint's cascade)."""

    entries: tuple[Mode | tuple[Mode, ...], ...]

    def __init__(self, entries: Sequence[Mode | Sequence[Mode]]) -> None:
        object.__setattr__(self, "entries", tuple(e if isinstance(e, Mode) else tuple(e) for e in entries))


ModeSpec = Union[Mode, Sequence[Mode], PerJoint, Sequence[Sequence[Mode]], Sequence[JointModes], None]


@dataclass(frozen=True)
class JointTuning:
    """What one joint's filter is designed for: its modes and its law options.

    ``first_band_hz``: the SI band of the first mode when it moves with position (the others keep ``options``).
    """

    modes: tuple[Mode, ...]
    options: dict[str, Any]
    first_band_hz: tuple[float, float] | None = None

    def mode_options(self) -> list[dict[str, Any]]:
        """The shaper options of each mode."""
        per = [dict(self.options) for _ in self.modes]
        if self.first_band_hz is not None and per:
            per[0].pop("band_fraction", None)
            per[0]["band_hz"] = self.first_band_hz
        return per


def modes_of_joint(name: str, entry: Any) -> tuple[Mode, ...]:
    """One joint's entry (a Mode or a sequence of Mode) as a tuple of Mode."""
    modes = (entry,) if isinstance(entry, Mode) else tuple(entry)
    for m in modes:
        if not isinstance(m, Mode):
            raise ValueError(f"{name} must be a Mode or a sequence of Mode, got {type(m).__name__}")
    return modes


def _is_sequence(value: Any) -> bool:
    return isinstance(value, (list, tuple)) or (isinstance(value, np.ndarray) and value.dtype == object)


def _option_per_joint(name: str, value: Any, count: int) -> list[Any] | None:
    """The per-joint values of option ``name``, or None when it is one value for every joint."""
    if name == "band_hz":
        if not _is_sequence(value) or not value or not all(_is_sequence(v) or isinstance(v, np.ndarray) for v in value):
            return None
    elif np.ndim(value) == 0:
        return None
    values = list(value)
    if len(values) != count:
        raise ValueError(f"{name} must hold one value for every joint or one per joint ({count}), got {len(values)}")
    return values


def _split_options(options: dict[str, Any], count: int) -> list[dict[str, Any]]:
    per = [dict(options) for _ in range(count)]
    for name in PER_JOINT_OPTIONS:
        if name not in options:
            continue
        values = _option_per_joint(name, options[name], count)
        if values is not None:
            for j, v in enumerate(values):
                per[j][name] = v
    return per


def _robust_band(options: dict[str, Any], low_hz: float, high_hz: float, frequency_hz: float) -> tuple[float, float]:
    """The band covering [low_hz, high_hz] and the insensitivity band of ``options`` around ``frequency_hz``."""
    band = options.get("band_hz")
    if band is None:
        fraction = options.get("band_fraction")
        fraction = DEFAULT_BAND_FRACTION if fraction is None else float(fraction)
        band = (frequency_hz * (1.0 - fraction), frequency_hz * (1.0 + fraction))
    return min(float(band[0]), low_hz), max(float(band[1]), high_hz)


def joint_tunings(law: str, mode: ModeSpec, start: np.ndarray, target: np.ndarray,
                  options: dict[str, Any]) -> list[JointTuning]:
    """Each joint's modes and options for the move ``start`` → ``target`` (module docs); ValueError names the fault."""
    count = int(np.size(start))
    per_options = _split_options(options, count)
    if mode is None:
        return [JointTuning((), o) for o in per_options]
    if isinstance(mode, Mode):
        return [JointTuning((mode,), o) for o in per_options]
    if isinstance(mode, PerJoint):
        entries: list[Any] = list(mode.entries)
    else:
        items = list(mode)
        if items and all(isinstance(m, JointModes) for m in items):
            return _from_joint_modes(law, items, start, target, per_options)
        if all(isinstance(m, Mode) for m in items):
            shared = tuple(items)
            return [JointTuning(shared, o) for o in per_options]
        entries = items
    if len(entries) != count:
        raise ValueError(f"mode must hold one entry per joint ({count}), got {len(entries)}")
    return [JointTuning(modes_of_joint(f"mode[{j}]", e), o) for j, (e, o) in enumerate(zip(entries, per_options))]


def _from_joint_modes(law: str, items: list[JointModes], start: np.ndarray, target: np.ndarray,
                      per_options: list[dict[str, Any]]) -> list[JointTuning]:
    if len(items) != len(per_options):
        raise ValueError(f"mode must hold one JointModes per joint ({len(per_options)}), got {len(items)}")
    tunings = []
    for jm, s, g, opts in zip(items, np.atleast_1d(start), np.atleast_1d(target), per_options):
        modes = tuple(Mode(f, z) for f, z in jm.at(float(g)))
        band = None
        if law_row(law).takes_band and jm.table is not None:
            low, high = jm.table.frequency_range_hz(float(s), float(g))
            band = _robust_band(opts, low, high, modes[0].frequency_hz)
        tunings.append(JointTuning(modes, opts, band))
    return tunings


def shared_tuning(tunings: list[JointTuning]) -> JointTuning | None:
    """The one tuning every joint has (then the move is planned as with a shared mode), else None."""
    first = tunings[0]
    for t in tunings[1:]:
        if t.modes != first.modes or t.first_band_hz != first.first_band_hz or not _same_options(t.options, first.options):
            return None
    return first


def _same_options(a: dict[str, Any], b: dict[str, Any]) -> bool:
    if a.keys() != b.keys():
        return False
    return all(np.array_equal(np.asarray(a[k], dtype=object), np.asarray(b[k], dtype=object)) for k in a)
