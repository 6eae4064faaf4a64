"""Schema text: layout as rosbag2 writes it, checked against the installed rosidl files."""

from __future__ import annotations

import json

import pytest

from flexaxis_sim.bag import msgdefs

TYPES = [
    "trajectory_msgs/msg/JointTrajectory",
    "sensor_msgs/msg/JointState",
    "diagnostic_msgs/msg/DiagnosticArray",
]


def _sections(text: str) -> list[tuple[str, str]]:
    """Split independently of msgdefs: the root text, then (name, text) per MSG section."""
    parts = text.split("\n" + "=" * 80 + "\n")
    out = [("", parts[0])]
    for part in parts[1:]:
        header, body = part.split("\n", 1)
        assert header.startswith("MSG: ")
        out.append((header[5:], body))
    return out


def _referenced_types(type_name: str) -> set[str]:
    """All nested types as rosidl's type description lists them (pkg/msg/Type)."""
    package, name = type_name.split("/msg/")
    path = msgdefs.package_share_directory(package) / "msg" / f"{name}.json"
    description = json.loads(path.read_text())["type_description_msg"]
    return {ref["type_name"] for ref in description["referenced_type_descriptions"]}


@pytest.mark.parametrize("type_name", TYPES)
def test_sections_are_the_installed_msg_files_and_cover_every_nested_type(type_name):
    text = msgdefs.message_definition(type_name)
    sections = _sections(text)
    package, name = type_name.split("/msg/")
    share = msgdefs.package_share_directory(package).parent
    assert sections[0][1] == (share / package / "msg" / f"{name}.msg").read_text()
    names = [n for n, _ in sections[1:]]
    assert len(names) == len(set(names)), "a dependency must appear once"
    for dep, body in sections[1:]:
        dep_package, dep_name = dep.split("/")
        assert body == (share / dep_package / "msg" / f"{dep_name}.msg").read_text()
    assert {n.replace("/", "/msg/") for n in names} == _referenced_types(type_name)


def test_dependencies_are_depth_first_in_sorted_order():
    # JointTrajectory: Header (-> Time) comes before JointTrajectoryPoint (-> Duration).
    names = [n for n, _ in _sections(msgdefs.message_definition("trajectory_msgs/msg/JointTrajectory"))[1:]]
    assert names == [
        "std_msgs/Header",
        "builtin_interfaces/Time",
        "trajectory_msgs/JointTrajectoryPoint",
        "builtin_interfaces/Duration",
    ]


def test_dependency_parser_ignores_comments_constants_and_primitives():
    text = "# Header header in a comment\nuint8 OK=0\nstring<=8 short\nfloat64[3] xyz\nPoint[] pts\ngeometry_msgs/Pose pose\n"
    assert msgdefs.msg_dependencies(text, "my_pkg") == ["geometry_msgs/Pose", "my_pkg/Point"]


@pytest.mark.parametrize("type_name", TYPES)
def test_type_hash_is_the_rihs01_of_rosidl(type_name):
    package, name = type_name.split("/msg/")
    path = msgdefs.package_share_directory(package) / "msg" / f"{name}.json"
    hashes = {h["type_name"]: h["hash_string"] for h in json.loads(path.read_text())["type_hashes"]}
    assert msgdefs.type_description_hash(type_name) == hashes[type_name]
    assert hashes[type_name].startswith("RIHS01_")


@pytest.mark.parametrize(
    "bad", ["JointState", "sensor_msgs/JointState", "sensor_msgs/srv/Foo", "a/msg/b/c", "", None, 3]
)
def test_malformed_type_names_are_rejected(bad):
    with pytest.raises(ValueError, match="type_name must look like"):
        msgdefs.split_type_name(bad)


def test_unknown_package_or_type_is_a_clear_error():
    with pytest.raises(ValueError, match="no_such_pkg"):
        msgdefs.message_definition("no_such_pkg/msg/Thing")
    with pytest.raises(ValueError, match="no .msg definition for sensor_msgs/msg/NoSuchType"):
        msgdefs.message_definition("sensor_msgs/msg/NoSuchType")


def test_ament_prefix_path_package_with_nested_and_shared_dependencies(tmp_path, monkeypatch):
    msg_dir = tmp_path / "share" / "fake_pkg" / "msg"
    msg_dir.mkdir(parents=True)
    texts = {
        "Root": "# root\nfake_pkg/Leaf first\nMiddle[] middles\nstd_msgs/Header header\n",
        "Middle": "Leaf[2] leaves\nfloat64 x\n",
        "Leaf": "uint8 KIND=1\nstring name\n",
    }
    for name, text in texts.items():
        (msg_dir / f"{name}.msg").write_text(text)
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path))
    for cached in (msgdefs.package_share_directory, msgdefs._msg_text, msgdefs.message_definition):
        cached.cache_clear()
    try:
        assert msgdefs.package_share_directory("fake_pkg") == tmp_path / "share" / "fake_pkg"
        sep = "\n" + "=" * 80 + "\n"
        header = msgdefs.message_definition("std_msgs/msg/Header")
        # Sorted per message, depth first, each type once: Middle's Leaf was already seen.
        expected = (
            texts["Root"]
            + sep + "MSG: fake_pkg/Leaf\n" + texts["Leaf"]
            + sep + "MSG: fake_pkg/Middle\n" + texts["Middle"]
            + sep + "MSG: std_msgs/Header\n" + header
        )
        assert msgdefs.message_definition("fake_pkg/msg/Root") == expected
        assert msgdefs.type_description_hash("fake_pkg/msg/Root") == ""  # no .json: no hash
    finally:
        for cached in (msgdefs.package_share_directory, msgdefs._msg_text, msgdefs.message_definition):
            cached.cache_clear()
