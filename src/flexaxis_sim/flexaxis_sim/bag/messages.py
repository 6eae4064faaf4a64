"""Recorded CDR bytes as ROS messages: the one place the bag layer imports rclpy (lazily).

:func:`message_class` finds the generated class of a type name (the monitor subscribes
and the player publishes with it), :func:`deserialize` decodes recorded bytes, and
:func:`deserialize_reports` decodes a recorded ``DiagnosticArray`` into contract reports.
"""

from __future__ import annotations

import importlib
import re
from typing import TYPE_CHECKING, Any

from flexaxis_sim.bag.reader import BagError

if TYPE_CHECKING:  # the contract's message classes and numpy only where reports are decoded
    from flexaxis_msgs_py.convert import Report

__all__ = ["DIAGNOSTIC_ARRAY", "deserialize", "deserialize_reports", "message_class"]

DIAGNOSTIC_ARRAY = "diagnostic_msgs/msg/DiagnosticArray"
"""The type of every flexaxis status topic, assumed where a recording does not name one."""

_TYPE_NAME = re.compile(r"([A-Za-z][A-Za-z0-9_]*)/msg/([A-Za-z][A-Za-z0-9_]*)")


def message_class(type_name: str) -> type:
    """The generated Python class of ``pkg/msg/Type`` (imports ``pkg.msg``); BagError if not installed."""
    match = _TYPE_NAME.fullmatch(type_name or "")
    if match is None:
        raise BagError(f"type_name must look like 'package/msg/Type', got {type_name!r}")
    try:
        module = importlib.import_module(f"{match.group(1)}.msg")
        return getattr(module, match.group(2))
    except (ImportError, AttributeError):
        raise BagError(
            f"message type {type_name!r} is not installed (no {match.group(1)}.msg.{match.group(2)})"
        ) from None


def deserialize(data: bytes, type_name: str) -> Any:
    """CDR bytes -> rclpy message of ``type_name``, via ``rclpy.serialization`` (lazy import)."""
    cls = message_class(type_name)
    from rclpy.serialization import deserialize_message

    try:
        return deserialize_message(data, cls)
    except Exception as err:  # rclpy raises a bare RuntimeError-like error on bad CDR
        raise BagError(f"cannot deserialize {len(data)} bytes as {type_name}: {err}") from None


def deserialize_reports(data: bytes, type_name: str = "") -> list[Report]:
    """The statuses of a recorded status message (type ``type_name``, else DiagnosticArray).

    Raises BagError for bytes that do not decode, ContractError for statuses that break
    the contract.
    """
    from flexaxis_msgs_py.convert import reports_from_msg

    return reports_from_msg(deserialize(data, type_name or DIAGNOSTIC_ARRAY))
