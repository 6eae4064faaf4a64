"""QoS profiles as rosbag2 Jazzy records them (``offered_qos_profiles``, bag format version 9).

Each offered profile is one YAML mapping with the keys, in this order, ``history``,
``depth``, ``reliability``, ``durability``, ``deadline``, ``lifespan``, ``liveliness``,
``liveliness_lease_duration``, ``avoid_ros_namespace_conventions``. Policies are the
lower-case rmw names (``keep_last``, ``best_effort``, ``transient_local``, ``automatic``,
...), durations are ``{sec, nsec}`` mappings (rmw_time_t; 0 means "unspecified", the
infinite duration is ``sec: 9223372036, nsec: 854775807``). The MCAP channel metadata holds
the YAML text of the list (block style, as yaml-cpp dumps it); metadata.yaml holds the list.

Profiles are duck-typed: an rclpy ``QoSProfile`` (e.g. ``TopicEndpointInfo.qos_profile``
from ``get_publishers_info_by_topic``), any object or mapping with the nine fields, or YAML
text in this format (integer policies of format version 8 are accepted and converted).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import yaml

from flexaxis_msgs_py.stamps import NS_PER_S
from flexaxis_sim.bag.bounded_yaml import load_bounded_yaml

QOS_KEYS = (
    "history",
    "depth",
    "reliability",
    "durability",
    "deadline",
    "lifespan",
    "liveliness",
    "liveliness_lease_duration",
    "avoid_ros_namespace_conventions",
)
DURATION_KEYS = ("deadline", "lifespan", "liveliness_lease_duration")

# rmw enum values (rmw/types.h, Jazzy) and their rosbag2 names.
_POLICY_NAMES: dict[str, dict[int, str]] = {
    "history": {0: "system_default", 1: "keep_last", 2: "keep_all", 3: "unknown"},
    "reliability": {
        0: "system_default", 1: "reliable", 2: "best_effort", 3: "unknown", 4: "best_available",
    },
    "durability": {
        0: "system_default", 1: "transient_local", 2: "volatile", 3: "unknown", 4: "best_available",
    },
    "liveliness": {
        0: "system_default", 1: "automatic", 3: "manual_by_topic", 4: "unknown", 5: "best_available",
    },
}
_INFINITE_NS = 2**63 - 1


def _policy_name(key: str, value: Any) -> str:
    names = _POLICY_NAMES[key]
    allowed = sorted(names.values())
    if isinstance(value, bool):
        raise ValueError(f"{key} must be one of {allowed}, got {value!r}")
    if isinstance(value, int):  # also IntEnum members such as rclpy's policies
        if value in names:
            return names[value]
        raise ValueError(f"{key} must be one of {allowed} or their rmw values {sorted(names)}, got {value!r}")
    text = getattr(value, "name", value)
    if isinstance(text, str) and text.lower() in allowed:
        return text.lower()
    raise ValueError(f"{key} must be one of {allowed}, got {value!r}")


def _duration(key: str, value: Any) -> dict[str, int]:
    """A duration as ``{sec, nsec}``: from rclpy Duration (.nanoseconds), {sec, nsec}, or integer ns."""
    if isinstance(value, Mapping):
        try:
            sec, nsec = int(value["sec"]), int(value["nsec"])
        except (KeyError, TypeError, ValueError):
            raise ValueError(
                f"{key} must be a mapping with integer 'sec' and 'nsec', got {value!r}"
            ) from None
        if sec < 0 or not 0 <= nsec < 2**32:
            raise ValueError(f"{key} must have sec >= 0 and nsec in [0, 2**32), got {value!r}")
        return {"sec": sec, "nsec": nsec}
    if hasattr(value, "sec"):  # rmw_time_t-like (nsec) or builtin_interfaces/Duration (nanosec)
        nsec = getattr(value, "nsec", getattr(value, "nanosec", None))
        return _duration(key, {"sec": value.sec, "nsec": nsec})
    nanoseconds = getattr(value, "nanoseconds", value)
    if isinstance(nanoseconds, bool) or not isinstance(nanoseconds, int):
        if isinstance(nanoseconds, float) and math.isinf(nanoseconds) and nanoseconds > 0:
            nanoseconds = _INFINITE_NS
        else:
            raise ValueError(
                f"{key} must be a duration (.nanoseconds, {{sec, nsec}} or integer ns), got {value!r}"
            )
    if not 0 <= nanoseconds <= _INFINITE_NS:
        raise ValueError(f"{key} must be in [0, 2**63 - 1] ns, got {nanoseconds!r}")
    sec, nsec = divmod(nanoseconds, NS_PER_S)
    return {"sec": sec, "nsec": nsec}


def _field(profile: Any, key: str) -> Any:
    if isinstance(profile, Mapping):
        if key not in profile:
            raise ValueError(f"qos profile lacks {key!r}; it needs all of {list(QOS_KEYS)}")
        return profile[key]
    if not hasattr(profile, key):
        raise ValueError(
            f"qos profile {profile!r} lacks attribute {key!r}; it needs all of {list(QOS_KEYS)}"
        )
    return getattr(profile, key)


def qos_profile_dict(profile: Any) -> dict[str, Any]:
    """One profile (rclpy QoSProfile, object or mapping) as the rosbag2 v9 mapping."""
    entry: dict[str, Any] = {}
    for key in QOS_KEYS:
        value = _field(profile, key)
        if key in _POLICY_NAMES:
            entry[key] = _policy_name(key, value)
        elif key in DURATION_KEYS:
            entry[key] = _duration(key, value)
        elif key == "depth":
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ValueError(f"depth must be an integer >= 0, got {value!r}")
            entry[key] = int(value)
        else:
            if not isinstance(value, bool):
                raise ValueError(f"avoid_ros_namespace_conventions must be a bool, got {value!r}")
            entry[key] = value
    return entry


def qos_profile_dicts(qos: Any) -> list[dict[str, Any]]:
    """Normalise None, YAML text, one profile or a sequence of profiles to a list of mappings."""
    if qos is None:
        return []
    if isinstance(qos, str):
        try:
            loaded = load_bounded_yaml(qos) if qos.strip() else []
        except yaml.YAMLError as err:
            raise ValueError(f"qos YAML text does not parse: {err}") from None
        if loaded is None:
            loaded = []
        if not isinstance(loaded, list):
            raise ValueError(f"qos YAML text must be a list of profiles, got {type(loaded).__name__}")
        return [qos_profile_dict(item) for item in loaded]
    if isinstance(qos, Mapping) or not isinstance(qos, Sequence):
        return [qos_profile_dict(qos)]
    return [qos_profile_dict(item) for item in qos]


def dump_qos_profiles(profiles: Sequence[Mapping[str, Any]]) -> str:
    """The YAML text of a list of normalised profiles, block style like yaml-cpp's Dump."""
    if not profiles:
        return "[]"
    lines: list[str] = []
    for profile in profiles:
        prefix = "- "
        for key in QOS_KEYS:
            value = profile[key]
            if key in DURATION_KEYS:
                lines.append(f"{prefix}{key}:")
                lines.append(f"    sec: {value['sec']}")
                lines.append(f"    nsec: {value['nsec']}")
            elif isinstance(value, bool):
                lines.append(f"{prefix}{key}: {'true' if value else 'false'}")
            else:
                lines.append(f"{prefix}{key}: {value}")
            prefix = "  "
    return "\n".join(lines)


def offered_qos_profiles_yaml(qos: Any) -> str:
    """The ``offered_qos_profiles`` text for None, YAML text, one profile or several profiles."""
    return dump_qos_profiles(qos_profile_dicts(qos))
