"""offered_qos_profiles: rclpy profiles in, rosbag2 v9 YAML out, parsed back by rosbags."""

from __future__ import annotations

import pytest
import yaml
from rclpy.duration import Duration, Infinite
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)
from rosbags.rosbag2.metadata import parse_qos

from flexaxis_sim.bag.qos_yaml import QOS_KEYS, offered_qos_profiles_yaml, qos_profile_dicts


def _assert_same(profile: QoSProfile, parsed) -> None:
    """A rosbags-parsed Qos against the rclpy profile it came from (enum values, durations)."""
    assert parsed.history.value == int(profile.history)
    assert parsed.depth == profile.depth
    assert parsed.reliability.value == int(profile.reliability)
    assert parsed.durability.value == int(profile.durability)
    assert parsed.liveliness.value == int(profile.liveliness)
    for name in ("deadline", "lifespan", "liveliness_lease_duration"):
        value = getattr(parsed, name)
        assert value.sec * 1_000_000_000 + value.nsec == getattr(profile, name).nanoseconds
    assert parsed.avoid_ros_namespace_conventions == profile.avoid_ros_namespace_conventions


PROFILES = [
    QoSProfile(depth=10),
    qos_profile_sensor_data,
    QoSProfile(
        history=HistoryPolicy.KEEP_ALL,
        depth=0,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
        deadline=Duration(seconds=1, nanoseconds=5),
        lifespan=Infinite,
        liveliness=LivelinessPolicy.MANUAL_BY_TOPIC,
        liveliness_lease_duration=Duration(nanoseconds=2_500_000_000),
        avoid_ros_namespace_conventions=True,
    ),
    # What get_publishers_info_by_topic reports for a Fast DDS publisher.
    QoSProfile(
        history=HistoryPolicy.UNKNOWN,
        depth=0,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
        deadline=Infinite,
        lifespan=Infinite,
        liveliness=LivelinessPolicy.AUTOMATIC,
        liveliness_lease_duration=Infinite,
    ),
]


@pytest.mark.parametrize("profile", PROFILES)
def test_rosbags_parses_our_yaml_back_to_the_same_profile(profile):
    text = offered_qos_profiles_yaml(profile)
    (parsed,) = parse_qos(text)
    _assert_same(profile, parsed)


def test_several_publishers_give_a_list_in_order_with_the_rosbag2_keys():
    text = offered_qos_profiles_yaml(PROFILES)
    loaded = yaml.safe_load(text)
    assert [list(entry) for entry in loaded] == [list(QOS_KEYS)] * len(PROFILES)
    for profile, parsed in zip(PROFILES, parse_qos(text), strict=True):
        _assert_same(profile, parsed)


def test_text_layout_is_yaml_cpp_block_style():
    text = offered_qos_profiles_yaml(QoSProfile(depth=7, reliability=ReliabilityPolicy.BEST_EFFORT))
    assert text.splitlines() == [
        "- history: keep_last",
        "  depth: 7",
        "  reliability: best_effort",
        "  durability: volatile",
        "  deadline:",
        "    sec: 0",
        "    nsec: 0",
        "  lifespan:",
        "    sec: 0",
        "    nsec: 0",
        "  liveliness: system_default",
        "  liveliness_lease_duration:",
        "    sec: 0",
        "    nsec: 0",
        "  avoid_ros_namespace_conventions: false",
    ]


def test_infinite_duration_is_rmw_duration_infinite():
    (entry,) = qos_profile_dicts(PROFILES[3])
    assert entry["deadline"] == {"sec": 9223372036, "nsec": 854775807}
    assert entry["history"] == "unknown"


def test_none_is_an_empty_list_and_yaml_text_is_normalised():
    assert offered_qos_profiles_yaml(None) == "[]"
    assert parse_qos(offered_qos_profiles_yaml(None)) == []
    v8 = yaml.safe_dump([{
        "history": 1, "depth": 3, "reliability": 2, "durability": 1,
        "deadline": {"sec": 0, "nsec": 0}, "lifespan": {"sec": 4, "nsec": 0}, "liveliness": 1,
        "liveliness_lease_duration": {"sec": 0, "nsec": 0}, "avoid_ros_namespace_conventions": False,
    }])
    (entry,) = qos_profile_dicts(v8)
    assert (entry["history"], entry["reliability"], entry["durability"], entry["liveliness"]) == (
        "keep_last", "best_effort", "transient_local", "automatic")
    assert qos_profile_dicts(offered_qos_profiles_yaml(v8)) == [entry]


def test_duck_typed_object_with_plain_values():
    class Offered:
        history = "KEEP_LAST"
        depth = 5
        reliability = 2
        durability = "volatile"
        deadline = 0
        lifespan = {"sec": 1, "nsec": 2}
        liveliness = "automatic"
        liveliness_lease_duration = 3_000_000_001
        avoid_ros_namespace_conventions = False

    (entry,) = qos_profile_dicts(Offered())
    assert entry["lifespan"] == {"sec": 1, "nsec": 2}
    assert entry["liveliness_lease_duration"] == {"sec": 3, "nsec": 1}
    assert entry["reliability"] == "best_effort"


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"reliability": "sometimes"}, "reliability must be one of"),
        ({"history": 9}, "history must be one of"),
        ({"depth": -1}, "depth must be an integer >= 0"),
        ({"depth": 2.5}, "depth must be an integer >= 0"),
        ({"deadline": -5}, r"deadline must be in \[0, 2\*\*63 - 1\] ns"),
        ({"lifespan": float("nan")}, "lifespan must be a duration"),
        ({"lifespan": {"sec": 1}}, "lifespan must be a mapping with integer 'sec' and 'nsec'"),
        ({"avoid_ros_namespace_conventions": "no"}, "avoid_ros_namespace_conventions must be a bool"),
    ],
)
def test_bad_fields_name_the_field_and_range(change, match):
    entry = qos_profile_dicts(QoSProfile(depth=1))[0] | change
    with pytest.raises(ValueError, match=match):
        qos_profile_dicts(entry)


def test_missing_field_and_bad_yaml_are_value_errors():
    entry = qos_profile_dicts(QoSProfile(depth=1))[0]
    del entry["lifespan"]
    with pytest.raises(ValueError, match="lacks 'lifespan'"):
        qos_profile_dicts([entry])
    with pytest.raises(ValueError, match="does not parse"):
        qos_profile_dicts("- history: [unclosed")
    with pytest.raises(ValueError, match="must be a list of profiles"):
        qos_profile_dicts("history: keep_last")
