"""Two runs' move values, compared bit for bit (NaN equals NaN): is a run reproducible?

Wall-clock stamps (``start_stamp_ns``) differ between runs by nature and are left out;
every other value of a move, nested ones included, must be identical.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Mapping, Sequence
from typing import Any

STAMP_KEYS = frozenset({"start_stamp_ns"})
"""Keys that hold wall-clock stamps, not results."""


def identical(a: Any, b: Any) -> bool:
    """Bit-identical values: floats by their IEEE bytes (NaN equals NaN), mappings key by key."""
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return not differing_keys(a, b)
    if isinstance(a, float) and isinstance(b, float):
        return struct.pack("<d", a) == struct.pack("<d", b) or (math.isnan(a) and math.isnan(b))
    return type(a) is type(b) and a == b


def differing_keys(a: Mapping[str, Any], b: Mapping[str, Any]) -> list[str]:
    """Keys (stamps left out; nested ones as ``outer.inner``) on one side only or not identical."""
    found = []
    for k in sorted((set(a) | set(b)) - STAMP_KEYS):
        if k in a and k in b and isinstance(a[k], Mapping) and isinstance(b[k], Mapping):
            found += [f"{k}.{inner}" for inner in differing_keys(a[k], b[k])]
        elif k not in a or k not in b or not identical(a[k], b[k]):
            found.append(k)
    return found


def _value(move: Mapping[str, Any], dotted: str) -> Any:
    for part in dotted.split("."):
        move = move.get(part) if isinstance(move, Mapping) else None
    return move


def differing_moves(first: Sequence[Mapping[str, Any]], second: Sequence[Mapping[str, Any]]) -> list[str]:
    """One line per move (law, case) whose values differ between two ``summary.json`` move lists."""
    def by_key(moves: Sequence[Mapping[str, Any]]) -> dict[tuple[Any, Any, Any], Mapping[str, Any]]:
        return {(m.get("move_id", m.get("monitor", {}).get("move_id")), m.get("law"), m.get("case")): m for m in moves}

    a, b = by_key(first), by_key(second)
    lines = [f"move {k[0]} {k[1]} {k[2]}: only in the {'first' if k in a else 'second'} run" for k in sorted(set(a) ^ set(b), key=str)]
    for key in sorted(set(a) & set(b), key=str):
        keys = differing_keys(a[key], b[key])
        if keys:
            lines.append(f"move {key[0]} {key[1]} {key[2]}: " + ", ".join(f"{k} {_value(a[key], k)!r} != {_value(b[key], k)!r}" for k in keys))
    return lines
