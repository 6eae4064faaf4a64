"""What a recording declares about itself: its topics and its ``custom_data``.

Both come from metadata.yaml when there is one; a single ``.mcap`` file (or a bag whose
metadata.yaml is lost) is read instead: its Channel records and its rosbag2 metadata record.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from flexaxis_sim.bag.bounded_yaml import load_bounded_yaml
from flexaxis_sim.bag.reader import BagError, BagReader, ReadLimits, read_metadata_yaml

__all__ = ["bag_custom_data", "declared_topics"]


def declared_topics(bag: BagReader) -> dict[str, str]:
    """Topic name -> type name, from metadata.yaml, else from one pass over the Channel records.

    Without metadata.yaml, that pass also collects the files' metadata records
    (where :func:`bag_custom_data` finds the custom data of a single .mcap).
    """
    names: dict[str, str] = {}
    if bag.metadata is not None:
        for entry in bag.metadata.get("topics_with_message_count") or []:
            try:
                names[str(entry["topic_metadata"]["name"])] = str(entry["topic_metadata"]["type"])
            except (KeyError, TypeError):
                continue
    if not names or bag.metadata is None:
        for _ in bag.messages(()):
            pass
        names = {name: info.type_name for name, info in bag.topics.items()}
    return names


def _sibling_metadata(file: Path, limits: ReadLimits) -> dict[str, Any] | None:
    """The bag information of the metadata.yaml beside ``file`` if it lists that file."""
    try:
        loaded = read_metadata_yaml(file.parent / "metadata.yaml", limits)
        info = loaded["rosbag2_bagfile_information"]
        listed = [Path(str(p)).name for p in info["relative_file_paths"]]
    except (OSError, BagError, yaml.YAMLError, KeyError, TypeError):
        return None
    return info if isinstance(info, dict) and file.name in listed else None


def bag_custom_data(bag: BagReader) -> dict[str, str]:
    """custom_data of metadata.yaml (the bag's, or the one beside a single .mcap of a bag directory),
    else of the last rosbag2 metadata record (written when a file is finished)."""
    metadata = bag.metadata if bag.metadata is not None or bag.path.is_dir() else _sibling_metadata(bag.path, bag.limits)
    if metadata is not None and isinstance(metadata.get("custom_data"), dict):
        return {str(k): str(v) for k, v in metadata["custom_data"].items()}
    for name, record in reversed(bag.metadata_records):
        if name != "rosbag2" or "serialized_metadata" not in record:
            continue
        try:
            info = load_bounded_yaml(record["serialized_metadata"])
        except yaml.YAMLError:
            continue
        if isinstance(info, dict):
            info = info.get("rosbag2_bagfile_information", info)
        if isinstance(info, dict) and isinstance(info.get("custom_data"), dict):
            return {str(k): str(v) for k, v in info["custom_data"].items()}
    return {}
