"""Conversions between builtin_interfaces/Time and integer nanoseconds."""

from __future__ import annotations

from builtin_interfaces.msg import Time

NS_PER_S = 1_000_000_000
MAX_NS = (2**31 - 1) * NS_PER_S + NS_PER_S - 1
"""builtin_interfaces/Time.sec is an int32."""


def to_ns(stamp: Time) -> int:
    """Integer nanoseconds of a stamp."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def from_ns(ns: int) -> Time:
    """Stamp of integer nanoseconds, 0 <= ns <= MAX_NS."""
    if not 0 <= ns <= MAX_NS:
        raise ValueError(f"stamp must be in [0, {MAX_NS}] ns (Time.sec is int32), got {ns}")
    sec, nanosec = divmod(int(ns), NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)
