"""Rewrite what is readable of an unfinished bag as a finished one (:func:`recover_bag`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from flexaxis_sim.bag.reader import open_bag
from flexaxis_sim.bag.writer import BagWriter

__all__ = ["recover_bag"]


def recover_bag(source: str | Path, destination: str | Path, **writer_options: Any) -> list[str]:
    """Copy what is readable of ``source`` into a new, finished bag directory ``destination``.

    Meant for a bag that a crash left unfinished (its last file has no summary and footer,
    so rosbags and the MCAP index readers refuse it): every message up to the last complete
    chunk is written again, with its log and publish times, topics, types and offered QoS,
    through :class:`BagWriter` (``writer_options`` go to it). The
    types must be installed here (their schemas are rebuilt from the .msg files). Returns
    the problems found in ``source``.
    """
    bag = open_bag(source)
    options = dict(writer_options)
    if bag.metadata is not None:
        custom = bag.metadata.get("custom_data")
        if isinstance(custom, dict) and "custom_data" not in options:
            options["custom_data"] = {str(k): str(v) for k, v in custom.items()}
        if isinstance(bag.metadata.get("ros_distro"), str) and "ros_distro" not in options:
            options["ros_distro"] = bag.metadata["ros_distro"] or None
    with BagWriter(destination, **options) as writer:
        added: set[str] = set()

        def declare(topic: str) -> None:
            info = bag.topics[topic]
            writer.add_topic(topic, info.type_name, info.offered_qos_profiles or None)
            added.add(topic)

        for record in bag.records():
            if record.topic not in added:
                declare(record.topic)
            writer.write(record.topic, record.data, record.log_time_ns, record.publish_time_ns)
        for topic in bag.topics:
            if topic not in added:
                declare(topic)
    return list(bag.problems)
