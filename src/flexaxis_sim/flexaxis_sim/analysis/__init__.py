"""``flexaxis analyze``: the monitor's move metrics recomputed from a recording, and reported.

- :func:`analyze_bag` (:mod:`.recompute`) gives an :class:`Analysis` with a
  :class:`MoveAnalysis` per joint move, each checked against the monitor's recorded
  report with :func:`compare_values` (:mod:`.compare`).
- :mod:`.settings`: the tracker settings from the bag, else the monitor's defaults.
- :func:`write_outputs` (:mod:`.report`): the table, ``summary.json``, ``report.md`` and
  the figures (:mod:`.figures`, the only module that imports matplotlib, when drawing).
"""

from __future__ import annotations

from flexaxis_sim.analysis.compare import MATCH_ABS_TOL, MATCH_REL_TOL, compare_values
from flexaxis_sim.analysis.recompute import analyze_bag
from flexaxis_sim.analysis.report import format_table, summary, write_outputs
from flexaxis_sim.analysis.results import Analysis, MoveAnalysis
from flexaxis_sim.analysis.samples import MoveSamples

__all__ = [
    "MATCH_ABS_TOL",
    "MATCH_REL_TOL",
    "Analysis",
    "MoveAnalysis",
    "MoveSamples",
    "analyze_bag",
    "compare_values",
    "format_table",
    "summary",
    "write_outputs",
]
