"""The drive side's guard on every axis input (pure, no ROS): continuity, a controlled stop, a resume
only where the axis is.

Every command that reaches the plant, whatever the input (``flexaxis`` setpoints, ``forward_command``
positions, the ``joint_trajectory`` interpolation), passes one :class:`DriveGuard`:

- Values: inside the stroke and the limits with the margins of
  :mod:`~flexaxis_sim.nodes.setpoint_guard` (``POSITION_MARGIN``, ``LIMIT_MARGIN``).
- Continuity, between consecutive commands: the finite differences over the stamp step h = n·dt
  (n servo periods since the last command), v = (p − p_last)/h and a = (v − v_last)/((h_last + h)/2)
  (between the two steps' midpoints), within ``CONTINUITY_MARGIN`` times the machine's max_velocity
  and max_acceleration; and the axis must still be able to stop inside the stroke from it at
  ``LIMIT_MARGIN`` times max_acceleration. A setpoint ten times the stroke, a step with v = a = 0 or a
  restarted planner's jump all fail it however plausible their own fields are. A bridged gap (n > 1,
  setpoints lost on the way) is commanded as the straight line to the new setpoint (its velocity and
  acceleration fields too): its velocity is
  bounded as above, its corners change velocity within one tick (n times the bound at most).
- After a refusal, or a lost stream, the axis stops under control from its current commanded
  state (:class:`ControlledStop`: deceleration within max_acceleration, jerk-limited when the axis
  has a jerk limit, never past the stroke) and holds. It takes a stream again only when its first
  setpoint continues the held position at rest by the same bounds (|p − p_held| ≤
  ``CONTINUITY_MARGIN``·max_acceleration·dt², 8 µm at 4 m/s² and 1 kHz): a refused stream is never
  resumed by a jump.

Each refusal is counted by its reason (:data:`COUNT_KEYS`), as are the stops, the lost streams and
the resumes; the node reports the counts in its status.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum

import numpy as np

from flexaxis_sim.nodes.setpoint_guard import LIMIT_MARGIN, POSITION_MARGIN, PhysicalBounds

CONTINUITY_MARGIN = 2.0
"""Finite-difference velocity and acceleration between consecutive commands accepted up to this
multiple of max_velocity and max_acceleration (the values' own ``LIMIT_MARGIN``)."""
STOP_MAX_TICKS = 1_000_000
"""A stop never takes more ticks than this (a last resort: it ends at rest where it is)."""

REFUSED_OUT_OF_STROKE = "refused_out_of_stroke"
REFUSED_OVER_LIMIT = "refused_over_limit"
REFUSED_DISCONTINUOUS = "refused_discontinuous"
REFUSED_SECOND_PUBLISHER = "refused_second_publisher"
REFUSED_MALFORMED = "refused_malformed"
CONTROLLED_STOPS = "controlled_stops"
STREAMS_LOST = "streams_lost"
STREAMS_RESUMED = "streams_resumed"
REFUSAL_KEYS = (REFUSED_OUT_OF_STROKE, REFUSED_OVER_LIMIT, REFUSED_DISCONTINUOUS, REFUSED_SECOND_PUBLISHER, REFUSED_MALFORMED)
COUNT_KEYS = (*REFUSAL_KEYS, CONTROLLED_STOPS, STREAMS_LOST, STREAMS_RESUMED)
"""The counts of the axis status, each a key of ``DriveGuard.counts``."""


class GuardMode(Enum):
    FOLLOWING = "following"
    STOPPING = "stopping"
    HOLDING = "holding"


@dataclass(frozen=True)
class Command:
    """What the plant receives for one servo tick."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


@dataclass(frozen=True)
class Refusal:
    """Why a command was refused: its count key and a one-line reason."""

    key: str
    reason: str


class ControlledStop:
    """From (p, v, a) to rest: deceleration within max_acceleration (jerk-limited when ``max_jerk`` is
    given), never past the stroke.

    Per joint and tick, without a jerk limit the velocity falls by at most a_s·dt; with one the
    acceleration moves toward −sign(v)·a_s (or back to 0 once the velocity left would be used up by
    that ramp, a²/2J) by at most J·dt. a_s is max_acceleration, raised (up to ``LIMIT_MARGIN`` times
    it) only when the stroke's end would otherwise be passed; the position is clamped to the stroke
    (with ``POSITION_MARGIN``) as the last resort: an end stop.
    """

    def __init__(self, bounds: PhysicalBounds, dt: float, position: Sequence[float], velocity: Sequence[float],
                 acceleration: Sequence[float], max_jerk: np.ndarray | None = None) -> None:
        self.bounds, self.dt, self.max_jerk = bounds, float(dt), max_jerk
        self.p = np.array(position, dtype=float)
        self.v = np.array(velocity, dtype=float)
        self.a = np.array(acceleration, dtype=float) if max_jerk is not None else np.zeros_like(self.p)
        margin = POSITION_MARGIN * (bounds.high - bounds.low)
        self.low, self.high = bounds.low - margin, bounds.high + margin
        self.ticks = 0

    @property
    def at_rest(self) -> bool:
        return bool(np.all(self.v == 0.0) and np.all(self.a == 0.0))

    def step(self) -> Command:
        """The next tick's command (at rest: the held position)."""
        dt, amax = self.dt, self.bounds.max_acceleration
        self.ticks += 1
        if self.ticks > STOP_MAX_TICKS:
            self.v[:], self.a[:] = 0.0, 0.0
        s = np.sign(self.v + (self.a * np.abs(self.a) / (2 * self.max_jerk) if self.max_jerk is not None else 0.0))
        room = np.where(s > 0, self.high - self.p, self.p - self.low)
        with np.errstate(divide="ignore"):
            needed = np.where(room > 0, self.v**2 / (2 * np.maximum(room, 0.0)), np.inf)
        a_s = np.clip(needed, amax, LIMIT_MARGIN * amax)
        v0, a0 = self.v.copy(), self.a.copy()
        if self.max_jerk is None:
            dv = np.minimum(np.abs(v0), a_s * dt)
            v1 = v0 - np.sign(v0) * dv
            a1 = (v1 - v0) / dt
            p1 = self.p + 0.5 * (v0 + v1) * dt
            self.a = np.zeros_like(a0)  # no jerk limit: the next tick's deceleration starts afresh
        else:
            jdt = self.max_jerk * dt
            ramp_left = s * (v0 + a0 * np.abs(a0) / (2 * self.max_jerk))  # velocity left after a ramp to a = 0
            target = np.where(ramp_left > jdt * dt, -s * a_s, 0.0)
            a1 = a0 + np.clip(target - a0, -jdt, jdt)
            v1 = v0 + 0.5 * (a0 + a1) * dt
            crossed = (np.sign(v1) != np.sign(v0)) & (v0 != 0.0) | (np.abs(v1) <= jdt * dt) & (np.abs(a1) <= jdt)
            p1 = self.p + 0.5 * (v0 + np.where(crossed, 0.0, v1)) * dt
            v1 = np.where(crossed, 0.0, v1)
            a1 = np.where(crossed, 0.0, a1)
            self.a = a1
        clamped = (p1 < self.low) | (p1 > self.high)
        self.p = np.clip(p1, self.low, self.high)
        self.v = np.where(clamped, 0.0, v1)
        if self.max_jerk is not None:
            self.a = np.where(clamped, 0.0, self.a)
        return Command(self.p.copy(), self.v.copy(), np.where(clamped, 0.0, a1))


class DriveGuard:
    """The commands of one axis: each setpoint accepted, or refused and replaced by a controlled stop."""

    def __init__(self, bounds: PhysicalBounds, dt: float, position: Sequence[float],
                 max_jerk: np.ndarray | None = None) -> None:
        self.dt, self.max_jerk = float(dt), max_jerk
        self.bounds = bounds
        n = len(bounds.joints)
        self.position = np.array(position, dtype=float)  # the last command the plant received
        self.velocity = np.zeros(n)  # its finite-difference velocity
        self.acceleration = np.zeros(n)
        self.mode = GuardMode.HOLDING
        self.counts = dict.fromkeys(COUNT_KEYS, 0)
        self._step_s = self.dt  # the last command's step (a bridged gap: several periods)
        self._fields: tuple[np.ndarray, np.ndarray] | None = None  # the last accepted setpoint's v and a
        self._stop: ControlledStop | None = None

    @property
    def bounds(self) -> PhysicalBounds:
        return self._bounds

    @bounds.setter
    def bounds(self, bounds: PhysicalBounds) -> None:
        self._bounds = bounds
        margin = POSITION_MARGIN * (bounds.high - bounds.low)
        self._fast = [tuple(float(x) for x in row) for row in zip(
            bounds.low - margin, bounds.high + margin, LIMIT_MARGIN * bounds.max_velocity,
            LIMIT_MARGIN * bounds.max_acceleration, CONTINUITY_MARGIN * bounds.max_velocity,
            CONTINUITY_MARGIN * bounds.max_acceleration, 2 * LIMIT_MARGIN * bounds.max_acceleration)]

    # --- the checks --------------------------------------------------------------------
    def _passes(self, position: Sequence[float], velocity: Sequence[float], acceleration: Sequence[float],
                h: float) -> bool:
        """The common case, in plain floats (a servo tick's budget): every check of :meth:`refusal` passes."""
        if self.mode is GuardMode.STOPPING or self.max_jerk is not None:
            return False  # the full check (with its reason, and the jerk-limited stop's distance)
        mid = 0.5 * (self._step_s + h)
        for j, (low, high, vlim, alim, vcont, acont, two_a) in enumerate(self._fast):
            p, v, a = float(position[j]), float(velocity[j]), float(acceleration[j])
            if not (low <= p <= high and -vlim <= v <= vlim and -alim <= a <= alim):
                return False
            v_fd = (p - float(self.position[j])) / h
            if not (abs(v_fd) <= vcont and abs((v_fd - float(self.velocity[j])) / mid) <= acont):
                return False
            if v_fd * v_fd / two_a > (high - p if v_fd > 0 else p - low):
                return False
        return True

    def refusal(self, position: Sequence[float], velocity: Sequence[float], acceleration: Sequence[float],
                steps: int = 1) -> Refusal | None:
        """None if the setpoint ``steps`` periods after the last command may follow it, else why not."""
        if self._passes(position, velocity, acceleration, max(int(steps), 1) * self.dt):
            return None
        p = np.asarray(position, dtype=float)
        margin = POSITION_MARGIN * (self.bounds.high - self.bounds.low)
        if not np.all((p >= self.bounds.low - margin) & (p <= self.bounds.high + margin)):
            return Refusal(REFUSED_OUT_OF_STROKE, self.bounds.violation(p, velocity, acceleration) or "")
        values = self.bounds.violation(p, velocity, acceleration)
        if values is not None:
            return Refusal(REFUSED_OVER_LIMIT, values)
        if self.mode is GuardMode.STOPPING:
            return Refusal(REFUSED_DISCONTINUOUS, "the axis is stopping after a refusal: a stream is taken again "
                                                  "once it holds, from where it holds")
        h = max(int(steps), 1) * self.dt
        v_fd = (p - self.position) / h
        a_fd = (v_fd - self.velocity) / (0.5 * (self._step_s + h))  # between the two steps' midpoints
        what = "continue the held position at rest" if self.mode is GuardMode.HOLDING else "continue the last command"
        for name, values_fd, limit, unit in (("velocity", v_fd, self.bounds.max_velocity, "m/s"),
                                             ("acceleration", a_fd, self.bounds.max_acceleration, "m/s^2")):
            bad = np.flatnonzero(~(np.abs(values_fd) <= CONTINUITY_MARGIN * limit))
            if bad.size:
                j = int(bad[0])
                return Refusal(REFUSED_DISCONTINUOUS, (
                    f"setpoint of joint {self.bounds.joints[j]!r} at {p[j]:.6g} m does not {what} "
                    f"({self.position[j]:.6g} m): its {name} over the {h:.6g} s step is {values_fd[j]:.6g} {unit}, "
                    f"outside +-{CONTINUITY_MARGIN * limit[j]:.6g} {unit} ({CONTINUITY_MARGIN:g} x the limit)"))
        room = np.where(v_fd > 0, self.bounds.high + margin - p, p - (self.bounds.low - margin))
        stopping = v_fd**2 / (2 * LIMIT_MARGIN * self.bounds.max_acceleration)
        if self.max_jerk is not None:  # the jerk-limited stop's ramp: about |v|·a/J further
            stopping = stopping + np.abs(v_fd) * LIMIT_MARGIN * self.bounds.max_acceleration / self.max_jerk
        cannot = np.flatnonzero(stopping > room)
        if cannot.size:
            j = int(cannot[0])
            return Refusal(REFUSED_OUT_OF_STROKE, (
                f"setpoint of joint {self.bounds.joints[j]!r} at {p[j]:.6g} m moving {v_fd[j]:.6g} m/s could not stop "
                f"inside the stroke with margin (it needs {stopping[j]:.6g} m at {LIMIT_MARGIN:g} x max_acceleration, "
                f"{max(room[j], 0.0):.6g} m are left)"))
        return None

    # --- the commands ------------------------------------------------------------------
    def setpoint(self, position: Sequence[float], velocity: Sequence[float], acceleration: Sequence[float],
                 steps: int = 1) -> tuple[list[Command], Refusal | None]:
        """The plant's commands for ``steps`` ticks ending with this setpoint's, and the refusal if any.

        Accepted: a bridged gap is the straight line to the setpoint, then the setpoint itself.
        Refused: the ticks follow a controlled stop (begun now if the axis was following)."""
        steps = max(int(steps), 1)
        refused = self.refusal(position, velocity, acceleration, steps)
        if refused is not None:
            self.counts[refused.key] += 1
            self._begin_stop()
            return [self.idle() for _ in range(steps)], refused
        p = np.array(position, dtype=float)
        v, a = np.array(velocity, dtype=float), np.array(acceleration, dtype=float)
        v_fd = (p - self.position) / (steps * self.dt)
        v0, a0 = self._fields if self._fields is not None else (np.zeros_like(p), np.zeros_like(p))
        commands = [Command(self.position + (p - self.position) * (k / steps), v0 + (v - v0) * (k / steps),
                            a0 + (a - a0) * (k / steps)) for k in range(1, steps)]
        commands.append(Command(p, v, a))
        self._fields = (v, a)
        if self.mode is GuardMode.HOLDING:
            self.counts[STREAMS_RESUMED] += 1
        self.mode = GuardMode.FOLLOWING
        self.acceleration = (v_fd - self.velocity) / (0.5 * (self._step_s + steps * self.dt))
        self.position, self.velocity, self._step_s = p, v_fd, steps * self.dt
        return commands, None

    def refuse(self, key: str) -> None:
        """A command refused before its values were known (a second publisher, a malformed message): count, stop."""
        self.counts[key] += 1
        self._begin_stop()

    def idle(self) -> Command:
        """A tick without a new setpoint: the stop's next command, or the held position."""
        self._step_s, self._fields = self.dt, None
        if self.mode is GuardMode.FOLLOWING:  # a tick without a setpoint while following: hold the last one
            return Command(self.position.copy(), self.velocity * 0.0, self.acceleration * 0.0)
        if self._stop is not None:
            command = self._stop.step()
            velocity = (command.position - self.position) / self.dt  # the guard's state: finite differences
            self.acceleration = (velocity - self.velocity) / self.dt
            self.position, self.velocity = command.position, velocity
            if self._stop.at_rest:  # the last tick's finite differences stay the state until a tick holds
                self._stop, self.mode = None, GuardMode.HOLDING
            return command
        self.acceleration, self.velocity = -self.velocity / self.dt, np.zeros_like(self.velocity)  # a tick held
        return Command(self.position.copy(), np.zeros_like(self.position), np.zeros_like(self.position))

    def lose_stream(self) -> list[Command]:
        """The stream is gone (silent, or restarted elsewhere): the whole stop, tick by tick, to rest."""
        if self.mode is GuardMode.HOLDING:
            return []
        self.counts[STREAMS_LOST] += 1
        self._begin_stop()
        commands = []
        while self.mode is GuardMode.STOPPING:
            commands.append(self.idle())
        return commands

    def rest_at(self, position: Sequence[float]) -> None:
        """The plant was put at rest at ``position`` (a reset): the guard holds there."""
        self.position = np.array(position, dtype=float)
        self.velocity, self.acceleration = np.zeros_like(self.position), np.zeros_like(self.position)
        self._stop = None
        if self.mode is GuardMode.STOPPING:
            self.mode = GuardMode.HOLDING

    def _begin_stop(self) -> None:
        if self.mode is not GuardMode.FOLLOWING:
            return
        self._stop = ControlledStop(self.bounds, self.dt, self.position, self.velocity,
                                    np.clip(self.acceleration, -self.bounds.max_acceleration, self.bounds.max_acceleration),
                                    self.max_jerk)
        if self._stop.at_rest:  # already at rest: it holds where it is
            self._stop, self.mode = None, GuardMode.HOLDING
            return
        self.counts[CONTROLLED_STOPS] += 1
        self.mode = GuardMode.STOPPING

    @property
    def held(self) -> np.ndarray | None:
        """The position held at rest, or None while following or stopping."""
        return self.position.copy() if self.mode is GuardMode.HOLDING else None

    def as_values(self) -> dict[str, object]:
        """The counts and the mode, for the axis status."""
        return {**self.counts, "guard_mode": self.mode.value}


def trajectory_refusal(bounds: PhysicalBounds, times_s: np.ndarray, positions: np.ndarray, velocities: np.ndarray,
                       accelerations: np.ndarray) -> Refusal | None:
    """Every point of a received trajectory inside the stroke and limits (with margins), and consecutive points'
    mean velocity within ``CONTINUITY_MARGIN`` times max_velocity; None or why not (the first point at fault)."""
    margin = POSITION_MARGIN * (bounds.high - bounds.low)
    for k in range(len(times_s)):
        text = bounds.violation(positions[k], velocities[k], accelerations[k])
        if text is not None:
            outside = not np.all((positions[k] >= bounds.low - margin) & (positions[k] <= bounds.high + margin))
            return Refusal(REFUSED_OUT_OF_STROKE if outside else REFUSED_OVER_LIMIT, f"points[{k}]: {text}")
    steps = np.diff(np.asarray(times_s, dtype=float))
    if np.any(steps <= 0.0):
        k = int(np.flatnonzero(steps <= 0.0)[0]) + 1
        return Refusal(REFUSED_DISCONTINUOUS, f"points[{k}].time_from_start must be after points[{k - 1}]'s")
    if len(steps):
        mean_v = np.diff(positions, axis=0) / steps[:, None]
        bad = np.argwhere(~(np.abs(mean_v) <= CONTINUITY_MARGIN * bounds.max_velocity))
        if bad.size:
            k, j = (int(x) for x in bad[0])
            return Refusal(REFUSED_DISCONTINUOUS, (
                f"points[{k + 1}] of joint {bounds.joints[j]!r}: {mean_v[k, j]:.6g} m/s from points[{k}], outside "
                f"+-{CONTINUITY_MARGIN * bounds.max_velocity[j]:.6g} m/s ({CONTINUITY_MARGIN:g} x the limit)"))
    return None
