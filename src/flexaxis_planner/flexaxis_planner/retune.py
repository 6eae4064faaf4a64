"""Retuning a joint's mode from the monitor's identification: the decision, pure (no ROS).

A move report (``flexaxis/move``, read with :func:`flexaxis_msgs_py.moves.parse_report_values`)
carries the mode identified in the free response after T_f, with its uncertainty (the spread
of the estimates over sub-windows). :func:`decide_retune` turns one report into a
:class:`RetuneDecision`: with ``retune: apply`` the joint's mode moves toward the identified one,

    f_i,new = f_i * clip((f_id / f(x_end)) ** gain, 1 - max_step, 1 + max_step)
    zeta_i,new = zeta_i + clip(gain * (zeta_id - zeta(x_end)), -max_damping_step, max_damping_step)

for the first mode (f_i = f), or with a position table the entry i nearest the move's end x_end
(where the residual rings; f(x_end) is the table's value there now). The step aims at the
identified mode from the joint's mode now, so a report that arrives after another change does
not add its evidence twice; the tuning the move was planned with tells whether the identified
pole is the mode the move was tuned to. ``advise`` says the change without making it. Never applied: a report of a move
that was preempted or lost samples, a non-finite identification, an uncertainty above
``retune_max_frequency_uncertainty`` (relative) or unknown, a heavily damped pole (damping at or
above ``retune_max_damping``), a frequency outside [``retune_min_frequency_hz``,
``retune_max_frequency_hz``] or farther than ``retune_max_deviation`` from the planned one (another
mode, or a lag pole), a residual below ``retune_min_residual_m`` (nothing left to learn from).
A learned frequency stays within ``retune_max_from_nominal`` of the nominal mode (default +-40 %).
Which reports reach the decision at all (only the paired monitor's, only of moves this planner
planned, once each) is :mod:`flexaxis_planner.ros.retune_reports`'s to say.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

from flexaxis_msgs_py.checks import require_choice
from flexaxis_msgs_py.mode_description import JointModes
from flexaxis_msgs_py.runtime.parameters import Param
from flexaxis_msgs_py.trust import check_node_name

__all__ = ["RETUNE_MODES", "RETUNE_PARAMS", "RetuneSettings", "RetuneDecision", "decide_retune", "retune_modes"]

RETUNE_MODES = ("off", "advise", "apply")

RETUNE_PARAMS = (
    Param("retune", "off", "Retune each joint's mode from the monitor's move reports: off, advise (say what would change on flexaxis/planner_status), apply; one value for every joint or one per joint.", choices=RETUNE_MODES, dynamic=True),
    Param("retune_gain", 1.0, "Fraction of the identified frequency ratio (in log) and damping change taken per update (1 = all of it, within the steps).", low=0.0, high=1.0, low_open=True),
    Param("retune_max_step", 0.2, "Largest relative change of a mode's frequency per update (0.2 = 20 %).", low=0.0, high=0.5, low_open=True),
    Param("retune_max_damping_step", 0.01, "Largest change of a mode's damping ratio per update.", low=0.0, high=0.5),
    Param("retune_max_frequency_uncertainty", 0.02, "Largest relative standard deviation of the identified frequency that may be applied (0.02 = 2 %).", low=0.0, high=1.0, low_open=True),
    Param("retune_max_damping", 0.2, "An identified damping ratio at or above this is a heavily damped pole (a lag, noise), never applied.", low=0.0, high=1.0, low_open=True),
    Param("retune_max_deviation", 0.5, "Largest relative distance of the identified frequency from the planned one (farther: another mode or a lag pole).", low=0.0, high=10.0, low_open=True),
    Param("retune_min_frequency_hz", 0.5, "Lowest identified frequency that may be applied, Hz.", low=0.0, high=1e4, low_open=True),
    Param("retune_max_frequency_hz", 500.0, "Highest identified frequency that may be applied, Hz.", low=0.0, high=1e4, low_open=True),
    Param("retune_min_residual_m", 0.0, "A move whose residual vibration is below this (m) is left alone: tuned well enough, nothing to learn from.", low=0.0, high=1.0),
    Param("retune_max_from_nominal", 0.4, "Largest relative distance of a learned mode frequency from the nominal one (the modes set at start or by a parameter change that is not a retune; ~/reset_modes returns to them): 0.4 = +-40 %.", low=0.0, high=0.9, low_open=True),
    Param("retune_report_timeout_s", 5.0, "With retune apply, a goal from rest waits for the report of the move that just ended (and the design it brings) at most this long after that move's end, s; then it is planned with the modes the planner has and its status says so (event retune_report_late). 0: goals never wait. Longer than the monitor's settle_s and its measurement.", low=0.0, high=60.0),
    Param("retune_monitor_node", "monitor", "The monitor whose move reports may retune (a node name, relative to the planner's namespace or absolute): reports while any other node publishes on flexaxis/move_report are refused."),
)
"""The planner's retune parameters (SI units, ranges), for its parameter table."""

_DEFAULTS = {p.name: p.default for p in RETUNE_PARAMS}
_NUMERIC = RETUNE_PARAMS[1:-1]


@dataclass(frozen=True)
class RetuneSettings:
    """The retune parameters, checked (see :data:`RETUNE_PARAMS`)."""

    mode: str = _DEFAULTS["retune"]
    gain: float = _DEFAULTS["retune_gain"]
    max_step: float = _DEFAULTS["retune_max_step"]
    max_damping_step: float = _DEFAULTS["retune_max_damping_step"]
    max_frequency_uncertainty: float = _DEFAULTS["retune_max_frequency_uncertainty"]
    max_damping: float = _DEFAULTS["retune_max_damping"]
    max_deviation: float = _DEFAULTS["retune_max_deviation"]
    min_frequency_hz: float = _DEFAULTS["retune_min_frequency_hz"]
    max_frequency_hz: float = _DEFAULTS["retune_max_frequency_hz"]
    min_residual_m: float = _DEFAULTS["retune_min_residual_m"]
    max_from_nominal: float = _DEFAULTS["retune_max_from_nominal"]
    report_timeout_s: float = _DEFAULTS["retune_report_timeout_s"]
    monitor_node: str = _DEFAULTS["retune_monitor_node"]

    def __post_init__(self) -> None:
        require_choice("retune", self.mode, RETUNE_MODES)
        check_node_name("retune_monitor_node", self.monitor_node)
        for spec in _NUMERIC:
            reason = spec.check(getattr(self, spec.name.removeprefix("retune_")))
            if reason:
                raise ValueError(reason)
        if not self.min_frequency_hz < self.max_frequency_hz:
            raise ValueError(f"retune_min_frequency_hz ({self.min_frequency_hz:g}) must be below "
                             f"retune_max_frequency_hz ({self.max_frequency_hz:g})")

    @classmethod
    def from_config(cls, config: Mapping[str, Any], joint: int = 0, joints_count: int = 1) -> "RetuneSettings":
        """The settings of joint number ``joint`` of ``joints_count`` in a node's configuration (its ``retune*``
        parameters; absent ones default; ``retune`` one value for every joint or one per joint)."""
        values = {**_DEFAULTS, **{k: v for k, v in config.items() if k in _DEFAULTS}}
        modes = retune_modes(values["retune"], joints_count)
        return cls(modes[int(joint)], *(float(values[p.name]) for p in _NUMERIC), values["retune_monitor_node"])


def retune_modes(value: Any, joints_count: int) -> list[str]:
    """``retune`` for each of ``joints_count`` joints: one name for all, or one per joint (ValueError otherwise)."""
    names = [value] if isinstance(value, str) else list(value)
    if len(names) == 1:
        names = names * joints_count
    for name in names:
        require_choice("retune", name, RETUNE_MODES)
    if len(names) != joints_count:
        raise ValueError(f"retune must hold 1 or {joints_count} values (one per joint), got {len(names)}")
    return names


@dataclass(frozen=True)
class RetuneDecision:
    """What one move report does to one joint's modes.

    ``action``: ``applied``, ``advised`` (``retune: advise``: the change is not made), ``refused``
    (``reason`` says why) or ``off``. ``modes``: the joint's modes after the decision (the old ones
    unless applied); ``proposed``: the (frequency_hz, damping_ratio) the entry would take;
    ``step``: the relative frequency change f_new / f - 1 (bounded by ``retune_max_step``);
    ``table_index``: the table entry changed (None: the first mode).
    """

    joint: str
    action: str
    reason: str
    modes: JointModes
    previous: tuple[float, float]
    proposed: tuple[float, float]
    step: float
    table_index: int | None = None

    @property
    def changes(self) -> bool:
        return self.action == "applied"

    def status_text(self) -> str:
        """One line for ``flexaxis/planner_status``."""
        where = "mode 1" if self.table_index is None else f"table entry {self.table_index} (x = {self._position():.4g} m)"
        if self.action == "refused" or self.action == "off":
            return f"retune {self.joint} {where}: {self.action}, {self.reason}"
        verb = "retuned" if self.action == "applied" else "would retune (advise)"
        (f0, z0), (f1, z1) = self.previous, self.proposed
        return (f"{verb} {self.joint} {where}: {f0:.4f} -> {f1:.4f} Hz ({self.step:+.2%}), "
                f"damping {z0:.4f} -> {z1:.4f}; {self.reason}")

    def _position(self) -> float:
        assert self.modes.table is not None and self.table_index is not None
        return self.modes.table.position_m[self.table_index]


def _finite(*values: Any) -> bool:
    try:
        return all(math.isfinite(float(v)) for v in values)
    except (TypeError, ValueError):
        return False


def _refusal(report: Mapping[str, Any], planned: tuple[float, float], settings: RetuneSettings) -> str | None:
    """Why the report's identification must not be used, or None."""
    if report.get("preempted") is not False:
        return "the move was preempted (or the report does not say): its free response was cut"
    lost = (report.get("lost_setpoints"), report.get("lost_encoder"))
    if not all(isinstance(n, int) and not isinstance(n, bool) for n in lost) or any(n != 0 for n in lost):
        return f"the move lost samples on the way to the monitor (setpoints {lost[0]}, measurements {lost[1]})"
    f, z = report.get("identified_frequency_hz"), report.get("identified_damping_ratio")
    f_std, z_std = report.get("identified_frequency_std_hz"), report.get("identified_damping_std")
    if not _finite(f, z):
        return "no mode identified (a cancelled residual, or a non-finite identification)"
    f, z = float(f), float(z)
    if not _finite(f_std, z_std):
        return "the identification's uncertainty is unknown (too few sub-windows agreed)"
    if not settings.min_frequency_hz <= f <= settings.max_frequency_hz:
        return (f"identified {f:.4g} Hz is outside [{settings.min_frequency_hz:g}, {settings.max_frequency_hz:g}] Hz "
                "(retune_min_frequency_hz, retune_max_frequency_hz)")
    if not 0.0 <= z < settings.max_damping:
        return f"identified damping {z:.4g} is not a lightly damped mode (retune_max_damping {settings.max_damping:g})"
    if float(f_std) > settings.max_frequency_uncertainty * f:
        return (f"identified frequency uncertain: std {float(f_std):.3g} Hz is over {settings.max_frequency_uncertainty:.2%} "
                "of it (retune_max_frequency_uncertainty)")
    if abs(f / planned[0] - 1.0) > settings.max_deviation:
        return (f"identified {f:.4g} Hz is {f / planned[0] - 1.0:+.0%} from the planned {planned[0]:.4g} Hz: another mode "
                f"or a lag pole (retune_max_deviation {settings.max_deviation:g})")
    residual = report.get("residual_vibration_m")
    if settings.min_residual_m > 0 and _finite(residual) and float(residual) < settings.min_residual_m:
        return f"residual {float(residual):.3g} m is below retune_min_residual_m {settings.min_residual_m:g} m"
    return None


def decide_retune(
    settings: RetuneSettings,
    modes: JointModes,
    end_position_m: float,
    planned: tuple[float, float],
    report: Mapping[str, Any],
    nominal: JointModes | None = None,
) -> RetuneDecision:
    """The decision for one joint from one parsed move report (see the module docstring).

    ``modes``: the joint's modes now; ``end_position_m``: where the move ended (its target);
    ``planned``: the (frequency_hz, damping_ratio) the move was planned with (the planner's own record,
    never the report's); ``nominal``: the joint's nominal modes: the new frequency stays within
    ``retune_max_from_nominal`` of the nominal one of the entry it changes (a step held at that edge
    says so; one that cannot move past it is refused).
    """
    index = None if modes.table is None else modes.table.nearest_index(end_position_m)
    previous = modes.first if modes.table is None else (
        modes.table.frequency_hz[index], modes.table.damping_ratio[index])
    now = modes.at(end_position_m)[0]

    def decision(action: str, reason: str, proposed: tuple[float, float] = previous, step: float = 0.0,
                 new: JointModes = modes) -> RetuneDecision:
        return RetuneDecision(modes.joint, action, reason, new, previous, proposed, step, index)

    if settings.mode == "off":
        return decision("off", "retune is off")
    if not _finite(*planned) or planned[0] <= 0:
        return decision("refused", f"the move's planned mode {planned} is not a mode (an unfiltered law?)")
    reason = _refusal(report, planned, settings)
    if reason is not None:
        return decision("refused", reason)
    f_id, z_id = float(report["identified_frequency_hz"]), float(report["identified_damping_ratio"])
    ratio = (f_id / now[0]) ** settings.gain
    bounded = min(max(ratio, 1.0 - settings.max_step), 1.0 + settings.max_step)
    dz = settings.gain * (z_id - now[1])
    dz = min(max(dz, -settings.max_damping_step), settings.max_damping_step)
    proposed = (previous[0] * bounded, min(max(previous[1] + dz, 0.0), settings.max_damping))
    why = (f"identified {f_id:.4f} Hz +- {float(report['identified_frequency_std_hz']):.2g}, damping {z_id:.4f}"
           f" +- {float(report['identified_damping_std']):.2g} on a move planned at {planned[0]:.4f} Hz"
           + (" (step bounded by retune_max_step)" if bounded != ratio else ""))
    if nominal is not None:
        f_nominal = _nominal_frequency(nominal, modes, index, end_position_m)
        low, high = f_nominal * (1.0 - settings.max_from_nominal), f_nominal * (1.0 + settings.max_from_nominal)
        held = min(max(proposed[0], low), high)
        if held != proposed[0]:
            edge = (f"held within {settings.max_from_nominal:.0%} of the nominal {f_nominal:.4g} Hz "
                    "(retune_max_from_nominal; ~/reset_modes returns to it)")
            if (held - previous[0]) * (proposed[0] - previous[0]) <= 0.0:  # no step the way the report points
                return decision("refused", f"{why}: the mode is {edge}", (held, proposed[1]), held / previous[0] - 1.0)
            proposed, bounded, why = (held, proposed[1]), held / previous[0], f"{why}; {edge}"
    if modes.table is None:
        new = replace(modes, modes=(proposed,) + modes.modes[1:])
    else:
        new = replace(modes, table=modes.table.with_entry(index, *proposed))
    if settings.mode == "advise":
        return decision("advised", why, proposed, bounded - 1.0)
    return decision("applied", why, proposed, bounded - 1.0, new)


def _nominal_frequency(nominal: JointModes, modes: JointModes, index: int | None, end_position_m: float) -> float:
    """The nominal frequency of the entry a decision changes (table entry ``index``, or the first mode)."""
    if index is not None and nominal.table is not None and len(nominal.table.frequency_hz) == len(modes.table.frequency_hz):
        return float(nominal.table.frequency_hz[index])
    if index is None and nominal.table is None:
        return float(nominal.first[0])
    return float(nominal.at(end_position_m)[0][0])
