"""The settings of the move measurement: the caller's overrides, else the bag's, else the monitor's defaults.

The monitor records its settings in the bag's custom data as ``monitor.<name>``
(:data:`~flexaxis_sim.nodes.monitor_params.RECORDED_SETTINGS`); a bag that lacks one is
measured with the default of the monitor's parameter table, with a note that says so.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from flexaxis_msgs_py.checks import require_choice, require_nonnegative, require_positive
from flexaxis_sim.nodes.monitor_params import monitor_defaults

__all__ = ["MONITOR_DEFAULTS", "TRACKER_SETTINGS", "check_overrides", "tracker_settings"]

TRACKER_SETTINGS = ("settle_s", "band_m", "kv", "kfv", "measure", "pacing", "servo_rate_hz")
"""The settings of an analysis (``Analysis.settings``), in the order their notes are given."""

MONITOR_DEFAULTS: dict[str, Any] = monitor_defaults(TRACKER_SETTINGS)
"""The monitor's parameter defaults, used when a bag lacks a setting."""

MEASURES = ("load", "encoder")
_FLOAT_SETTINGS = frozenset(name for name, value in MONITOR_DEFAULTS.items() if isinstance(value, float))


def check_overrides(*, settle_s: float | None = None, band_m: float | None = None, kv: float | None = None,
                    kfv: float | None = None, measure: str | None = None) -> dict[str, Any]:
    """The caller's settings as a mapping, each None or valid (else ValueError naming it)."""
    def optional(check: Any, name: str, value: Any, *args: Any) -> Any:
        return None if value is None else check(name, value, *args)

    return {
        "settle_s": optional(require_positive, "settle_s", settle_s),
        "band_m": optional(require_positive, "band_m", band_m),
        "kv": optional(require_positive, "kv", kv),
        "kfv": optional(require_nonnegative, "kfv", kfv),
        "measure": optional(require_choice, "measure", measure, MEASURES),
    }


def tracker_settings(custom: Mapping[str, str], overrides: Mapping[str, Any], notes: list[str]) -> dict[str, Any]:
    """Every tracker setting: ``overrides`` (checked ones), else monitor.* ``custom`` data, else the default.

    A recorded value that is not valid falls back to the default; each fallback adds a note.
    """
    settings: dict[str, Any] = {}
    for name, default in MONITOR_DEFAULTS.items():
        if overrides.get(name) is not None:
            settings[name] = overrides[name]
            continue
        text = custom.get(f"monitor.{name}")
        if text is None:
            notes.append(f"the bag does not record monitor.{name}; using the monitor default {default!r}")
            settings[name] = default
            continue
        if name in _FLOAT_SETTINGS:
            try:
                value = float(text)
            except ValueError:
                value = math.nan
            if not (math.isfinite(value) and (value > 0 or (name == "kfv" and value >= 0))):
                notes.append(f"monitor.{name} = {text!r} is not a valid number; using the default {default!r}")
                value = default
            settings[name] = value
        else:
            settings[name] = text
    if settings["measure"] not in MEASURES:
        notes.append(f"monitor.measure = {settings['measure']!r} is unknown; measuring the load")
        settings["measure"] = "load"
    return settings
