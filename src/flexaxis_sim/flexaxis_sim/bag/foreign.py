"""Any rosbag2 recording, whoever wrote it: MCAP or sqlite3 (``.db3``), a directory or one file.

:func:`open_recording` opens

- a rosbag2 directory with its ``metadata.yaml`` (rosbags' reader, either storage);
- a directory without ``metadata.yaml``: each ``.mcap`` / ``.db3`` file in it, in index order;
- one ``.mcap`` or ``.db3`` file.

rosbags (a maintained reader of both storages) reads it. An MCAP recording rosbags cannot
open (one of ours cut off by a killed monitor: no summary, no footer) is read by our
tolerant :class:`~flexaxis_sim.bag.reader.BagReader` instead, and what it found wrong is
listed in ``Recording.problems``. Messages are decoded with rosbags' ROS 2 Jazzy type
store, whichever reader read them.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from flexaxis_sim.bag.metadata import declared_topics
from flexaxis_sim.bag.reader import BagError, open_bag

__all__ = ["Recording", "open_recording", "decode"]

STORAGE_SUFFIXES = (".mcap", ".db3")
_FILE_INDEX = re.compile(r"_(\d+)\.(mcap|db3)$")


@lru_cache(maxsize=1)
def _typestore() -> Any:
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def decode(data: bytes, type_name: str) -> Any:
    """A standard message from its CDR bytes (rosbags' Jazzy type store); BagError if it does not decode."""
    try:
        return _typestore().deserialize_cdr(data, type_name)
    except Exception as exc:  # rosbags raises several types for bad bytes or unknown types
        raise BagError(f"a {type_name} message does not decode: {type(exc).__name__}: {exc}") from None


@dataclass
class Recording:
    """An opened recording: its topics (name -> type), its messages, and what was wrong with it."""

    path: Path
    reader: str  # "rosbags" or "tolerant"
    topics: dict[str, str]
    problems: list[str] = field(default_factory=list)
    _sources: list[Any] = field(default_factory=list, repr=False)

    def messages(self, topics: Iterable[str]) -> Iterator[tuple[str, int, bytes]]:
        """(topic, log_time_ns, CDR bytes) of the given topics, file after file in time order."""
        wanted = set(topics)
        if self.reader == "tolerant":
            for bag in self._sources:
                for message in bag.messages(wanted):
                    yield message.topic, message.log_time_ns, message.data
                self.problems.extend(p for p in bag.problems if p not in self.problems)
            return
        for reader in self._sources:
            connections = [c for c in reader.connections if c.topic in wanted]
            if connections:
                for connection, stamp, data in reader.messages(connections=connections):
                    yield connection.topic, stamp, data


def _storage_files(root: Path) -> list[Path]:
    def order(path: Path) -> tuple[int, str]:
        match = _FILE_INDEX.search(path.name)
        return (int(match.group(1)) if match else -1, path.name)

    return sorted((p for p in root.iterdir() if p.suffix in STORAGE_SUFFIXES), key=order)


def _rosbags_open(paths: list[Path]) -> list[Any]:
    from rosbags.rosbag2 import Reader

    readers = []
    try:
        for path in paths:
            reader = Reader(path)
            reader.open()
            readers.append(reader)
    except BaseException:
        for reader in readers:
            reader.close()
        raise
    return readers


def open_recording(path: str | Path) -> Recording:
    """Open a recording (module docstring); BagError with the reason when it cannot be read."""
    root = Path(path)
    if not root.exists():
        raise BagError(f"{str(root)!r} does not exist")
    problems: list[str] = []
    if root.is_dir():
        if (root / "metadata.yaml").exists():
            paths = [root]
        else:
            paths = _storage_files(root)
            if not paths:
                raise BagError(f"{str(root)!r} holds no metadata.yaml and no .mcap or .db3 file")
            problems.append("metadata.yaml is missing; reading the storage files found, in index order")
    elif root.suffix in STORAGE_SUFFIXES:
        paths = [root]
    else:
        raise BagError(f"{str(root)!r} is neither a rosbag2 directory nor a .mcap or .db3 file")
    try:
        readers = _rosbags_open(paths)
    except Exception as exc:  # rosbags' ReaderError and what a damaged file makes it raise
        reason = f"{type(exc).__name__}: {exc}"
        if any(p.suffix == ".db3" for p in paths) or (root.is_dir() and any(root.glob("*.db3"))):
            raise BagError(f"{str(root)!r} cannot be read: {reason}") from None
        bag = open_bag(root)  # our own, possibly cut-off, MCAP recordings
        topics = declared_topics(bag)
        problems.append(f"rosbags cannot open it ({reason}); read with the tolerant MCAP reader")
        return Recording(root, "tolerant", topics, problems + list(bag.problems), [bag])
    topics: dict[str, str] = {}
    for reader in readers:
        for connection in reader.connections:
            topics.setdefault(connection.topic, connection.msgtype)
    return Recording(root, "rosbags", topics, problems, readers)

