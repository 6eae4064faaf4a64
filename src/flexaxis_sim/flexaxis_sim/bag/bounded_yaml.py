"""YAML from files and other processes, loaded with bounds before anything is built from it.

``yaml.safe_load`` runs no code, but it still expands aliases by reference: a few hundred
bytes of nested ``&a [*b, *b, ...]`` build a structure whose text form (``str(value)``) or walk
takes gigabytes. rosbag2's metadata.yaml and its QoS profiles never use aliases, so a small
alias budget costs nothing real and makes such a document an error. The text length is bounded
too, before it is parsed.
"""

from __future__ import annotations

from typing import Any

import yaml

__all__ = ["MAX_YAML_ALIASES", "MAX_YAML_BYTES", "YamlLimitError", "load_bounded_yaml"]

MAX_YAML_BYTES = 16 * 1024 * 1024
MAX_YAML_ALIASES = 64


class YamlLimitError(yaml.YAMLError):
    """The YAML text is over a bound (length or aliases); the message says which."""


class _BoundedLoader(yaml.SafeLoader):
    """The pure-Python safe loader (the C one composes without calling back), counting aliases."""

    max_aliases = MAX_YAML_ALIASES

    def __init__(self, stream: str | bytes, max_aliases: int) -> None:
        super().__init__(stream)
        self.max_aliases = max_aliases
        self.aliases_seen = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            self.aliases_seen += 1
            if self.aliases_seen > self.max_aliases:
                raise YamlLimitError(f"more than {self.max_aliases} YAML aliases (alias expansion is bounded)")
        return super().compose_node(parent, index)


def load_bounded_yaml(
    text: str | bytes, *, max_bytes: int = MAX_YAML_BYTES, max_aliases: int = MAX_YAML_ALIASES
) -> Any:
    """``yaml.safe_load`` of ``text`` with at most ``max_bytes`` of text and ``max_aliases`` aliases.

    Raises YamlLimitError (a yaml.YAMLError) over a bound, yaml.YAMLError if it does not parse.
    """
    if len(text) > max_bytes:
        raise YamlLimitError(f"YAML text of {len(text)} bytes is over the limit of {max_bytes} bytes")
    loader = _BoundedLoader(text, max_aliases)
    try:
        return loader.get_single_data()
    finally:
        loader.dispose()
