"""A probe set of hostile recordings, each built from a real flexaxis recording or from scratch.

Each maker takes a good bag directory (for the ones that damage a real recording) and a
directory to write into, and returns the path to hand to ``analyze`` / ``replay``. The
bombs are built by streaming compression, so making them needs no more memory than they
are meant to cost a careless reader.
"""

from __future__ import annotations

import io
import os
import shutil
import struct
from pathlib import Path

import lz4.frame
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.records import Channel, Chunk, Header, Message, Metadata, Schema

MAGIC = b"\x89MCAP0\r\n"
_MIB = 1024 * 1024


def mcap_file(bag: Path) -> Path:
    return sorted(bag.glob("*.mcap"))[0]


def _records(*records: object) -> bytes:
    builder = RecordBuilder()
    for record in records:
        record.write(builder)  # type: ignore[attr-defined]
    return builder.end()


def _header_end(data: bytes) -> int:
    """Offset just after the Header record that follows the magic."""
    (length,) = struct.unpack_from("<Q", data, len(MAGIC) + 1)
    return len(MAGIC) + 9 + length


def _insert_after_header(good: Path, out: Path, extra: bytes) -> Path:
    """A copy of ``good``'s bag directory whose first file has ``extra`` right after its header."""
    shutil.copytree(good, out)
    file = mcap_file(out)
    data = file.read_bytes()
    cut = _header_end(data)
    file.write_bytes(data[:cut] + extra + data[cut:])
    return out


def _stream_zeros(write, total: int) -> None:
    block = bytes(_MIB)
    for _ in range(total // _MIB):
        write(block)


def zstd_bomb(total: int, *, content_size: bool) -> bytes:
    """A zstd frame of ``total`` zero bytes (about 32 000 : 1), its content size declared or not."""
    sink = io.BytesIO()
    compressor = zstandard.ZstdCompressor(level=3, write_content_size=content_size)
    with compressor.stream_writer(sink, size=total if content_size else -1, closefd=False) as writer:
        _stream_zeros(writer.write, total)
    return sink.getvalue()


def lz4_bomb(total: int) -> bytes:
    """An lz4 frame of ``total`` zero bytes (about 250 : 1)."""
    compressor = lz4.frame.LZ4FrameCompressor()
    parts = [compressor.begin()]
    _stream_zeros(lambda block: parts.append(compressor.compress(block)), total)
    parts.append(compressor.flush())
    return b"".join(parts)


def bomb_chunk(compression: str, payload: bytes, declared: int) -> bytes:
    return _records(Chunk(compression=compression, data=payload, message_start_time=0, message_end_time=0,
                          uncompressed_crc=0, uncompressed_size=declared))


def truncated(good: Path, out: Path) -> Path:
    shutil.copytree(good, out)
    file = mcap_file(out)
    data = file.read_bytes()
    file.write_bytes(data[: len(data) * 3 // 5])
    return out


def random_after_magic(out: Path) -> Path:
    out.write_bytes(MAGIC + os.urandom(64 * 1024))
    return out


def random_after_header(out: Path) -> Path:
    out.write_bytes(MAGIC + _records(Header(profile="ros2", library="probe")) + os.urandom(64 * 1024))
    return out


def huge_record(good: Path, out: Path) -> Path:
    """A record whose length field claims 2^63 bytes, inside an otherwise good recording."""
    return _insert_after_header(good, out, struct.pack("<BQ", 0x06, 1 << 63))


def zstd_bomb_bag(good: Path, out: Path, *, declared: int, content_size: bool, total: int = 1024 * _MIB) -> Path:
    return _insert_after_header(good, out, bomb_chunk("zstd", zstd_bomb(total, content_size=content_size), declared))


def lz4_bomb_bag(good: Path, out: Path, *, declared: int, total: int = 512 * _MIB) -> Path:
    return _insert_after_header(good, out, bomb_chunk("lz4", lz4_bomb(total), declared))


def alias_bomb_text(levels: int = 9, width: int = 9) -> str:
    """A billion-laughs document: ``width ** levels`` leaves from a few hundred bytes."""
    lines = [f"a0: &a0 [{', '.join(['lol'] * width)}]"]
    for level in range(1, levels):
        lines.append(f"a{level}: &a{level} [{', '.join([f'*a{level - 1}'] * width)}]")
    return "\n".join(lines) + "\n"


def alias_bomb_metadata(good: Path, out: Path) -> Path:
    """metadata.yaml whose custom_data holds an alias bomb."""
    shutil.copytree(good, out)
    meta = out / "metadata.yaml"
    bomb = "".join(f"  {line}\n" for line in alias_bomb_text().splitlines())
    text = meta.read_text()
    meta.write_text("bomb:\n" + bomb + text.replace("custom_data:\n", "custom_data:\n    bomb: *a8\n", 1))
    return out


def alias_bomb_in_file(good: Path, out: Path) -> Path:
    """A single .mcap (no metadata.yaml beside it) whose rosbag2 metadata record is an alias bomb,
    and a channel whose offered_qos_profiles is one too."""
    out.mkdir()
    data = mcap_file(good).read_bytes()
    cut = _header_end(data)
    bomb = alias_bomb_text() + "rosbag2_bagfile_information:\n  custom_data:\n    x: *a8\n"
    extra = _records(
        Schema(id=900, name="std_msgs/msg/String", encoding="ros2msg", data=b"string data"),
        Channel(id=900, topic="/probe", message_encoding="cdr", schema_id=900,
                metadata={"offered_qos_profiles": alias_bomb_text() + "- *a8\n"}),
        Message(channel_id=900, log_time=1, publish_time=1, sequence=0, data=b"\x00\x01\x00\x00\x01\x00\x00\x00\x00"),
        Metadata(name="rosbag2", metadata={"serialized_metadata": bomb}),
    )
    file = out / "probe.mcap"
    file.write_bytes(data[:cut] + extra + data[cut:])
    return file


def python_tag_metadata(good: Path, out: Path) -> Path:
    shutil.copytree(good, out)
    marker = out.parent / f"{out.name}-ran"
    (out / "metadata.yaml").write_text(
        f"rosbag2_bagfile_information: !!python/object/apply:os.system ['touch {marker}']\n")
    return out


def path_traversal(good: Path, out: Path) -> Path:
    """metadata.yaml listing files outside the bag directory."""
    shutil.copytree(good, out)
    meta = out / "metadata.yaml"
    text = meta.read_text()
    name = mcap_file(out).name
    meta.write_text(text.replace(f"- {name}", "- ../../../../etc/passwd\n  - /etc/shadow", 1))
    return out


def symlink_to_passwd(out: Path) -> Path:
    out.symlink_to("/etc/passwd")
    return out


