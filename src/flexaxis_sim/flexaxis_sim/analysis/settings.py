"""The settings of the move measurement: the caller's overrides, else the bag's, else the monitor's defaults.

The monitor records its settings in the bag's custom data as ``monitor.<name>``
(:meth:`~flexaxis_sim.measure.monitor_core.MonitorSettings.recorded`); a bag that lacks one is
measured with the default of the monitor's parameter table, with a note that says so. The
feedback topic and the joints are recorded since the monitor core: an older bag that lacks
them was measured on the flexaxis streams, with the setpoint stream's joints, and no note is given.

``monitor.kfv``, which older monitors recorded (a loop gain the fit never used), is read as the
plant's velocity feedforward for the run's configuration (:func:`plant_kfv`), not as a setting.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from flexaxis_msgs_py.checks import require_choice, require_positive
from flexaxis_msgs_py.pacing import PACINGS
from flexaxis_sim.measure.monitor_core import MEASURES, MonitorSettings, parse_joints
from flexaxis_sim.nodes.monitor_params import monitor_defaults

__all__ = ["MONITOR_DEFAULTS", "TRACKER_SETTINGS", "check_overrides", "monitor_settings", "plant_kfv",
           "tracker_settings"]

TRACKER_SETTINGS = ("settle_s", "band_m", "kv", "measure", "pacing", "servo_rate_hz", "feedback_topic", "joints")
"""The settings of an analysis (``Analysis.settings``), in the order their notes are given."""

MONITOR_DEFAULTS: dict[str, Any] = monitor_defaults(TRACKER_SETTINGS)
"""The monitor's parameter defaults, used when a bag lacks a setting."""

SILENT_DEFAULTS = frozenset({"feedback_topic", "joints"})
"""Settings a bag from before the monitor core does not record; their default is what that monitor did."""
NOMINAL_KFV = 1.0
"""The plant's velocity feedforward stated when the bag says nothing of it (the nominal axis's, full feedforward)."""
_FLOAT_SETTINGS = frozenset(name for name, value in MONITOR_DEFAULTS.items() if isinstance(value, float))


def check_overrides(*, settle_s: float | None = None, band_m: float | None = None, kv: float | None = None,
                    measure: str | None = None) -> dict[str, Any]:
    """The caller's settings as a mapping, each None or valid (else ValueError naming it)."""
    def optional(check: Any, name: str, value: Any, *args: Any) -> Any:
        return None if value is None else check(name, value, *args)

    return {
        "settle_s": optional(require_positive, "settle_s", settle_s),
        "band_m": optional(require_positive, "band_m", band_m),
        "kv": optional(require_positive, "kv", kv),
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
            if name not in SILENT_DEFAULTS:
                notes.append(f"the bag does not record monitor.{name}; using the monitor default {default!r}")
            settings[name] = default
            continue
        if name in _FLOAT_SETTINGS:
            value = _number(text)
            if not (math.isfinite(value) and value > 0):
                notes.append(f"monitor.{name} = {text!r} is not a valid number; using the default {default!r}")
                value = default
            settings[name] = value
        else:
            settings[name] = text
    if settings["measure"] not in MEASURES:
        notes.append(f"monitor.measure = {settings['measure']!r} is unknown; measuring the load")
        settings["measure"] = "load"
    if settings["pacing"] not in PACINGS:
        notes.append(f"monitor.pacing = {settings['pacing']!r} is unknown; measuring as in realtime pacing")
        settings["pacing"] = "realtime"
    joints = settings["joints"]
    try:
        settings["joints"] = list(parse_joints(joints.split(",") if isinstance(joints, str) else joints) or [""])
    except ValueError:
        notes.append(f"monitor.joints = {settings['joints']!r} names no joints; taking the setpoint stream's")
        settings["joints"] = [""]
    return settings


def monitor_settings(settings: Mapping[str, Any]) -> MonitorSettings:
    """The core's settings from an analysis's (ValueError for a pacing the monitor does not know)."""
    return MonitorSettings(**{name: settings[name] for name in TRACKER_SETTINGS})


def plant_kfv(custom: Mapping[str, str]) -> float | None:
    """The plant's velocity feedforward as an older monitor recorded it (``monitor.kfv``), or None."""
    text = custom.get("monitor.kfv")
    value = math.nan if text is None else _number(text)
    return value if math.isfinite(value) and value >= 0 else None


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        return math.nan
