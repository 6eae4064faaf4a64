"""Which recorded topics belong to a flexaxis graph: :func:`find_topics` gives a :class:`TopicSet`.

A recorded name belongs to the contract topic it ends with (``/gantry/flexaxis/setpoint``
is the setpoint topic of the graph in namespace ``/gantry/``).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from flexaxis_msgs_py import topics as topic_names

__all__ = ["NoFlexaxisTopicsError", "TopicSet", "find_topics", "is_topic"]

_SUFFIXES = {
    "setpoint": topic_names.SETPOINT,
    "joint_states": topic_names.JOINT_STATES,
    "load_states": topic_names.LOAD_STATES,
    "planner_status": topic_names.PLANNER_STATUS,
    "move_report": topic_names.MOVE_REPORT,
    "axis_status": topic_names.AXIS_STATUS,
}


class NoFlexaxisTopicsError(ValueError):
    """The recording holds no flexaxis setpoint or planner topic: nothing to analyse or replay."""


@dataclass(frozen=True)
class TopicSet:
    """The recorded topic names of one flexaxis graph (one namespace); None if not recorded."""

    namespace: str
    setpoint: str | None
    measured: str | None
    planner_status: str | None
    move_report: str | None
    axis_status: str | None

    @property
    def wanted(self) -> list[str]:
        """The recorded ones among them."""
        return [t for t in (self.setpoint, self.measured, self.planner_status, self.move_report, self.axis_status) if t]


def is_topic(name: str, contract_topic: str) -> bool:
    """True if the recorded ``name`` is ``contract_topic`` (``flexaxis/setpoint``) in some namespace."""
    return name == "/" + contract_topic or name.endswith("/" + contract_topic)


def find_topics(names: Iterable[str], measure: str = "load") -> TopicSet:
    """The flexaxis topics among recorded ``names``, in one namespace.

    The namespace is the one of the monitor's ``flexaxis/move_report`` if recorded, else
    of the first ``flexaxis/setpoint`` (or ``flexaxis/planner_status``) in sorted order.
    ``measure`` picks load_states ("load") or joint_states ("encoder").
    Raises NoFlexaxisTopicsError when there is none of them.
    """
    if measure not in ("load", "encoder"):
        raise ValueError(f"measure must be 'load' or 'encoder', got {measure!r}")
    names = sorted(set(names))
    prefixes: dict[str, list[str]] = {key: [] for key in _SUFFIXES}
    for name in names:
        for key, suffix in _SUFFIXES.items():
            if is_topic(name, suffix):
                prefixes[key].append(name[: len(name) - len(suffix)])
    for key in ("move_report", "setpoint", "planner_status"):
        if prefixes[key]:
            namespace = prefixes[key][0]
            break
    else:
        raise NoFlexaxisTopicsError(
            "not a flexaxis recording: no topic ends in flexaxis/setpoint or flexaxis/planner_status "
            f"(topics: {names or 'none'})"
        )

    def pick(key: str) -> str | None:
        return namespace + _SUFFIXES[key] if namespace in prefixes[key] else None

    return TopicSet(
        namespace=namespace,
        setpoint=pick("setpoint"),
        measured=pick("load_states" if measure == "load" else "joint_states"),
        planner_status=pick("planner_status"),
        move_report=pick("move_report"),
        axis_status=pick("axis_status"),
    )
