"""Tolerant reading of rosbag2 MCAP recordings (a bag directory or a single ``.mcap`` file).

``open_bag(path)`` gives a :class:`BagReader`; iterating it yields
``BagMessage(topic, type_name, data, log_time_ns)`` in file order (the order of
writing), file after file in the order metadata.yaml lists them; :meth:`BagReader.records`
yields the full :class:`BagRecord` (with the publish time). The records are scanned
sequentially, so a file that lacks its summary and footer (the writer was killed, or bytes
were cut off) yields every message up to its last complete chunk; what went wrong is then
listed in ``BagReader.problems`` instead of raised. A file that is not a ros2 MCAP at all
gives a :class:`BagError` with the reason. The message bytes are never decoded here
(:mod:`.messages` does that, with rclpy).

Nothing in a file is trusted before it is checked: a record's declared length against the
bytes left in the file and :class:`ReadLimits`, a chunk's declared uncompressed size against
the limits before decompressing, and decompression itself stops at the declared size, so a
few kilobytes cannot make the reader allocate gigabytes. metadata.yaml is loaded with bounded
aliases (:mod:`.bounded_yaml`). A problem list longer than ``ReadLimits.max_problems`` keeps
its first entries and counts the rest.
"""

from __future__ import annotations

import io
import os
import re
import struct
import zlib
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO, NamedTuple

import yaml
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Header, Metadata, Schema
from mcap.well_known import Profile

from flexaxis_sim.bag.bounded_yaml import MAX_YAML_BYTES, load_bounded_yaml

MCAP_MAGIC = b"\x89MCAP0\r\n"
_RECORD_HEAD = struct.Struct("<BQ")
_MESSAGE_HEAD = struct.Struct("<HIQQ")
_FILE_INDEX = re.compile(r"_(\d+)\.mcap$")
_PARSE_ERRORS = (McapError, struct.error, UnicodeDecodeError, ValueError, KeyError, IndexError)
_MIB = 1024 * 1024
_READ_OPCODES = frozenset(
    (Opcode.CHUNK, Opcode.MESSAGE, Opcode.SCHEMA, Opcode.CHANNEL, Opcode.METADATA, Opcode.FOOTER)
)


class BagError(ValueError):
    """The path is not a readable rosbag2 MCAP recording; the message says why."""


@dataclass(frozen=True)
class ReadLimits:
    """Ceilings a recording must stay under; rosbag2's MCAP chunks are about 1 MiB.

    max_record_bytes: one top-level record (a chunk as stored, a message, a schema).
    max_chunk_bytes: one chunk's records after decompression.
    max_metadata_bytes: metadata.yaml.
    max_problems: problems listed before the rest are only counted.
    """

    max_record_bytes: int = 64 * _MIB
    max_chunk_bytes: int = 64 * _MIB
    max_metadata_bytes: int = MAX_YAML_BYTES
    max_problems: int = 100

    def __post_init__(self) -> None:
        for name in ("max_record_bytes", "max_chunk_bytes", "max_metadata_bytes", "max_problems"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 1 << 40:
                raise ValueError(f"{name} must be an integer in [1, 2**40], got {value!r}")


class BagMessage(NamedTuple):
    """One recorded message: raw CDR ``data`` as it was written."""

    topic: str
    type_name: str
    data: bytes
    log_time_ns: int


class BagRecord(NamedTuple):
    """One recorded message with both its times (what a copy of the bag needs)."""

    topic: str
    type_name: str
    data: bytes
    log_time_ns: int
    publish_time_ns: int


@dataclass
class TopicInfo:
    """A topic as the recording declares it (from its MCAP Channel and Schema records)."""

    topic: str
    type_name: str
    message_encoding: str
    schema_encoding: str
    schema_text: str
    offered_qos_profiles: str
    type_description_hash: str = ""


@dataclass
class BagReader:
    """A recording opened by :func:`open_bag`; iterate it for :class:`BagMessage` items.

    ``problems`` lists what the last full pass found wrong (truncation, bad chunks,
    unlisted or missing files); ``topics`` and ``metadata_records`` fill in while reading.
    """

    path: Path
    files: list[Path]
    metadata: dict[str, Any] | None = None
    problems: list[str] = field(default_factory=list)
    topics: dict[str, TopicInfo] = field(default_factory=dict)
    metadata_records: list[tuple[str, dict[str, str]]] = field(default_factory=list)
    limits: ReadLimits = field(default_factory=ReadLimits)
    problems_not_listed: int = 0
    _open_problems: list[str] = field(default_factory=list, repr=False, init=False)
    _cut_at_start: set[Path] = field(default_factory=set, repr=False, init=False)

    def __iter__(self) -> Iterator[BagMessage]:
        return self.messages()

    def messages(self, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
        """Messages of all files in order, optionally only those of ``topics``."""
        for record in self.records(topics):
            yield BagMessage(*record[:4])

    def records(self, topics: Iterable[str] | None = None) -> Iterator[BagRecord]:
        """Like :meth:`messages`, each message with its publish time too."""
        wanted = None if topics is None else set(topics)
        self.problems = list(self._open_problems)
        self.problems_not_listed = 0
        self.metadata_records = []
        for path in self.files:
            if path not in self._cut_at_start:
                yield from _FileScan(self, path).records(wanted)

    @property
    def complete(self) -> bool:
        """True if the last pass found no problem."""
        return not self.problems

    def add_problem(self, text: str) -> None:
        """List a problem, or count it once ``limits.max_problems`` are listed."""
        if len(self.problems) < self.limits.max_problems:
            self.problems.append(text)
            return
        self.problems_not_listed += 1
        note = f"... and {self.problems_not_listed} more problems not listed"
        if self.problems_not_listed == 1:
            self.problems.append(note)
        else:
            self.problems[-1] = note


def open_bag(path: str | Path, limits: ReadLimits | None = None) -> BagReader:
    """Open a rosbag2 directory (metadata.yaml + .mcap files) or one ``.mcap`` file.

    Raises BagError if the path does not exist, holds no MCAP file, or a file is not a
    ros2 MCAP (bad magic, no Header record, another profile).
    """
    root = Path(path)
    limits = limits if limits is not None else ReadLimits()
    if not root.exists():
        raise BagError(f"{str(root)!r} does not exist")
    if root.is_dir():
        bag = _open_directory(root, limits)
    else:
        bag = BagReader(path=root, files=[root], limits=limits)
    for file in bag.files:
        problem = _check_start(file, single=not root.is_dir())
        if problem:
            bag._open_problems.append(problem)
            bag._cut_at_start.add(file)
    bag.problems = list(bag._open_problems)
    return bag


def read_metadata_yaml(path: Path, limits: ReadLimits) -> Any:
    """The parsed metadata.yaml, its size checked before reading and its aliases bounded."""
    size = path.stat().st_size
    if size > limits.max_metadata_bytes:
        raise BagError(f"metadata.yaml is {size} bytes, over the limit of {limits.max_metadata_bytes} bytes")
    return load_bounded_yaml(path.read_bytes(), max_bytes=limits.max_metadata_bytes)


def _open_directory(root: Path, limits: ReadLimits) -> BagReader:
    problems: list[str] = []
    on_disk = sorted(root.glob("*.mcap"), key=_file_order)
    metadata: dict[str, Any] | None = None
    listed: list[Path] = []
    meta_path = root / "metadata.yaml"
    if meta_path.exists():
        try:
            loaded = read_metadata_yaml(meta_path, limits)
            metadata = loaded["rosbag2_bagfile_information"]
            if not isinstance(metadata, dict) or not isinstance(metadata["relative_file_paths"], list):
                raise TypeError("rosbag2_bagfile_information.relative_file_paths is not a list")
            listed = [root / Path(str(p)).name for p in metadata["relative_file_paths"]]
        except (OSError, BagError, yaml.YAMLError, KeyError, TypeError) as err:
            problems.append(
                f"metadata.yaml is unreadable ({type(err).__name__}: {_shorten(str(err))}); "
                "using the .mcap files found"
            )
            metadata = None
    else:
        problems.append("metadata.yaml is missing; using the .mcap files found, in index order")
    if metadata is not None:
        if metadata.get("storage_identifier") not in (None, "mcap"):
            raise BagError(
                f"{str(root)!r}: storage_identifier is {_shorten(repr(metadata.get('storage_identifier')))}, "
                "only 'mcap' is read"
            )
        missing = [p for p in listed if not p.exists()]
        for p in missing:
            problems.append(f"{p.name} is listed in metadata.yaml but missing")
        extra = [p for p in on_disk if p not in listed]
        for p in extra:
            problems.append(f"{p.name} is not listed in metadata.yaml; read after the listed files")
        files = [p for p in listed if p.exists()] + extra
    else:
        files = on_disk
    if not files:
        raise BagError(f"{str(root)!r} holds no .mcap file")
    bag = BagReader(path=root, files=files, metadata=metadata, limits=limits)
    bag._open_problems.extend(problems)
    return bag


def _shorten(text: str, limit: int = 200) -> str:
    """``text`` cut to ``limit`` characters: messages never repeat a whole hostile input."""
    return text if len(text) <= limit else f"{text[:limit]}... ({len(text)} characters)"


def _file_order(path: Path) -> tuple[int, str]:
    match = _FILE_INDEX.search(path.name)
    return (int(match.group(1)) if match else -1, path.name)


def _check_start(path: Path, *, single: bool) -> str | None:
    """BagError unless the file starts like a ros2 MCAP; a problem text if it is cut off early.

    An empty file is an error when it is the whole bag, a problem inside a bag directory
    (the writer was killed right after starting a new file).
    """
    head_size = len(MCAP_MAGIC) + _RECORD_HEAD.size
    try:
        with open(path, "rb") as handle:
            start = handle.read(head_size)
            if len(start) < len(MCAP_MAGIC):
                if not MCAP_MAGIC.startswith(start) or (single and not start):
                    raise BagError(f"{str(path)!r} is not an MCAP file ({len(start)} bytes, no MCAP magic)")
                return f"{path.name}: only {len(start)} bytes, cut off before the MCAP header"
            if start[: len(MCAP_MAGIC)] != MCAP_MAGIC:
                raise BagError(f"{str(path)!r} is not an MCAP file (it does not start with the MCAP magic)")
            if len(start) < head_size:
                return f"{path.name}: cut off inside the MCAP header"
            opcode, length = _RECORD_HEAD.unpack_from(start, len(MCAP_MAGIC))
            if opcode != Opcode.HEADER:
                raise BagError(
                    f"{str(path)!r} is not a valid MCAP file (first record is opcode {opcode:#x}, not Header)"
                )
            body = handle.read(min(length, 1 << 20))
    except OSError as err:
        raise BagError(f"{str(path)!r} cannot be read: {err}") from None
    if len(body) < length:
        return f"{path.name}: cut off inside the MCAP header"
    try:
        header = Header.read(ReadDataStream(io.BytesIO(body)))
    except _PARSE_ERRORS as err:
        raise BagError(f"{str(path)!r} has a corrupt MCAP Header record: {err}") from None
    if header.profile != Profile.ROS2:
        raise BagError(f"{str(path)!r} has MCAP profile {header.profile!r}, not a rosbag2 ('ros2') recording")
    return None


class _FileScan:
    """One sequential pass over one file: records, chunks, messages; problems to the bag."""

    def __init__(self, bag: BagReader, path: Path) -> None:
        self.bag = bag
        self.path = path
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.unknown_channels: set[int] = set()

    def problem(self, text: str) -> None:
        self.bag.add_problem(f"{self.path.name}: {text}")

    def records(self, wanted: set[str] | None) -> Iterator[BagRecord]:
        try:
            handle = open(self.path, "rb")
        except OSError as err:
            self.problem(f"cannot be read ({err})")
            return
        with handle:
            handle.seek(len(MCAP_MAGIC))  # open_bag checked the magic and the header
            yield from self._records(handle, wanted)

    def _records(self, handle: BinaryIO, wanted: set[str] | None) -> Iterator[BagRecord]:
        """Walk the top-level records; stop with a problem at the first incomplete one."""
        size = os.fstat(handle.fileno()).st_size
        offset = len(MCAP_MAGIC)
        while True:
            head = handle.read(_RECORD_HEAD.size)
            if not head:
                self.problem(
                    f"ends at byte {offset} without summary and footer (writer stopped or file cut off)"
                )
                return
            if len(head) < _RECORD_HEAD.size:
                self.problem(f"cut off at byte {offset + len(head)} inside a record header")
                return
            opcode, length = _RECORD_HEAD.unpack(head)
            remaining = size - offset - _RECORD_HEAD.size
            if length > remaining:
                self.problem(
                    f"cut off at byte {size}: the record at offset {offset} (opcode {opcode:#x}) needs "
                    f"{length} bytes, {max(remaining, 0)} remain; the records before it were read"
                )
                return
            record_offset, offset = offset, offset + _RECORD_HEAD.size + length
            if opcode not in _READ_OPCODES:
                handle.seek(length, os.SEEK_CUR)  # indexes, statistics, attachments, unknown
                continue
            if length > self.bag.limits.max_record_bytes:
                self.problem(
                    f"record at offset {record_offset} (opcode {opcode:#x}) declares {length} bytes, over the "
                    f"limit of {self.bag.limits.max_record_bytes}; skipped"
                )
                handle.seek(length, os.SEEK_CUR)
                continue
            body = memoryview(handle.read(length))
            if opcode == Opcode.CHUNK:
                yield from self._chunk(body, record_offset, wanted)
            elif opcode == Opcode.MESSAGE:
                message = self._message(body, record_offset, wanted)
                if message is not None:
                    yield message
            elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
                self._declaration(opcode, body)
            elif opcode == Opcode.METADATA:
                self._metadata(body)
            else:  # FOOTER
                if handle.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
                    self.problem("the footer is not followed by the closing MCAP magic")
                return

    def _chunk(self, body: memoryview, offset: int, wanted: set[str] | None) -> Iterator[BagRecord]:
        try:
            chunk = Chunk.read(ReadDataStream(io.BytesIO(body)))
            records = _decompress(chunk, self.bag.limits.max_chunk_bytes)
        except _PARSE_ERRORS as err:
            self.problem(f"chunk at offset {offset} skipped: {err}")
            return
        if chunk.uncompressed_crc and zlib.crc32(records) != chunk.uncompressed_crc:
            self.problem(f"chunk at offset {offset} skipped: CRC mismatch")
            return
        view = memoryview(records)
        position, end = 0, len(view)
        while position < end:
            if position + _RECORD_HEAD.size > end:
                self.problem(f"chunk at offset {offset}: truncated record at its end")
                return
            opcode, length = _RECORD_HEAD.unpack_from(view, position)
            start = position + _RECORD_HEAD.size
            if length > end - start:
                self.problem(f"chunk at offset {offset}: record overruns the chunk")
                return
            inner = view[start : start + length]
            position = start + length
            if opcode == Opcode.MESSAGE:
                message = self._message(inner, offset, wanted)
                if message is not None:
                    yield message
            elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
                self._declaration(opcode, inner)

    def _message(self, body: memoryview, offset: int, wanted: set[str] | None) -> BagRecord | None:
        if len(body) < _MESSAGE_HEAD.size:
            self.problem(f"message record near offset {offset} is too short ({len(body)} bytes)")
            return None
        channel_id, _sequence, log_time, publish_time = _MESSAGE_HEAD.unpack_from(body, 0)
        channel = self.channels.get(channel_id)
        if channel is None:
            if channel_id not in self.unknown_channels:
                self.unknown_channels.add(channel_id)
                self.problem(f"messages on undeclared channel {channel_id} skipped")
            return None
        if wanted is not None and channel.topic not in wanted:
            return None
        schema = self.schemas.get(channel.schema_id)
        type_name = schema.name if schema is not None else ""
        return BagRecord(channel.topic, type_name, bytes(body[_MESSAGE_HEAD.size :]), log_time, publish_time)

    def _declaration(self, opcode: int, body: memoryview) -> None:
        try:
            stream = ReadDataStream(io.BytesIO(body))
            if opcode == Opcode.SCHEMA:
                schema = Schema.read(stream)
                self.schemas[schema.id] = schema
                return
            channel = Channel.read(stream)
        except _PARSE_ERRORS as err:
            kind = "Schema" if opcode == Opcode.SCHEMA else "Channel"
            self.problem(f"corrupt {kind} record skipped: {err}")
            return
        self.channels[channel.id] = channel
        schema = self.schemas.get(channel.schema_id)
        if schema is None:
            self.problem(f"channel {channel.topic!r} refers to unknown schema {channel.schema_id}")
        known = self.bag.topics.get(channel.topic)
        type_name = schema.name if schema is not None else ""
        if known is not None and known.type_name != type_name:
            self.problem(f"topic {channel.topic!r} has type {type_name!r} here, {known.type_name!r} before")
        if known is None or (not known.type_name and type_name):
            self.bag.topics[channel.topic] = TopicInfo(
                topic=channel.topic,
                type_name=type_name,
                message_encoding=channel.message_encoding,
                schema_encoding=schema.encoding if schema is not None else "",
                schema_text=schema.data.decode("utf-8", "replace") if schema is not None else "",
                offered_qos_profiles=channel.metadata.get("offered_qos_profiles", ""),
                type_description_hash=channel.metadata.get("topic_type_hash", ""),
            )

    def _metadata(self, body: memoryview) -> None:
        try:
            record = Metadata.read(ReadDataStream(io.BytesIO(body)))
        except _PARSE_ERRORS as err:
            self.problem(f"corrupt Metadata record skipped: {err}")
            return
        self.bag.metadata_records.append((record.name, dict(record.metadata)))


def _decompress(chunk: Chunk, max_bytes: int) -> bytes:
    """The chunk's records; never more than its declared size (itself at most ``max_bytes``) is produced."""
    if chunk.uncompressed_size > max_bytes:
        raise ValueError(f"declares {chunk.uncompressed_size} uncompressed bytes, over the limit of {max_bytes}")
    # One byte past the declared size tells "more than declared" without producing the rest.
    bound = chunk.uncompressed_size + 1
    if chunk.compression == "":
        records = chunk.data
    elif chunk.compression == "zstd":
        import zstandard

        try:
            # stream_reader, not decompress(): the frame's own content size is not trusted either.
            with zstandard.ZstdDecompressor().stream_reader(bytes(chunk.data)) as reader:
                parts: list[bytes] = []
                produced = 0
                while produced < bound:
                    part = reader.read(bound - produced)
                    if not part:
                        break
                    parts.append(part)
                    produced += len(part)
            records = b"".join(parts)
        except (zstandard.ZstdError, MemoryError) as err:
            raise ValueError(f"zstd: {err}") from None
    elif chunk.compression == "lz4":
        import lz4.frame

        try:
            records = lz4.frame.LZ4FrameDecompressor().decompress(bytes(chunk.data), max_length=bound)
        except (RuntimeError, ValueError, MemoryError) as err:
            raise ValueError(f"lz4: {err}") from None
    else:
        raise ValueError(f"unsupported chunk compression {_shorten(repr(chunk.compression))}")
    if len(records) != chunk.uncompressed_size:
        raise ValueError(f"chunk holds {len(records)} bytes, its header says {chunk.uncompressed_size}")
    return records
