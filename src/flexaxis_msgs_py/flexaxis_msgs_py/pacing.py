"""Pacing of the servo loop, shared by every node of a graph.

- ``realtime``: the planner ticks on a wall-clock timer at servo rate;
- ``lockstep``: the next setpoint goes out when the encoder answers the last one
  (faster than real time, and nothing is dropped: see :mod:`flexaxis_msgs_py.qos`).
"""

from __future__ import annotations

PACINGS: tuple[str, ...] = ("realtime", "lockstep")


def require_pacing(pacing: str) -> str:
    """``pacing`` if it is one of :data:`PACINGS`, else ValueError naming the choices."""
    if pacing not in PACINGS:
        raise ValueError(f"pacing must be one of {list(PACINGS)}, got {pacing!r}")
    return pacing
