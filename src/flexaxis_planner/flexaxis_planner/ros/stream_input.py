"""The planner's command-stream input (parameter ``input``), pure: messages in, one checked setpoint per tick out.

``input`` is ``goals`` (``flexaxis/goal``, the default), ``stream_forward_command`` (``std_msgs/Float64MultiArray``
on ``stream_topic``, one position per joint in the order of ``joints``) or ``stream_joint_trajectory``
(one-point ``trajectory_msgs/JointTrajectory`` messages on ``stream_topic``, as MoveIt Servo publishes: joints by
name, in any order, exactly the planner's joints).

- **Bounded work per message.** :meth:`StreamInput.offer` (the subscription's callback) reads a message's sizes
  before its values and checks at most one value per joint; a good command replaces the one waiting, so a flood
  costs one check per message and one command per tick (``stream_superseded`` counts the replaced ones).
- **Refusals** are counted by kind (:data:`STREAM_REFUSALS`): ``malformed`` (wrong length, not one point),
  ``unknown_joints`` (names that are not the planner's joints, or repeated), ``not_finite``, ``out_of_stroke``;
  a refused command is never passed on, the stream goes on with the last good one.
- **Each tick** the waiting command, if any, is taken by the :class:`~flexaxis_planner.command_stream.CommandStream`
  (held one command period late, tracked within v_max and a_max, shaped by each joint's FIR of the law's filter),
  and the shaped setpoint goes through the same last check as a goal's (:class:`~flexaxis_planner.safe_stream.SafeStream`):
  a setpoint that would leave the envelope is withheld and the output stops within the limits (the law's halt),
  after which the stream starts again, at rest where the stop ended.
- **Segments**: the output leaving rest opens a segment, its return to rest (x on its command for a whole filter
  length, so p constant and v = a = 0 exactly from then on) closes it: the node announces it as a move
  (``move_started``, start on the first setpoint off rest, duration to the first setpoint of the rest, the targets
  where it rests; announced one filter length after the rest began, when it is sure) and
  finishes it (``move_finished``), so the monitor measures the residual after the stream stopped.
- **Stale**: no command for ``stream_timeout_s`` (or none yet); the output holds the last command and settles.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from flexaxis_msgs_py.runtime.parameters import Config, per_joint
from flexaxis_planner.command_stream import COMMAND_REFUSALS, CommandStream
from flexaxis_planner.envelope import Envelope
from flexaxis_planner.filters.stream import aligned_taps, filter_taps
from flexaxis_planner.laws import build_motion
from flexaxis_planner.safe_stream import SafeStream
from flexaxis_planner.streamer import SetpointStreamer

__all__ = ["GOALS", "INPUTS", "STREAM_INPUTS", "STREAM_REFUSALS", "Segment", "StreamInput", "StreamSource",
           "stream_taps", "limit_extras"]

GOALS = "goals"
STREAM_INPUTS = ("stream_forward_command", "stream_joint_trajectory")
INPUTS = (GOALS, *STREAM_INPUTS)
STREAM_REFUSALS = (*COMMAND_REFUSALS, "unknown_joints")
STARTED, FINISHED, STALE, RESUMED = "segment_started", "segment_finished", "stale", "resumed"


def stream_taps(streamer: SetpointStreamer, start: np.ndarray) -> tuple[list[np.ndarray], dict[str, Any]]:
    """Each joint's FIR taps of the streamer's law (the law's filter tuned where the stream starts; ``[1]`` for a
    law without one; every joint delayed alike, ``aligned_taps``) and the motion's metadata (its tunings).
    ValueError for a filter with negative impulses."""
    motion = build_motion(streamer.law, start, start, streamer.limits.per_joint(start.size), streamer.modes,
                          streamer.options)
    taps = []
    for j in range(start.size):
        filt = motion.filter_of(j)
        t = np.array([1.0]) if filt is None else filter_taps(filt, streamer.dt)
        if np.any(t < 0.0):
            raise ValueError(f"law must have a positive filter for a command stream (input), got {streamer.law!r}: "
                             "negative impulses would carry the stream beyond its velocity and acceleration limits")
        taps.append(t)
    return aligned_taps(taps), motion.metadata


def limit_extras(config: Config, joints: Sequence[str]) -> dict[str, str]:
    """The limits a move_started event carries (per joint, comma separated)."""
    return {name: ",".join(repr(float(v)) for v in per_joint(config[name], joints, name))
            for name in ("max_velocity", "max_acceleration", "max_jerk")}


class StreamSource:
    """A :class:`CommandStream` as the last check's streamer (``tick``, ``dt``, ``goal``, ``is_moving``, ``step``,
    ``halt``); a halt is the law's stop (``SetpointStreamer.halt``), after which a fresh stream starts at rest."""

    def __init__(self, streamer: SetpointStreamer, taps: list[np.ndarray], start: np.ndarray, stale_after_s: float) -> None:
        self.stop = streamer  # idle; plans only the halt
        self.taps, self.stale_after_s = taps, stale_after_s
        self.dt = streamer.dt
        self.tick = 0
        self.halting = False
        self.stream = self._fresh(start)

    def _fresh(self, start: np.ndarray) -> CommandStream:
        assert self.stop.envelope is not None
        return CommandStream(self.stop.envelope, self.dt, self.taps, start, self.stale_after_s)

    @property
    def goal(self) -> np.ndarray:
        return self.stop.goal if self.halting else self.stream.target.copy()

    @property
    def is_moving(self) -> bool:
        return self.halting or not self.stream.held

    def step(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        self.tick += 1
        if self.halting:
            p, v, a = self.stop.step()
            if not self.stop.is_moving:
                self.halting = False
                self.stream = self._fresh(self.stop.goal)
            return p, v, a
        self.stop.step()  # the stop's tick follows (its halt withdraws the last one)
        p, v, a = self.stream.step()
        return p, v, a

    def halt(self, state: np.ndarray) -> None:
        """The last check withheld the setpoint just stepped: stop from ``state`` as a goal's move would."""
        self.tick -= 1
        self.stop.halt(state)
        self.halting = True


@dataclass(frozen=True)
class Segment:
    """A stream segment from rest to rest: node ticks of its first setpoint off rest and first back at rest."""

    start_tick: int
    end_tick: int
    targets: np.ndarray


class StreamInput:
    """Messages in (:meth:`offer`), one checked setpoint per tick out (:meth:`step`); counts and segments (module docs)."""

    def __init__(self, kind: str, joints: Sequence[str], streamer: SetpointStreamer, start: Sequence[float],
                 stale_after_s: float, metadata: dict[str, Any] | None = None, taps: list[np.ndarray] | None = None) -> None:
        if kind not in STREAM_INPUTS:
            raise ValueError(f"input must be one of {list(STREAM_INPUTS)} for a command stream, got {kind!r}")
        self.kind = kind
        self.joints = tuple(joints)
        self._index = {name: j for j, name in enumerate(self.joints)}
        held = np.asarray(start, dtype=float)
        if taps is None:
            taps, metadata = stream_taps(streamer, held)
        self.metadata = metadata or {}
        self.source = StreamSource(streamer, taps, held, stale_after_s)
        assert streamer.envelope is not None
        self.envelope: Envelope = streamer.envelope
        self.safe = SafeStream(self.source, self.envelope)  # type: ignore[arg-type]  # duck-typed streamer
        self.rest_ticks = max(t.size for t in taps) + 1  # held this long: p constant, v = a = 0 exactly
        self._held_for = self.rest_ticks
        self._start_tick: int | None = None
        self._still: tuple[int, list[float]] | None = None  # (first tick, position) of the setpoints at rest
        self.pending: np.ndarray | None = None
        self.received = self.accepted = self.superseded = 0
        self.refused = dict.fromkeys(STREAM_REFUSALS, 0)
        self._stale = True

    # --- messages -------------------------------------------------------------------------------
    def offer(self, msg: Any) -> tuple[str, str] | None:
        """A message of the stream: kept for the next tick, or (kind, reason) of its refusal (counted)."""
        self.received += 1
        found = self._positions(msg)
        if not isinstance(found, tuple):
            found = self.source.stream.check(found)
        if isinstance(found, tuple):
            self.refused[found[0]] += 1
            return found
        if self.pending is not None:
            self.superseded += 1
        self.pending = found
        return None

    def _positions(self, msg: Any) -> Any:
        """The message's positions in the order of ``joints`` (not yet checked), or (kind, reason)."""
        if self.kind == "stream_forward_command":
            return msg.data
        points = msg.points
        if len(points) != 1:
            return "malformed", f"a stream's JointTrajectory must hold one point, got {len(points)}"
        names = msg.joint_names
        if len(names) != len(self.joints):
            return "unknown_joints", f"a command names {len(names)} joint(s), the planner has {list(self.joints)}"
        order = [self._index.get(name, -1) for name in names]
        if sorted(order) != list(range(len(self.joints))):
            return "unknown_joints", (f"a command names joints {[str(n)[:40] for n in names]}, it must name each of "
                                      f"{list(self.joints)} once")
        positions = points[0].positions
        if len(positions) != len(order):
            return "malformed", f"a command point has {len(positions)} position(s) for {len(order)} joint(s)"
        values = np.empty(len(order))
        try:
            values[order] = np.asarray(positions, dtype=float)
        except (TypeError, ValueError):
            return "malformed", "a command must be one number per joint"
        return values

    # --- ticks ----------------------------------------------------------------------------------
    def step(self, node_tick: int) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], list[str], Segment | None]:
        """Node tick ``node_tick``: the waiting command taken, the setpoint (through the last check), the events
        (:data:`STARTED`, :data:`FINISHED`, :data:`STALE`, :data:`RESUMED`) and the segment it finished, if any."""
        events: list[str] = []
        if self.pending is not None and not self.source.halting:
            command, self.pending = self.pending, None
            self.source.stream.take(command)  # checked on arrival, against the same envelope
            self.accepted += 1
        stale = self.source.stream.stale()  # this tick's: the commands taken up to it
        if stale != self._stale:
            self._stale = stale
            events.append(STALE if stale else RESUMED)
        setpoint = self.safe.step()
        p, v, a = setpoint
        position = p.tolist()  # plain floats: a few joints, checked every tick
        if any(v.tolist()) or any(a.tolist()):
            self._still = None
        elif self._still is None or position != self._still[1]:
            self._still = (node_tick, position)  # a run of equal setpoints at rest begins here
        segment = None
        if self.source.is_moving:
            if self._start_tick is None:
                self._start_tick = node_tick
                events.append(STARTED)
            self._held_for = 0
        else:
            self._held_for += 1
            if self._start_tick is not None and self._held_for >= self.rest_ticks and self._still is not None:
                segment = Segment(self._start_tick, self._still[0], p.copy())  # x still for a whole FIR: for good
                self._start_tick = None
                events.append(FINISHED)
        return setpoint, events, segment

    @property
    def moving(self) -> bool:
        """A segment is open (the output is off rest)."""
        return self._start_tick is not None

    @property
    def stale(self) -> bool:
        return self._stale

    @property
    def held_position(self) -> np.ndarray:
        """Where the output rests (the last setpoint sent)."""
        return self.safe.last[0].copy()

    def values(self) -> dict[str, Any]:
        """The heartbeat's stream values."""
        return {"input": self.kind, "stream_stale": self._stale, "stream_moving": self.moving,
                "stream_received": self.received, "stream_accepted": self.accepted,
                "stream_superseded": self.superseded, **{f"stream_refused_{k}": n for k, n in self.refused.items()}}
