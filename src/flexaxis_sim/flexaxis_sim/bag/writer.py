"""rosbag2-compatible MCAP recording of serialized (CDR) messages.

:class:`BagWriter` writes a rosbag2 bag directory: ``metadata.yaml`` (format version 9,
as rosbag2 Jazzy writes it) and ``<name>_0.mcap``, ``<name>_1.mcap``, ... where ``<name>``
is the directory's name. Each MCAP file has profile ``ros2``, one ``ros2msg`` schema per
type with its full dependency text (:mod:`.msgdefs`), one ``cdr`` channel per topic with
``offered_qos_profiles`` (:mod:`.qos_yaml`) and ``topic_type_hash`` metadata, and, when it
is finished, a ``rosbag2`` metadata record (``ROS_DISTRO`` and ``serialized_metadata``).
Message bytes are stored as given: never decoded and re-encoded.

Crash safety. Messages are grouped in chunks. A chunk is closed and handed to the OS when
it reaches ``chunk_size`` bytes or when ``chunk_interval_s`` has passed since the last one
(checked on every write, and by :meth:`BagWriter.flush_if_due`, which a timer or the
optional background thread calls so that an idle recorder also closes its chunk), with an
``os.fsync`` too if ``fsync=True``. After a ``kill -9`` every closed chunk is on disk: the
current file lacks its summary and footer, and :mod:`.reader` reads it up to its last
complete chunk and reports the truncation. rosbags needs the footer: it reads the finished
files of a split bag one by one, not the unfinished last one (nor the directory, whose
metadata.yaml lists it). ``metadata.yaml`` is replaced atomically at the start, on every
new topic, on every split, at most once a second while recording, and on close: after a
crash it is valid YAML that lists every file, with counts as of its last rewrite.

Disk full. A write, flush, split or metadata rewrite that fails with ``OSError`` (ENOSPC,
EIO, EFBIG ...) never raises to the caller: the writer suspends recording (:attr:`BagWriter.fault`
says why), abandons the current file (its closed chunks stay readable; the messages of its
open chunk are counted as dropped, not as written), counts every message given meanwhile in
:attr:`BagWriter.dropped`, and once a second tries to start the next file; when that works,
recording resumes there. After a suspension, ``custom_data`` gets ``recording_dropped`` and
``recording_suspensions``.

Splitting (rosbag2's ``max_bagfile_size`` / ``max_bagfile_duration``): before a message
would take the current file past ``max_bytes`` (bytes on disk plus the uncompressed size
of the open chunk and its index), or when its log time is ``max_duration_s`` or more after
the file's first message, the file is finished and the next one started. A file always
holds at least one message; its summary section comes on top of ``max_bytes``.
"""

from __future__ import annotations

import operator
import os
import threading
import time
import weakref
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import IO, Any

import yaml
from mcap.well_known import MessageEncoding, Profile, SchemaEncoding
from mcap.writer import CompressionType, IndexType
from mcap.writer import Writer as McapWriter

from flexaxis_msgs_py.checks import require_int, require_positive
from flexaxis_sim.bag import msgdefs
from flexaxis_sim.bag.qos_yaml import dump_qos_profiles, offered_qos_profiles_yaml, qos_profile_dicts

__all__ = ["BagWriter", "offered_qos_profiles_yaml"]

BAG_FORMAT_VERSION = 9
"""rosbag2 metadata version written by Jazzy (QoS policies as names, profiles as a list)."""

COMPRESSIONS = {"none": CompressionType.NONE, "zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4}
MIN_SPLIT_BYTES = 1024
"""Smallest ``max_bytes`` accepted (rosbag2_storage_mcap's minimum split size)."""
MESSAGE_RECORD_OVERHEAD = 31 + 16
"""Bytes a message adds to a file besides its data: the Message record (opcode, length,
channel, sequence, two times) and its MessageIndex entry (time, offset)."""
METADATA_REWRITE_INTERVAL_S = 1.0
RESUME_INTERVAL_S = 1.0
"""How often a suspended writer (disk full) tries to start its next file."""

_U64_END = 2**64
_NO_INTERNAL_CHUNKING = 2**62  # chunks are closed by BagWriter, never by the mcap Writer itself
_YAML_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)

try:
    _LIBRARY = f"flexaxis_sim.bag.writer (mcap-python {version('mcap')})"
except PackageNotFoundError:  # pragma: no cover - mcap is a hard dependency
    _LIBRARY = "flexaxis_sim.bag.writer"


@dataclass
class _Topic:
    name: str
    type_name: str
    qos_profiles: list[dict[str, Any]]
    qos_yaml: str
    type_hash: str
    message_count: int = 0


@dataclass
class _FileStats:
    name: str
    start_ns: int = 0
    end_ns: int = 0
    message_count: int = 0


@dataclass
class _OpenFile:
    stats: _FileStats
    stream: IO[bytes]
    mcap: McapWriter
    schema_ids: dict[str, int] = field(default_factory=dict)
    channel_ids: dict[str, int] = field(default_factory=dict)


def _limit(name: str, value: Any, *, integer: bool = False, at_least: int = 1) -> Any:
    """An optional limit: None, or a finite number > 0 (an integer >= ``at_least``)."""
    if value is None:
        return None
    return require_int(name, value, minimum=at_least) if integer else require_positive(name, value)


def _timestamp(name: str, value: Any) -> int:
    try:
        stamp = operator.index(value)
    except TypeError:
        raise ValueError(f"{name} must be an integer number of ns in [0, 2**64), got {value!r}") from None
    if not 0 <= stamp < _U64_END:
        raise ValueError(f"{name} must be an integer number of ns in [0, 2**64), got {value!r}")
    return stamp


class BagWriter:
    """Record serialized messages to a rosbag2 MCAP bag directory (see the module docstring).

    ``with BagWriter(path) as bag: bag.add_topic(...); bag.write(...)``. Thread-safe.

    Args:
        path: the bag directory; it must not exist yet.
        max_bytes: split to a new file before this size is exceeded (None: never, >= 1024).
        max_duration_s: split when a message's log time is this far after the file's first.
        chunk_size: close a chunk once it holds this many bytes of messages.
        chunk_interval_s: close a chunk at least this often while messages come in.
        compression: chunk compression, "zstd", "lz4" or "none".
        fsync: also ``os.fsync`` after every chunk (survives power loss, costs latency).
        background_flush: run a daemon thread that calls :meth:`flush_if_due`.
        ros_distro: written to the bag metadata; default $ROS_DISTRO, else "jazzy".
        custom_data: string pairs for metadata.yaml's ``custom_data``.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        max_bytes: int | None = None,
        max_duration_s: float | None = None,
        chunk_size: int = 1024 * 1024,
        chunk_interval_s: float = 0.5,
        compression: str = "zstd",
        fsync: bool = False,
        background_flush: bool = False,
        ros_distro: str | None = None,
        custom_data: Mapping[str, str] | None = None,
    ) -> None:
        self._max_bytes = _limit("max_bytes", max_bytes, integer=True, at_least=MIN_SPLIT_BYTES)
        duration_s = _limit("max_duration_s", max_duration_s)
        self._max_duration_ns = None if duration_s is None else int(round(duration_s * 1e9))
        if chunk_size is None or chunk_interval_s is None:
            raise ValueError("chunk_size and chunk_interval_s must be numbers > 0, got None")
        self._chunk_size = _limit("chunk_size", chunk_size, integer=True)
        self._chunk_interval_s = _limit("chunk_interval_s", chunk_interval_s)
        if compression not in COMPRESSIONS:
            raise ValueError(f"compression must be one of {sorted(COMPRESSIONS)}, got {compression!r}")
        self._compression = compression
        self._fsync = bool(fsync)
        self._ros_distro = ros_distro or os.environ.get("ROS_DISTRO") or "jazzy"
        self._custom_data: dict[str, str] = {}
        for key, value in (custom_data or {}).items():
            self._check_custom(key, value)
            self._custom_data[key] = value

        self._path = Path(path)
        if self._path.exists():
            raise FileExistsError(f"bag directory {str(self._path)!r} exists already; choose a new path")
        self._path.mkdir(parents=True)

        self._lock = threading.RLock()
        self._topics: dict[str, _Topic] = {}
        self._finished: list[_FileStats] = []
        self._closed = False
        self._pending_bytes = 0
        self._file_bytes = 0
        self._last_flush = time.monotonic()
        self._last_metadata = float("-inf")
        self._pending_counts: dict[str, int] = {}
        self._fault: str | None = None
        self._dropped = 0
        self._suspensions = 0
        self._resume_at = 0.0
        self._file = self._open_file(0)
        self._write_metadata_yaml()

        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        if background_flush:
            self._thread = threading.Thread(
                target=_flush_periodically,
                args=(weakref.ref(self), self._stop, self._chunk_interval_s / 2),
                name=f"BagWriter flush {self._path.name}",
                daemon=True,
            )
            self._thread.start()

    # -- public API -------------------------------------------------------------------------

    @property
    def path(self) -> Path:
        """The bag directory."""
        return self._path

    @property
    def files(self) -> list[Path]:
        """The MCAP files of the bag so far, in order."""
        with self._lock:
            stats = [*self._finished, *([] if self._closed or self._fault else [self._file.stats])]
            return [self._path / s.name for s in stats]

    @property
    def message_counts(self) -> dict[str, int]:
        """Messages written per topic (every added topic appears, possibly with 0)."""
        with self._lock:
            return {name: topic.message_count for name, topic in self._topics.items()}

    @property
    def message_count(self) -> int:
        """Messages written in total."""
        with self._lock:
            return sum(topic.message_count for topic in self._topics.values())

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def fault(self) -> str | None:
        """Why recording is suspended (the OSError), or None while it records."""
        return self._fault

    @property
    def dropped(self) -> int:
        """Messages given to :meth:`write` that are not in the bag (recording suspended)."""
        return self._dropped

    @property
    def suspensions(self) -> int:
        """How many times recording was suspended by a failing file operation."""
        return self._suspensions

    def add_topic(self, topic: str, type_name: str, qos: Any = None) -> None:
        """Declare a topic: its type (``pkg/msg/Type``) and offered QoS.

        ``qos`` is None, the offered_qos_profiles YAML text, one QoS profile (rclpy
        QoSProfile or duck-typed object or mapping) or a sequence of them, one per
        publisher. Adding a known topic again with the same type does nothing.
        """
        if not isinstance(topic, str) or not topic or any(c.isspace() for c in topic):
            raise ValueError(f"topic must be a non-empty name without whitespace, got {topic!r}")
        msgdefs.split_type_name(type_name)
        with self._lock:
            self._check_open()
            known = self._topics.get(topic)
            if known is not None:
                if known.type_name != type_name:
                    raise ValueError(
                        f"topic {topic!r} was added with type {known.type_name!r}, got {type_name!r}"
                    )
                return
            msgdefs.message_definition(type_name)  # fail here, not half-way through a split
            profiles = qos_profile_dicts(qos)
            state = _Topic(
                name=topic,
                type_name=type_name,
                qos_profiles=profiles,
                qos_yaml=dump_qos_profiles(profiles),
                type_hash=msgdefs.type_description_hash(type_name),
            )
            self._topics[topic] = state
            if self._fault is None:
                try:
                    self._register(self._file, state)
                    self._write_metadata_yaml()
                except OSError as exc:
                    self._suspend(exc)

    def write(
        self,
        topic: str,
        data: bytes | bytearray | memoryview,
        log_time_ns: int,
        publish_time_ns: int | None = None,
    ) -> None:
        """Append one serialized message; ``publish_time_ns`` defaults to ``log_time_ns``."""
        if not isinstance(data, (bytes, bytearray, memoryview)):
            raise ValueError(f"data must be serialized CDR bytes, got {type(data).__name__}")
        if type(log_time_ns) is not int or not 0 <= log_time_ns < _U64_END:
            log_time_ns = _timestamp("log_time_ns", log_time_ns)
        if publish_time_ns is None:
            publish_time_ns = log_time_ns
        elif type(publish_time_ns) is not int or not 0 <= publish_time_ns < _U64_END:
            publish_time_ns = _timestamp("publish_time_ns", publish_time_ns)
        size = MESSAGE_RECORD_OVERHEAD + len(data)
        with self._lock:
            state = self._topics.get(topic)
            if state is None or self._closed:
                self._check_open()
                raise ValueError(f"topic {topic!r} was not added; known topics: {sorted(self._topics)}")
            if self._fault is not None and not self._try_resume():
                self._dropped += 1
                return
            try:
                self._append(state, data, size, log_time_ns, publish_time_ns)
            except OSError as exc:  # a split failed: this message is not in the bag
                self._suspend(exc)
                self._dropped += 1
                return
            if (
                self._pending_bytes >= self._chunk_size
                or time.monotonic() - self._last_flush >= self._chunk_interval_s
            ):
                self._guarded_flush()

    def _append(self, state: _Topic, data: bytes | bytearray | memoryview, size: int, log_time_ns: int,
                publish_time_ns: int) -> None:
        """One message into the open file (the lock held); OSError from the file goes up."""
        stats = self._file.stats
        if stats.message_count and self._split_due(size, log_time_ns - stats.start_ns):
            self._split()
            stats = self._file.stats
        open_file = self._file
        open_file.mcap.add_message(
            open_file.channel_ids[state.name],
            log_time_ns,
            data,
            publish_time_ns,
            state.message_count & 0xFFFFFFFF,  # MCAP sequence: per-topic counter
        )
        state.message_count += 1
        self._pending_counts[state.name] = self._pending_counts.get(state.name, 0) + 1
        if stats.message_count == 0:
            stats.start_ns = stats.end_ns = log_time_ns
        elif log_time_ns > stats.end_ns:
            stats.end_ns = log_time_ns
        elif log_time_ns < stats.start_ns:
            stats.start_ns = log_time_ns
        stats.message_count += 1
        self._pending_bytes += size

    def flush(self) -> None:
        """Close the open chunk now and hand it to the OS (fsync too if enabled)."""
        with self._lock:
            self._check_open()
            self._guarded_flush()

    def flush_if_due(self) -> bool:
        """Close the open chunk if ``chunk_interval_s`` has passed; True if it did."""
        with self._lock:
            if self._closed or self._fault is not None or self._pending_bytes == 0:
                return False
            if time.monotonic() - self._last_flush < self._chunk_interval_s:
                return False
            return self._guarded_flush()

    def _guarded_flush(self) -> bool:
        if self._fault is not None:
            return False
        try:
            self._flush_chunk()
        except OSError as exc:
            self._suspend(exc)
            return False
        return True

    def set_custom_data(self, key: str, value: str) -> None:
        """Set one ``custom_data`` entry of metadata.yaml (e.g. counts of dropped samples)."""
        self._check_custom(key, value)
        with self._lock:
            self._check_open()
            self._custom_data[key] = value
            self._last_metadata = float("-inf")  # rewrite at the next chunk

    def close(self) -> None:
        """Finish the current file (summary, index, footer) and write the final metadata.yaml."""
        with self._lock:
            if self._closed:
                return
            self._stop.set()
            try:
                if self._fault is None:
                    self._finish_file(self._file)
            except OSError as exc:
                self._suspend(exc)
            finally:
                self._closed = True
                if self._suspensions:
                    self._custom_data["recording_dropped"] = str(self._dropped)
                    self._custom_data["recording_suspensions"] = str(self._suspensions)
                try:
                    self._write_metadata_yaml()
                except OSError as exc:
                    self._fault = f"{exc.strerror or exc} (metadata.yaml not finished)"
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=5.0)

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- files ------------------------------------------------------------------------------

    def _open_file(self, index: int) -> _OpenFile:
        name = f"{self._path.name}_{index}.mcap"
        stream = open(self._path / name, "xb")  # noqa: SIM115 - closed in _finish_file
        writer = McapWriter(
            stream,
            chunk_size=_NO_INTERNAL_CHUNKING,
            compression=COMPRESSIONS[self._compression],
            index_types=IndexType.ALL,
        )
        writer.start(profile=Profile.ROS2, library=_LIBRARY)
        open_file = _OpenFile(stats=_FileStats(name), stream=stream, mcap=writer)
        for state in self._topics.values():
            self._register(open_file, state)
        stream.flush()
        self._file_bytes = stream.tell()
        self._pending_bytes = 0
        self._last_flush = time.monotonic()
        return open_file

    def _register(self, open_file: _OpenFile, state: _Topic) -> None:
        schema_id = open_file.schema_ids.get(state.type_name)
        if schema_id is None:
            schema_id = open_file.mcap.register_schema(
                name=state.type_name,
                encoding=SchemaEncoding.ROS2,
                data=msgdefs.message_definition(state.type_name).encode("utf-8"),
            )
            open_file.schema_ids[state.type_name] = schema_id
        open_file.channel_ids[state.name] = open_file.mcap.register_channel(
            topic=state.name,
            message_encoding=MessageEncoding.CDR,
            schema_id=schema_id,
            metadata={"offered_qos_profiles": state.qos_yaml, "topic_type_hash": state.type_hash},
        )

    def _finish_file(self, open_file: _OpenFile) -> None:
        open_file.mcap.flush()
        self._pending_counts = {}
        self._finished.append(open_file.stats)
        info = self._bag_information(include_open=False)
        serialized = yaml.dump(info, Dumper=_YAML_DUMPER, sort_keys=False, default_flow_style=False)
        open_file.mcap.add_metadata(
            "rosbag2", {"ROS_DISTRO": self._ros_distro, "serialized_metadata": serialized}
        )
        open_file.mcap.finish()
        open_file.stream.flush()
        if self._fsync:
            os.fsync(open_file.stream.fileno())
        open_file.stream.close()

    def _suspend(self, exc: OSError) -> None:
        """A file operation failed: abandon the current file, count its open chunk as dropped."""
        self._fault = f"{exc.strerror or exc}" + (f" ({exc.filename})" if getattr(exc, "filename", None) else "")
        self._suspensions += 1
        lost = sum(self._pending_counts.values())
        for name, count in self._pending_counts.items():
            self._topics[name].message_count -= count
        self._file.stats.message_count -= lost
        self._dropped += lost
        self._pending_counts = {}
        self._pending_bytes = 0
        _close_quietly(self._file.stream)  # the buffered tail is lost with the open chunk
        if self._file.stats not in self._finished:
            self._finished.append(self._file.stats)
        self._resume_at = time.monotonic() + RESUME_INTERVAL_S

    def _try_resume(self) -> bool:
        """At most once a second: start the next file; True when recording goes on."""
        if time.monotonic() < self._resume_at:
            return False
        self._resume_at = time.monotonic() + RESUME_INTERVAL_S
        index, abandoned = len(self._finished), self._file
        try:
            self._file = self._open_file(index)
            self._fault = None
            self._write_metadata_yaml()
        except OSError as exc:
            if self._file is not abandoned:
                _close_quietly(self._file.stream)
            self._file, self._fault = abandoned, f"{exc.strerror or exc}"
            try:
                (self._path / f"{self._path.name}_{index}.mcap").unlink(missing_ok=True)
            except OSError:
                pass
            return False
        return True

    def _split_due(self, size: int, since_file_start_ns: int) -> bool:
        if self._max_bytes is not None and self._file_bytes + self._pending_bytes + size > self._max_bytes:
            return True
        return self._max_duration_ns is not None and since_file_start_ns >= self._max_duration_ns

    def _split(self) -> None:
        index = len(self._finished) + 1
        self._finish_file(self._file)
        self._file = self._open_file(index)
        self._write_metadata_yaml()

    def _flush_chunk(self) -> None:
        self._file.mcap.flush()
        self._pending_counts = {}
        if self._fsync:
            os.fsync(self._file.stream.fileno())
        self._file_bytes = self._file.stream.tell()
        self._pending_bytes = 0
        self._last_flush = time.monotonic()
        if self._last_flush - self._last_metadata >= METADATA_REWRITE_INTERVAL_S:
            self._write_metadata_yaml()

    # -- metadata ---------------------------------------------------------------------------

    def _bag_information(self, *, include_open: bool) -> dict[str, Any]:
        """The ``rosbag2_bagfile_information`` mapping (rosbag2_storage BagMetadata, v9)."""
        files = [*self._finished, *([self._file.stats] if include_open else [])]
        used = [f for f in files if f.message_count]
        start = min((f.start_ns for f in used), default=0)
        end = max((f.end_ns for f in used), default=0)
        return {
            "version": BAG_FORMAT_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": end - start},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": sum(f.message_count for f in files),
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": t.name,
                        "type": t.type_name,
                        "serialization_format": MessageEncoding.CDR,
                        "offered_qos_profiles": t.qos_profiles,
                        "type_description_hash": t.type_hash,
                    },
                    "message_count": t.message_count,
                }
                for t in self._topics.values()
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [f.name for f in files],
            "files": [
                {
                    "path": f.name,
                    "starting_time": {"nanoseconds_since_epoch": f.start_ns},
                    "duration": {"nanoseconds": f.end_ns - f.start_ns},
                    "message_count": f.message_count,
                }
                for f in files
            ],
            "custom_data": dict(self._custom_data) or None,
            "ros_distro": self._ros_distro,
        }

    def _write_metadata_yaml(self) -> None:
        info = self._bag_information(include_open=not self._closed)
        text = yaml.dump(
            {"rosbag2_bagfile_information": info},
            Dumper=_YAML_DUMPER,
            sort_keys=False,
            default_flow_style=False,
        )
        target = self._path / "metadata.yaml"
        tmp = self._path / "metadata.yaml.tmp"
        with open(tmp, "w", encoding="utf-8") as handle:
            handle.write(text)
            if self._fsync:
                handle.flush()
                os.fsync(handle.fileno())
        os.replace(tmp, target)
        self._last_metadata = time.monotonic()

    # -- checks -----------------------------------------------------------------------------

    def _check_open(self) -> None:
        if self._closed:
            raise ValueError(f"BagWriter for {str(self._path)!r} is closed")

    @staticmethod
    def _check_custom(key: object, value: object) -> None:
        if not isinstance(key, str) or not key or not isinstance(value, str):
            raise ValueError(f"custom_data needs a non-empty str key and a str value, got {key!r}: {value!r}")


def _close_quietly(stream: IO[bytes]) -> None:
    try:
        stream.close()
    except OSError:
        pass  # a full disk refuses the buffered tail too


def _flush_periodically(ref: weakref.ref[BagWriter], stop: threading.Event, period_s: float) -> None:
    """Background loop: close due chunks until the writer is closed or garbage-collected."""
    while not stop.wait(period_s):
        writer = ref()
        if writer is None:
            return
        writer.flush_if_due()
        del writer
