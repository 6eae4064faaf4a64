"""rosbag2-compatible MCAP recordings: the writer, the tolerant reader and what sits on them.

- :class:`BagWriter` (:mod:`.writer`): records serialized messages to a bag directory,
  crash-safe chunk by chunk, split by size or duration.
- :func:`open_bag` gives a :class:`BagReader` (:mod:`.reader`): the messages of a bag
  directory or one ``.mcap`` file in file order, as far as they can be read, with the
  problems found; :class:`BagError` for an input that is not a ros2 MCAP recording;
  :class:`ReadLimits` bounds what a file may make it allocate (:mod:`.bounded_yaml` for YAML).
- :func:`bag_summary` (:mod:`.summary`), :func:`recover_bag` (:mod:`.recovery`).
- :func:`declared_topics`, :func:`bag_custom_data` (:mod:`.metadata`): what a recording
  declares; :func:`find_topics` (:mod:`.topics`): its flexaxis topics as a :class:`TopicSet`.
- :func:`message_class`, :func:`deserialize` (:mod:`.messages`): recorded bytes as rclpy
  messages.

Importing this package imports neither rclpy (:mod:`.messages` imports it when it
decodes) nor matplotlib.
"""

from __future__ import annotations

from flexaxis_sim.bag.messages import deserialize, deserialize_reports, message_class
from flexaxis_sim.bag.metadata import bag_custom_data, declared_topics
from flexaxis_sim.bag.reader import BagError, BagMessage, BagReader, BagRecord, ReadLimits, TopicInfo, open_bag
from flexaxis_sim.bag.recovery import recover_bag
from flexaxis_sim.bag.summary import BagSummary, TopicSummary, bag_summary
from flexaxis_sim.bag.topics import NoFlexaxisTopicsError, TopicSet, find_topics, is_topic
from flexaxis_sim.bag.writer import BagWriter

__all__ = [
    "BagError",
    "BagMessage",
    "BagReader",
    "BagRecord",
    "BagSummary",
    "BagWriter",
    "NoFlexaxisTopicsError",
    "ReadLimits",
    "TopicInfo",
    "TopicSet",
    "TopicSummary",
    "bag_custom_data",
    "bag_summary",
    "declared_topics",
    "deserialize",
    "deserialize_reports",
    "find_topics",
    "is_topic",
    "message_class",
    "open_bag",
    "recover_bag",
]
