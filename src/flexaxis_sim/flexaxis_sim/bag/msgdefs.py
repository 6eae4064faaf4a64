"""Message definitions for MCAP schemas, built the way rosbag2_storage_mcap builds them.

A ``ros2msg`` schema holds the .msg text of the type, then, depth first and in sorted
order per message, each dependency not yet seen, every one introduced by a line of 80
``=`` and a line ``MSG: pkg/Type``. The .msg files come from ``<prefix>/share/<pkg>/msg/``
of the installation that holds the message package. Pure python: rclpy is never imported.
"""

from __future__ import annotations

import functools
import importlib.util
import json
import os
import re
import sys
from pathlib import Path

DELIMITER = "=" * 80 + "\n"
"""The line that separates the definitions of a ros2msg schema."""

_TYPE_NAME = re.compile(r"^([A-Za-z][A-Za-z0-9_]*)/msg/([A-Za-z][A-Za-z0-9_]*)$")
_DEPENDENCY_NAME = re.compile(r"^([A-Za-z][A-Za-z0-9_]*)/(?:msg/)?([A-Za-z][A-Za-z0-9_]*)$")
# The field type at the start of a line of a .msg file ("pkg/Type" in "pkg/Type[] name"),
# matched as rosbag2_storage_mcap matches it.
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([A-Za-z0-9_/]+)(?:\[[^\]]*\])?\s+")
_PRIMITIVES = frozenset(
    (
        "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
        "int32", "uint32", "int64", "uint64", "string", "wstring",
    )
)


def split_type_name(type_name: str) -> tuple[str, str]:
    """``"pkg/msg/Type"`` -> ``("pkg", "Type")``; ValueError for any other form."""
    match = _TYPE_NAME.match(type_name) if isinstance(type_name, str) else None
    if match is None:
        raise ValueError(
            f"type_name must look like 'package/msg/Type' (e.g. 'sensor_msgs/msg/JointState'), "
            f"got {type_name!r}"
        )
    return match.group(1), match.group(2)


def _candidate_prefixes(package: str) -> list[Path]:
    """Install prefixes that may hold ``share/<package>``, most specific first."""
    prefixes: list[Path] = []
    for entry in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if entry:
            prefixes.append(Path(entry))
    try:
        spec = importlib.util.find_spec(package)
    except (ImportError, ValueError):
        spec = None
    if spec is not None:
        for location in spec.submodule_search_locations or ():
            # <prefix>/lib/pythonX.Y/site-packages/<package>: the prefix is an ancestor.
            prefixes.extend(Path(location).resolve().parents)
    prefixes.extend(Path(p) for p in (sys.prefix, sys.base_prefix))
    return prefixes


@functools.lru_cache(maxsize=None)
def package_share_directory(package: str) -> Path:
    """The ``share/<package>`` directory that holds the package's interface files.

    Looks in AMENT_PREFIX_PATH (what ament_index uses), then in the ancestors of the
    package's python module (a pip or colcon install puts ``share`` under the same prefix),
    then in the interpreter prefixes. Raises ValueError if none has ``share/<package>/msg``.
    """
    tried: list[str] = []
    for prefix in _candidate_prefixes(package):
        share = prefix / "share" / package
        if (share / "msg").is_dir():
            return share
        tried.append(str(share))
    raise ValueError(
        f"package {package!r} has no share/{package}/msg directory; looked in: {', '.join(tried)}"
    )


def _msg_file(package: str, name: str) -> Path:
    return package_share_directory(package) / "msg" / f"{name}.msg"


@functools.lru_cache(maxsize=None)
def _msg_text(package: str, name: str) -> str:
    path = _msg_file(package, name)
    try:
        return path.read_text(encoding="utf-8")
    except OSError as err:
        raise ValueError(f"no .msg definition for {package}/msg/{name} at {path}: {err}") from None


def msg_dependencies(text: str, package: str) -> list[str]:
    """The non-primitive field types of a .msg text as sorted ``pkg/Type`` names.

    A type without a package belongs to ``package`` (the package of the message itself).
    """
    found: set[str] = set()
    for match in _FIELD_TYPE.finditer(text):
        field_type = match.group(1)
        if field_type in _PRIMITIVES:
            continue
        found.add(field_type if "/" in field_type else f"{package}/{field_type}")
    return sorted(found)


@functools.lru_cache(maxsize=None)
def message_definition(type_name: str) -> str:
    """The full ``ros2msg`` schema text of ``type_name`` (``pkg/msg/Type``), with dependencies."""
    package, name = split_type_name(type_name)
    seen: set[str] = set()

    def expand(pkg: str, msg: str, depth: int) -> str:
        if depth > 50:
            raise ValueError(f"type_name {type_name!r}: dependency nesting deeper than 50")
        text = _msg_text(pkg, msg)
        parts = [text]
        for dependency in msg_dependencies(text, pkg):
            if dependency in seen:
                continue
            seen.add(dependency)
            match = _DEPENDENCY_NAME.match(dependency)
            if match is None:
                raise ValueError(f"type_name {type_name!r}: cannot resolve field type {dependency!r}")
            parts.append("\n" + DELIMITER + f"MSG: {dependency}\n")
            parts.append(expand(match.group(1), match.group(2), depth + 1))
        return "".join(parts)

    return expand(package, name, 0)


@functools.lru_cache(maxsize=None)
def type_description_hash(type_name: str) -> str:
    """The ``RIHS01_...`` type hash that rosidl generated for ``type_name``, or "" if absent.

    It is read from ``share/<pkg>/msg/<Type>.json`` (Iron and later); rosbag2 records it as
    ``type_description_hash`` in metadata.yaml and ``topic_type_hash`` in channel metadata.
    """
    package, name = split_type_name(type_name)
    path = package_share_directory(package) / "msg" / f"{name}.json"
    try:
        hashes = json.loads(path.read_text(encoding="utf-8"))["type_hashes"]
    except (OSError, ValueError, KeyError, TypeError):
        return ""
    for entry in hashes:
        if isinstance(entry, dict) and entry.get("type_name") == type_name:
            return str(entry.get("hash_string", ""))
    return ""

