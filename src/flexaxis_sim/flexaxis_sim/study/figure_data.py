"""What a figure shows, as plain data: the renderer draws it, study.json stores it.

A ``Series`` is either ``theory`` (drawn as a line), ``simulation`` (markers) or ``trace``
(a simulated time signal, drawn as a thin line). Panels may be categorical (one x slot per
label, e.g. one per law).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

__all__ = ["Series", "Panel", "FigureData", "finite_or_none"]

SERIES_KINDS = ("theory", "simulation", "trace")


def finite_or_none(values: Any) -> list[float | None]:
    """A JSON-safe list: non-finite numbers become None."""
    return [float(v) if np.isfinite(v) else None for v in np.asarray(values, dtype=float).ravel()]


@dataclass
class Series:
    """y against x; ``kind`` in SERIES_KINDS; ``style`` picks a line style or marker ('dashed', 'hollow')."""

    label: str
    kind: str
    x: list[float | None]
    y: list[float | None]
    style: str = ""
    color_key: str = ""

    def __post_init__(self) -> None:
        if self.kind not in SERIES_KINDS:
            raise ValueError(f"kind must be one of {SERIES_KINDS}, got {self.kind!r}")
        self.x = finite_or_none(self.x)
        self.y = finite_or_none(self.y)
        if len(self.x) != len(self.y):
            raise ValueError(f"series {self.label!r}: x and y must have one length, got {len(self.x)} and {len(self.y)}")


@dataclass
class Panel:
    """One axes: labels with units and normalisation, series, and decorations."""

    title: str
    xlabel: str
    ylabel: str
    series: list[Series] = field(default_factory=list)
    yscale: str = "linear"
    categories: list[str] | None = None
    vlines: list[tuple[float, str]] = field(default_factory=list)
    hlines: list[tuple[float, str]] = field(default_factory=list)
    shaded_x: list[tuple[float, float, str]] = field(default_factory=list)
    secondary_x: tuple[str, float] | None = None  # (label, scale): x' = scale·x
    ylim: tuple[float, float] | None = None
    xlim: tuple[float, float] | None = None
    legend_loc: str = "best"  # a matplotlib location, or "outside" (right of the axes)
    xscale: str = "linear"
    label_points: bool = False  # simulation markers named beside them, not in the legend


@dataclass
class FigureData:
    """A figure file ``name``.png with its caption (the normalisation is stated there too)."""

    name: str
    title: str
    caption: str
    panels: list[Panel]

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)
