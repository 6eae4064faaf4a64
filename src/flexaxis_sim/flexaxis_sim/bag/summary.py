"""A readable account of a recording: :func:`bag_summary` reads every message and reports
topics, types, counts per topic, time range and problems (what ``ros2 bag info`` shows)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from flexaxis_sim.bag.reader import open_bag

__all__ = ["BagSummary", "TopicSummary", "bag_summary"]


@dataclass
class TopicSummary:
    """One topic of a :class:`BagSummary`: its type, message count and first and last log times."""

    type_name: str
    message_count: int = 0
    first_ns: int | None = None
    last_ns: int | None = None


@dataclass
class BagSummary:
    """What :func:`bag_summary` found by reading every message of a recording."""

    path: Path
    files: list[Path]
    topics: dict[str, TopicSummary]
    message_count: int
    start_ns: int | None
    end_ns: int | None
    problems: list[str]

    @property
    def duration_s(self) -> float:
        if self.start_ns is None or self.end_ns is None:
            return 0.0
        return (self.end_ns - self.start_ns) * 1e-9

    @property
    def complete(self) -> bool:
        return not self.problems

    def format(self) -> str:
        """A readable multi-line report (what ``ros2 bag info`` shows, plus problems)."""
        lines = [
            f"bag:      {self.path}",
            f"files:    {', '.join(p.name for p in self.files)}",
            f"messages: {self.message_count}",
            f"duration: {self.duration_s:.3f} s",
        ]
        width = max((len(t) for t in self.topics), default=0)
        for topic, info in self.topics.items():
            lines.append(f"  {topic:<{width}}  {info.type_name}  {info.message_count}")
        lines.extend(f"problem:  {p}" for p in self.problems)
        return "\n".join(lines)


def bag_summary(path: str | Path) -> BagSummary:
    """Scan a recording: topics, types, counts per topic, time range and problems found.

    Counts come from reading the messages, not from the summary section or metadata.yaml;
    a count that disagrees with metadata.yaml is reported as a problem.
    """
    bag = open_bag(path)
    topics: dict[str, TopicSummary] = {}
    start: int | None = None
    end: int | None = None
    total = 0
    for message in bag:
        info = topics.get(message.topic)
        if info is None:
            info = topics[message.topic] = TopicSummary(message.type_name)
        info.message_count += 1
        stamp = message.log_time_ns
        if info.first_ns is None or stamp < info.first_ns:
            info.first_ns = stamp
        if info.last_ns is None or stamp > info.last_ns:
            info.last_ns = stamp
        start = stamp if start is None or stamp < start else start
        end = stamp if end is None or stamp > end else end
        total += 1
    for name, declared in bag.topics.items():
        topics.setdefault(name, TopicSummary(declared.type_name))
    problems = list(bag.problems)
    if bag.metadata is not None:
        listed = bag.metadata.get("message_count")
        if isinstance(listed, int) and listed != total:
            problems.append(f"metadata.yaml lists {listed} messages, the files hold {total}")
    return BagSummary(
        path=bag.path,
        files=list(bag.files),
        topics=topics,
        message_count=total,
        start_ns=start,
        end_ns=end,
        problems=problems,
    )
