"""What the monitor takes of the planner's events on ``flexaxis/planner_status`` (pure, no ROS).

The monitor node asks, in this order, before any other work on a message:

1. :meth:`PlannerEventGate.size_refusal`: the message's CDR size against :func:`max_event_bytes` of
   the joints (before it is decoded: a 20 000-joint fake is 3.5 MB and cost 54 s of measuring);
2. the publisher (:func:`flexaxis_msgs_py.trust.publisher_refusal`: only while the configured
   ``planner_node`` alone publishes on the topic);
3. for a ``move_started``, :meth:`PlannerEventGate.start_refusal`: its joints are the configured
   ones, by name and order (a 3-joint fake on a 1-joint graph raised an IndexError), and its start
   stamp is on the grid of the setpoint stream the monitor receives (the last setpoint's stamp plus a
   whole number of periods: a fake stamped with the wall clock made a report of a move that never
   happened). How far from the last setpoint is not judged: a monitor stopped or starved for a while
   takes a real move's start long after the last setpoint it handled;
4. for a ``move_finished``, :meth:`PlannerEventGate.finished_refusal`: of the move being measured,
   and the first for it (a fake one replaced the real late-tick counts by zeros).

Each refusal is counted by reason (:data:`EVENT_REFUSALS`, in the monitor's heartbeat as
``planner_events_refused_<reason>``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from flexaxis_msgs_py.moves import MoveStart

EVENT_BASE_BYTES = 16_384
"""A planner status's size apart from its joints, bytes, with margin (a heartbeat is about 2 kB)."""
EVENT_BYTES_PER_JOINT = 2_048
"""A planner status's size per joint, bytes, with margin (a move_started grows by about 170 B per joint
with two modes; tuning holds every mode of a joint, names up to 64 characters)."""
UNKNOWN_JOINTS = 16
"""Joints the size cap allows while the monitor knows none yet (no ``joints`` parameter, no setpoint seen)."""
EVENT_REFUSALS = ("size", "publisher", "joints", "off_stream", "finished_other_move", "finished_again")


def max_event_bytes(joints_count: int) -> int:
    """The largest planner status the monitor decodes for ``joints_count`` joints, bytes."""
    return EVENT_BASE_BYTES + EVENT_BYTES_PER_JOINT * max(int(joints_count), 1)


class PlannerEventGate:
    """The checks of the module docstring, with the monitor's joints (configured, or the setpoint stream's)."""

    def __init__(self, joints: Sequence[str] | None = None) -> None:
        self.joints: tuple[str, ...] | None = tuple(joints) if joints else None
        self.counts = dict.fromkeys(EVENT_REFUSALS, 0)
        self.taken = 0  # planner statuses past the size and publisher checks
        self.last_finished = -1  # the move of the last move_finished taken
        self._finished: set[tuple[int, int]] = set()  # (move id, start stamp) of the move_finished taken

    def saw_joints(self, names: Sequence[str]) -> None:
        """The setpoint stream's joints: the monitor's joints when no parameter names them."""
        if self.joints is None and names:
            self.joints = tuple(names)

    @property
    def max_bytes(self) -> int:
        return max_event_bytes(UNKNOWN_JOINTS if self.joints is None else len(self.joints))

    def refuse(self, code: str) -> None:
        self.counts[code] += 1

    def size_refusal(self, size: int) -> str | None:
        if size > self.max_bytes:
            return (f"planner status of {size} bytes is over the {self.max_bytes} bytes of "
                    f"{'unknown joints' if self.joints is None else f'{len(self.joints)} joint(s)'}: not decoded")
        return None

    def start_refusal(self, move: MoveStart, last_setpoint_ns: int | None = None,
                      period_ns: int | None = None) -> tuple[str, str] | None:
        """(code, reason) of a move_started not to be measured, or None. ``last_setpoint_ns`` and ``period_ns``:
        the setpoint stream's last stamp and period (None while no setpoint was received: the stamp is not judged)."""
        if self.joints is None:
            return "joints", f"move {move.move_id} announced before the monitor knows its joints (no joints parameter, no setpoint yet)"
        if tuple(move.joint_names) != self.joints:
            names = ",".join(move.joint_names[:4]) + (f",... ({len(move.joint_names)})" if len(move.joint_names) > 4 else "")
            return "joints", f"move {move.move_id} names joints [{names[:120]}], the monitor measures {list(self.joints)}"
        if last_setpoint_ns is None or not period_ns:
            return None
        offset = move.start_ns - last_setpoint_ns
        if offset % period_ns:
            return "off_stream", (f"move {move.move_id} starts at {move.start_ns} ns, off the setpoint stream's "
                                  f"{period_ns} ns grid ({offset % period_ns} ns past a tick)")
        return None

    def finished_refusal(self, values: Mapping[str, Any], moves: Sequence[MoveStart]) -> tuple[str, str] | None:
        """(code, reason) of a move_finished not to be used, or None (it is then marked: the first is the only one).

        ``moves``: the move being measured and those whose report waits for their move_finished (a preempted move's
        comes just after the next move's move_started)."""
        raw = values.get("finished_move_id")
        try:
            move_id = int(str(raw))
        except ValueError:
            return "finished_other_move", f"move_finished names no move ({str(raw)[:40]!r})"
        move = next((m for m in moves if m.move_id == move_id), None)
        if move is None:
            return "finished_other_move", (f"move_finished of move {move_id}, not of a move being measured "
                                           f"({', '.join(str(m.move_id) for m in moves) or 'none'})")
        if (move_id, move.start_ns) in self._finished:
            return "finished_again", f"a second move_finished of move {move_id}: the first one's counts stay"
        self._finished.add((move_id, move.start_ns))
        self.last_finished = move_id
        while len(self._finished) > 64:
            self._finished.discard(min(self._finished, key=lambda k: k[1]))
        return None

    def as_values(self) -> dict[str, int]:
        return {"planner_events_taken": self.taken, "last_move_finished": self.last_finished, **{f"planner_events_refused_{code}": n for code, n in self.counts.items()}}
