"""The last check before a setpoint is sent (pure): no setpoint leaves the envelope, whatever planned it.

Every plan is checked when it is made (``SetpointStreamer`` with an ``Envelope``); this check makes
the invariant unconditional. Each setpoint the streamer steps is checked against the envelope and
against the setpoint sent before it (:meth:`Envelope.violation`). One that fails is never sent:
the streamer halts instead (:meth:`SetpointStreamer.halt`: Ruckig's time-optimal braking to rest
within the limits, from the last setpoint sent, its positions held inside the stroke), and the
trip is kept with its reason for the node to report as an error. If even the halt's setpoint
failed, the last setpoint sent is repeated at rest.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flexaxis_planner.envelope import Envelope
from flexaxis_planner.streamer import SetpointStreamer

__all__ = ["SafeStream", "Trip"]


@dataclass(frozen=True)
class Trip:
    """A setpoint withheld at streamer tick ``tick``, and why."""

    tick: int
    reason: str


@dataclass
class SafeStream:
    """``step()`` as the streamer's, each setpoint checked first (module docs); ``trips`` are waiting to be reported."""

    streamer: SetpointStreamer
    envelope: Envelope
    trips_total: int = 0
    trips: list[Trip] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.held_at(self.streamer.goal if not self.streamer.is_moving else None)

    def held_at(self, position: np.ndarray | None) -> None:
        """The streamer was replaced (or starts) at rest at ``position``: the last setpoint is that, at rest."""
        if position is None:
            raise ValueError("a SafeStream starts on a streamer at rest")
        zeros = np.zeros(np.size(position))
        self._sent = (np.asarray(position, dtype=float).copy(), zeros, zeros.copy())
        self._prior = (self._sent[0].tolist(), zeros.tolist())

    def step(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The streamer's next setpoint, or the halt's when it would leave the envelope."""
        tick = self.streamer.tick
        p, v, a = self.streamer.step()
        values = (p.tolist(), v.tolist(), a.tolist())
        if self.envelope.admits(*values, self._prior, self.streamer.dt):
            self._prior = values[:2]
            self._sent = (p, v, a)
            return p, v, a
        reason = self.envelope.violation(np.stack([p, v, a])[None], self.streamer.dt, self.last)
        self.trips_total += 1
        self.trips.append(Trip(tick, reason or "the setpoint failed the check"))
        try:
            self.streamer.halt(self.last)
            sample = np.stack(self.streamer.step())
            reason = self.envelope.violation(sample[None], self.streamer.dt, self.last)
        except ValueError as exc:  # the stop could not be planned
            reason = str(exc)
        if reason is not None:
            sample = self.last.copy()
            sample[1:] = 0.0
        self._sent = (sample[0].copy(), sample[1].copy(), sample[2].copy())
        self._prior = (sample[0].tolist(), sample[1].tolist())
        return sample[0].copy(), sample[1].copy(), sample[2].copy()

    @property
    def last(self) -> np.ndarray:
        """The last setpoint sent, (3, J)."""
        return np.stack(self._sent)

    def take_trips(self) -> list[Trip]:
        """The trips since the last call (for the node's error status)."""
        trips, self.trips = self.trips, []
        return trips
