"""Declarative ROS parameters: descriptors, ranges, and one validating on-set callback.

A node lists its parameters as :class:`Param` specs. :func:`ParameterSet.declare`
declares each with a ``ParameterDescriptor`` (description, range, read-only), and
installs one ``add_on_set_parameters_callback`` that checks a change parameter by
parameter, then checks the whole candidate configuration with the node's own
``check`` (which builds the core objects, so the core's ``ValueError`` text becomes
the reason). A rejected change returns that reason and leaves the old values.

A value of the wrong type (``-p max_jerk:=[100]``, integers for a list of floats; from an
override, a parameter file or ``ros2 param set``) is one line naming the parameter and the type it
takes (:func:`type_reason`): at start a ValueError (the node exits with status 2), at run time a
refusal logged and reported like any other, before rclpy refuses the type itself.

The tables (:class:`Param`, :func:`per_joint`) import without rclpy; rclpy is imported
where a descriptor is built or a node is bound.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from flexaxis_msgs_py.checks import MAX_REASON, brief

if TYPE_CHECKING:  # rclpy only where a node is at hand: the tables import without it
    from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
    from rclpy.node import Node
    from rclpy.parameter import Parameter

Config = dict[str, Any]


@dataclass(frozen=True)
class Param:
    """One parameter: name, default, description, and its allowed values.

    A default of None declares a list of numbers that is not set until given (e.g. a position table).
    ``dynamic``: the value may be one value or a list (dynamically typed: numbers, or with ``choices``
    names), e.g. a per-joint value given as one number for every joint.
    """

    name: str
    default: Any
    description: str
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple[str, ...] | None = None
    read_only: bool = False
    per_joint: bool = False
    dynamic: bool = False
    """Dynamically typed: one number or a list (``-p frequency_hz:=9.8`` and ``:=[9.8, 14.0]``), or unset
    (default None); the node's check reads it."""

    def descriptor(self) -> ParameterDescriptor:
        from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

        text = self.description
        if self.choices:
            text += f" One of: {', '.join(self.choices)}."
        if self.per_joint:
            text += " One value per joint, or one value for all joints."
        if self.low is not None or self.high is not None:
            text += f" Allowed: {self._range_text()}."
        desc = ParameterDescriptor(name=self.name, description=text, read_only=self.read_only,
                                   dynamic_typing=self.dynamic)
        scalar = self.default if not isinstance(self.default, (list, tuple)) else None
        closed = not (self.low_open or self.high_open) and not self.dynamic
        if self.low is not None and self.high is not None and closed:
            if isinstance(scalar, bool):
                pass
            elif isinstance(scalar, int):
                desc.integer_range = [IntegerRange(from_value=int(self.low), to_value=int(self.high), step=0)]
            elif isinstance(scalar, float):
                desc.floating_point_range = [FloatingPointRange(from_value=float(self.low), to_value=float(self.high), step=0.0)]
        return desc

    def check(self, value: Any) -> str | None:
        """Reason the value is refused, or None."""
        if value is None:  # declared without a value and not given
            return None if self.default is None or self.dynamic else f"{self.name} must be set"
        if isinstance(value, bytes):
            return f"{self.name} must be a number or a list of numbers, got {value!r}"
        values = [value] if isinstance(value, (str, bytes, int, float, bool)) else list(value)  # arrays come as array.array
        if self.per_joint and not values:
            return f"{self.name} must hold at least one value"
        if self.dynamic and self.choices is None and any(isinstance(v, (str, bytes, bool)) for v in values):
            return f"{self.name} must be a number or a list of numbers, got {brief(repr(value), 80)}"
        if self.dynamic and self.choices is not None and any(not isinstance(v, str) for v in values):
            return f"{self.name} must be one of {list(self.choices)} or a list of them, got {brief(repr(value), 80)}"
        for v in values:
            if isinstance(v, str):
                if self.choices is not None and v not in self.choices:
                    return f"{self.name} must be one of {list(self.choices)}, got {v!r}"
                continue
            if isinstance(v, bool):
                continue
            if isinstance(v, (int, float)):
                if not math.isfinite(v):
                    return f"{self.name} must be finite, got {v}"
                if self.low is not None and (v < self.low or (self.low_open and v == self.low)):
                    return f"{self.name} must be in {self._range_text()}, got {v}"
                if self.high is not None and (v > self.high or (self.high_open and v == self.high)):
                    return f"{self.name} must be in {self._range_text()}, got {v}"
        return None

    def _range_text(self) -> str:
        left = "(" if self.low_open or self.low is None else "["
        low = "-inf" if self.low is None else f"{self.low:g}"
        high = "inf" if self.high is None else f"{self.high:g}"
        right = ")" if self.high_open or self.high is None else "]"
        return f"{left}{low}, {high}{right}"


def parameters_help(specs: Sequence[Param], width: int = 88) -> str:
    """The parameter list a node's ``--help`` prints, from the descriptors the node declares.

    One entry per parameter: ``name (type, default D[, read-only])``, then the descriptor's description,
    which carries the choices and the allowed range.
    """
    import textwrap

    lines = ["parameters (set with --ros-args -p NAME:=VALUE or --params-file FILE.yaml):"]
    for spec in specs:
        desc = spec.descriptor()
        default = spec.default
        shown = f"{default!r}" if isinstance(default, str) else str(list(default) if isinstance(default, tuple) else default)
        kind = type(default).__name__ if not isinstance(default, (list, tuple)) else "list"
        if spec.dynamic and default is None:
            kind, shown = "number or list", "unset"
        flags = f"{kind}, default {shown}"
        if desc.read_only:
            flags += ", read-only"
        lines.append(f"  {desc.name} ({flags})")
        lines += textwrap.wrap(desc.description, width=width, initial_indent=" " * 6, subsequent_indent=" " * 6)
    return "\n".join(lines)


def per_joint(values: Sequence[float], joints: Sequence[str], name: str) -> list[float]:
    """Broadcast a per-joint parameter (one value, or one per joint) to the joint list."""
    values = list(values)
    if len(values) == 1:
        return values * len(joints)
    if len(values) != len(joints):
        raise ValueError(f"{name} must hold 1 or {len(joints)} values (one per joint in {list(joints)}), got {len(values)}")
    return values


class ParameterSet:
    """The declared parameters of one node and their validation."""

    def __init__(self, specs: Sequence[Param], check: Callable[[Config], None] | None = None):
        self.specs = {spec.name: spec for spec in specs}
        self._check = check
        self.rejections: list[str] = []
        self.on_rejected: Callable[[str], None] | None = None
        self.on_accepted: Callable[[Config], None] | None = None

    def declare(self, node: Node, more: Callable[[Config], Sequence[Param]] | None = None) -> Config:
        """Declare every parameter on ``node``; returns the starting configuration.

        ``more(config)`` gives parameters whose names depend on the others (e.g. one per joint),
        declared after them. Overrides from the command line or a YAML file that fail
        validation stop the node at start with the reason (a ValueError).
        """
        for spec in self.specs.values():
            _declare(node, spec)
        if more is not None:
            for spec in more({name: _value(node, name) for name in self.specs}):
                self.specs[spec.name] = spec
                _declare(node, spec)
        config = {name: _value(node, name) for name in self.specs}
        reason = self.reason(config, config)
        if reason:
            raise ValueError(reason)
        node.add_pre_set_parameters_callback(lambda params: self._on_pre_set(node, params))
        node.add_on_set_parameters_callback(lambda params: self._on_set(node, params))
        return config

    def reason(self, changes: Mapping[str, Any], candidate: Config) -> str | None:
        """Why ``changes`` (leading to ``candidate``) are refused, at most MAX_REASON characters, or None."""
        reason = self._reason(changes, candidate)
        return None if reason is None else brief(reason, MAX_REASON)

    def _reason(self, changes: Mapping[str, Any], candidate: Config) -> str | None:
        for name, value in changes.items():
            spec = self.specs.get(name)
            if spec is None:
                return f"unknown parameter {name[:100]!r}"
            reason = spec.check(value)
            if reason:
                return reason
        if self._check is not None:
            try:
                self._check(candidate)
            except ValueError as exc:
                return str(exc)
            except Exception as exc:  # a combination the core cannot build is refused, never a crash
                return f"this combination of parameters cannot be used ({type(exc).__name__}: {exc})"
        return None

    def _refused(self, node: Node, reason: str) -> None:
        self.rejections.append(reason)
        node.get_logger().warning(f"parameter change rejected: {reason}")
        if self.on_rejected is not None:
            self.on_rejected(reason)

    def _on_pre_set(self, node: Node, params: list[Parameter]) -> list[Parameter]:
        """A change of the wrong type, named with the type it takes (rclpy then refuses it: its check follows)."""
        for param in params:
            reason = _wrong_type(node, param)
            if reason is not None:
                self._refused(node, reason)
                break
        return params

    def _on_set(self, node: Node, params: list[Parameter]) -> SetParametersResult:
        from rcl_interfaces.msg import SetParametersResult

        current = {name: _value(node, name) for name in self.specs}
        changes = {p.name: p.value for p in params}
        candidate = {**current, **changes}
        reason = self.reason(changes, candidate)
        if reason:
            self._refused(node, reason)
            return SetParametersResult(successful=False, reason=reason)
        if self.on_accepted is not None:
            self.on_accepted(candidate)
        return SetParametersResult(successful=True)


TYPE_WORDS = {
    "BOOL": "true or false",
    "INTEGER": "an integer, e.g. 3",
    "DOUBLE": "a floating-point number, e.g. 3.0 not 3",
    "STRING": "a string",
    "BYTE_ARRAY": "a list of bytes",
    "BOOL_ARRAY": "a list of true/false",
    "INTEGER_ARRAY": "a list of integers, e.g. [3]",
    "DOUBLE_ARRAY": "a list of floating-point numbers, e.g. [3.0] not [3]",
    "STRING_ARRAY": "a list of strings",
}
"""What a value of each ROS parameter type (``rclpy.parameter.Parameter.Type`` names) is, in words."""


def type_reason(name: str, expected: str, given: str, value: Any) -> str:
    """One line: the parameter, the type it takes, the type and value it got (types by their ROS names)."""
    shown = list(value) if not isinstance(value, (str, bytes)) and hasattr(value, "__len__") else value
    return f"{name} takes {TYPE_WORDS.get(expected, expected.lower())} ({expected.lower()}); got {given.lower()} {brief(repr(shown), 80)}"


def _wrong_type(node: Node, param: Parameter) -> str | None:
    """Why ``param`` has a type its declared parameter does not take, or None (undeclared, dynamic, or right)."""
    from rclpy.parameter import Parameter

    if not node.has_parameter(param.name) or param.type_ == Parameter.Type.NOT_SET:
        return None
    descriptor = node.describe_parameter(param.name)
    if descriptor.dynamic_typing or param.type_.value == descriptor.type:
        return None
    return type_reason(param.name, Parameter.Type(descriptor.type).name, param.type_.name, param.value)


def _declare(node: Node, spec: Param) -> None:
    from rclpy.exceptions import InvalidParameterTypeException
    from rclpy.parameter import Parameter

    default = Parameter.Type.DOUBLE_ARRAY if spec.default is None and not spec.dynamic else spec.default
    try:  # (a list declared without a value: DOUBLE_ARRAY, unset)
        node.declare_parameter(spec.name, default, spec.descriptor())
    except InvalidParameterTypeException as exc:  # an override (command line or file) of the wrong type
        given = getattr(node, "_parameter_overrides", {}).get(spec.name)  # rclpy (Jazzy) has no public getter
        expected = (default if isinstance(default, Parameter.Type) else Parameter.Type.from_parameter_value(default)).name
        if given is None:
            raise ValueError(f"{spec.name} takes {TYPE_WORDS.get(expected, expected.lower())}: {exc}") from None
        raise ValueError(type_reason(spec.name, expected, given.type_.name, given.value)) from None


def _value(node: Node, name: str) -> Any:
    """The parameter's value; None for a list declared without a value and not given."""
    return node.get_parameter_or(name).value
