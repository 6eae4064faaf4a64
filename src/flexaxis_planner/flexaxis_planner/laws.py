"""Motion laws: every law is a base profile convolved with a filter, sampled at servo rate.

``plan(law, start, target, limits, mode, dt, **options) -> Trajectory`` is
``build_motion(...).sample(dt)``: a ``Motion`` is the continuous law (its derivatives at
any time, ``at_time``, ``sample``), and ``Motion.base_motion()`` the same move with the
filter removed.

Laws (``LAW_NAMES``; each is a row of ``law_table.LAWS``: its base kind, which plans and replans the
bases (``bases/plans.py``), its filter factory, options and fallback; ``build_motion`` composes the row):

- ``bangbang``: the time-optimal bang-bang in acceleration (trapezoidal velocity), unfiltered;
- shaper laws ``zv``, ``zvd``, ``zvdd``, ``mzv``, ``ei``, ``2hump_ei``, ``3hump_ei``, ``si``,
  ``um_zv``: the bang-bang base convolved with that shaper; when ``limits.max_jerk`` is
  given the base is Ruckig's time-optimal jerk-limited profile instead, so that a
  positive shaper keeps v, a and j within the limits;
- ``jerk``: the bang-bang base with T1, T2 ≥ T_j convolved with the box of width
  T_j = k/f (option ``jerk_multiple`` k, default 1, or ``jerk_time_s``): the 7-segment
  jerk-limited law with jerk J = a/T_j (eq. (6) corrected: J = A_m/T_j = A_m·ω/2π);
  with ``max_jerk`` the acceleration is lowered to a ≤ j_max·T_j; the box's zeros sit on
  the imaginary axis, so a damped mode keeps a small residual (V ≈ ζ for k = 1);
- ``damped_jerk``: the same with the damped box (T_j = k/f_d, zeros on the damped poles);
- smooth laws ``sine``, ``square_sine``, ``minjerk``: the shortest duration that respects
  v_max, a_max (and j_max if given);
- ``optimal``: the minimum-duration profile with zero residual at every mode under v_max, a_max
  (and j_max), from a linear programme on N intervals (``bases.optimal``), unfiltered; the held
  samples at the servo period are corrected to zero residual too. It is **not robust**: 5 % off
  the mode it leaves ten times ZV's residual (2.05 against 0.21 a_max/ω² on the paper's move);
- ``optimal_robust``: the minimum-duration profile whose residual (``band_residual``: the amplitude
  after the move over a_max/ω², which for a shaped acceleration step is the shaper's V) stays within
  ``tolerance`` (default 0.05) at every frequency of a band around each mode (``band_hz``, or
  ± ``band_fraction``, default 0.2, as for ``si``); the programme bounds it at finitely many
  frequencies and the planned move, as streamed at the servo period, is checked at 241 frequencies
  per band and tightened until each is within the tolerance (1e-3 slack). Jerk-limited with
  ``max_jerk`` (piecewise-constant jerk). When no profile is found (or planning takes longer than the
  option ``time_budget_s``, or the programme would be too large) the optimal laws fall back to ``zv``
  (``si`` with the same tolerance and band for the robust law) and say why in ``metadata["fallback"]``.

``mode`` (``joint_tuning.ModeSpec``) is a ``Mode`` or a sequence of them, shared by every joint
(several modes cascade one filter per mode), or one entry per joint: ``PerJoint([...])`` (each entry
a ``Mode`` or a sequence of ``Mode``), or a sequence of the contract's ``JointModes`` (each joint
tuned to its modes at its end point; ``si`` robust over the frequencies the joint crosses). The
options ``jerk_multiple``, ``tolerance``, ``band_fraction``, ``band_hz`` take one value or one per
joint. Each joint gets its own filter; all joints still finish together: T_f = max_j (B_j + F_j)
over the joints' minimum base durations B_j and filter durations F_j, and a joint whose base and
filter end earlier gets its base stretched (never cut) to T_f − F_j: the bang-bang at lower cruise
velocity (``stretch_bangbang``), Ruckig's jerk-limited base with a minimum duration, the jerk law's
base with its own box and spacing. When every joint has the same tuning the move is planned exactly
as with one shared mode.

Conventions: samples at t_k = k·dt exactly, k = 0..N with N = ⌈T_f/dt⌉; the last sample
is exactly the target at rest. Arrays are (N+1,) for a scalar start/target and
(N+1, J) for 1-D start/target (J joints, time-synchronised: every joint's base is
stretched to the slowest joint's base duration, so all joints finish together).
Derivatives are exact (analytic or convolved form); the jerk of a law whose acceleration
steps (bang-bang or impulse-shaped bang-bang) is reported as its one-sided value, 0.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from flexaxis_msgs_py.checks import require_known_options, require_positive, require_vector
from flexaxis_msgs_py.mode_description import JointModes
from flexaxis_planner.bases.plans import PlanJob
from flexaxis_planner.filters import Cascade, Filter
from flexaxis_planner.joint_tuning import JointTuning, ModeSpec, PerJoint, joint_tunings, shared_tuning
from flexaxis_planner.law_table import LAWS, law_row
from flexaxis_planner.machine import Limits, Mode
from flexaxis_planner.motion import MAX_SAMPLES, JointPlan, Motion, Trajectory, base_end_s, sample_grid

__all__ = [
    "LAW_NAMES",
    "OPTIMAL_LAWS",
    "SHAPER_LAWS",
    "JERK_LAWS",
    "SMOOTH_LAW_NAMES",
    "Trajectory",
    "Motion",
    "JointPlan",
    "plan",
    "build_motion",
    "law_options",
    "law_filter",
    "path_filters",
    "path_law_refusal",
    "PATH_LAWS",
    "as_modes",
    "mode_spec",
    "base_end_s",
    "validate_move",
    "sample_grid",
    "MAX_SAMPLES",
]

# views of the law table (``law_table.LAWS``)
LAW_NAMES: tuple[str, ...] = tuple(LAWS)
SHAPER_LAWS: tuple[str, ...] = tuple(n for n, r in LAWS.items() if r.family == "shaper")
JERK_LAWS: tuple[str, ...] = tuple(n for n, r in LAWS.items() if r.family in ("box", "damped_box"))
SMOOTH_LAW_NAMES: tuple[str, ...] = tuple(n for n, r in LAWS.items() if r.family == "smooth")
OPTIMAL_LAWS: dict[str, str] = {n: r.fallback for n, r in LAWS.items() if r.fallback is not None}  # law -> its fallback
NEGLIGIBLE_DISTANCE = 1e-200


def law_options(law: str) -> tuple[str, ...]:
    """Keyword options ``plan`` accepts for ``law``."""
    return law_row(law).options


def as_modes(mode: Mode | Sequence[Mode] | None) -> list[Mode]:
    """``mode`` as a list of Mode (empty for None); several modes cascade one filter each."""
    if mode is None:
        return []
    modes = [mode] if isinstance(mode, Mode) else list(mode)
    for m in modes:
        if not isinstance(m, Mode):
            raise ValueError(f"mode must be a Mode or a sequence of Mode, got {type(m).__name__}")
    return modes


def mode_spec(mode: ModeSpec) -> ModeSpec:
    """``mode`` checked: a shared Mode or sequence of Mode as ``as_modes`` gives it, else the per-joint form."""
    if mode is None or isinstance(mode, Mode):
        return as_modes(mode)
    if isinstance(mode, PerJoint):
        return mode
    items = list(mode)  # type: ignore[arg-type]
    if all(isinstance(m, Mode) for m in items):
        return items
    if any(isinstance(m, JointModes) for m in items) or any(isinstance(m, (list, tuple)) for m in items):
        return items
    return as_modes(items)


def law_filter(law: str, modes: list[Mode], options: dict[str, Any],
               mode_options: list[dict[str, Any]] | None = None) -> Filter | None:
    """The filter of ``law`` for ``modes`` (None for unfiltered laws); ``mode_options``: a shaper's options per mode."""
    row = law_row(law)
    if row.filter is None:
        return None
    if not modes:
        raise ValueError(f"mode is required for law '{law}' (a Mode(frequency_hz, damping_ratio))")
    parts = row.filter(modes, options, mode_options)
    return parts[0] if len(parts) == 1 else Cascade(parts)


def _joint_filters(law: str, tunings: list[Any], shared: Any) -> list[Filter | None]:
    """Each joint's filter of ``law`` for its tuning (one filter for all when they share it; None unfiltered)."""
    if not law_row(law).filtered:
        return [None] * len(tunings)
    if shared is not None:
        return [law_filter(law, list(shared.modes), shared.options, shared.mode_options())] * len(tunings)
    return [law_filter(law, list(t.modes), t.options, t.mode_options()) for t in tunings]


PATH_LAWS: tuple[str, ...] = tuple(n for n, r in LAWS.items() if r.filtered and r.positive)
"""The laws that shape a timed path: a filter alone (shaper, box, damped box) with positive impulses."""


def path_law_refusal(law: str) -> str | None:
    """Why ``law`` cannot shape a timed path (one line naming the laws that can), or None."""
    row = law_row(law)
    if row.filtered and row.positive:
        return None
    why = "has no filter (its base is the law)" if not row.filtered else \
        "has negative impulses (its shaped path could leave the limits the path keeps)"
    return f"law '{law}' {why}: a timed path is shaped by the law's filter alone; law must be one of {list(PATH_LAWS)}"


def path_filters(law: str, start: np.ndarray, target: np.ndarray, modes: ModeSpec,
                 options: dict[str, Any]) -> tuple[list[Filter], dict[str, Any]]:
    """Each joint's filter of ``law`` for a timed path from ``start`` to ``target`` (tuned as a move between them
    is), and the tuning's metadata (``modes``, ``joint_modes`` as ``build_motion`` gives them).

    A path is shaped by the law's filter alone: a law without one (bang-bang, smooth, optimal: their base is
    the law) or with negative impulses (UM-ZV: its shaped path could leave the limits the path keeps) is
    refused, ValueError naming the laws that shape paths."""
    refusal = path_law_refusal(law)
    if refusal is not None:
        raise ValueError(refusal)
    tunings, shared, meta = _tunings(law, start, target, modes, options)
    return _joint_filters(law, tunings, shared), meta  # type: ignore[return-value]


def _tunings(law: str, start: np.ndarray, target: np.ndarray, modes: ModeSpec,
             options: dict[str, Any]) -> tuple[list[JointTuning], JointTuning | None, dict[str, Any]]:
    """The options checked against the law's row; each joint's tuning, the one they share (None: per joint),
    and the metadata that names them (``modes``, with ``joint_modes`` when the joints differ)."""
    require_known_options(f"law '{law}'", options, law_row(law).options)
    tunings = joint_tunings(law, modes, start, target, options)
    shared = shared_tuning(tunings)
    first = shared if shared is not None else tunings[0]
    meta: dict[str, Any] = {"modes": [(m.frequency_hz, m.damping_ratio) for m in first.modes], "options": dict(options)}
    if shared is None:
        meta["joint_modes"] = [[(m.frequency_hz, m.damping_ratio) for m in t.modes] for t in tunings]
    return tunings, shared, meta


def build_motion(law: str, start: np.ndarray, target: np.ndarray, limits: list[Limits],
                 modes: ModeSpec, options: dict[str, Any], sample_period_s: float | None = None) -> Motion:
    """The continuous-time law for validated inputs (see ``plan``): the law's row composes its filter and its base.

    ``modes``: any ``ModeSpec`` (module docs). ``sample_period_s`` is the servo period the law
    will be sampled at; only the ``optimal`` laws use it (their held samples are corrected to
    zero residual).
    """
    row = law_row(law)
    distances = target - start
    # moves below 1e-200 m (sub-normal arithmetic) are null moves: the last sample snaps to the target
    distances = np.where(np.abs(distances) < NEGLIGIBLE_DISTANCE, 0.0, distances)
    tunings, shared, meta = _tunings(law, start, target, modes, options)
    first = shared if shared is not None else tunings[0]
    if shared is None:
        if not row.uses_mode:
            shared = tunings[0]  # unfiltered: the modes do not enter the law
    filters = _joint_filters(law, tunings, shared)
    optimal_modes = list(first.modes) if shared is not None else [list(t.modes) for t in tunings]

    def fallback(fallback_limits: list[Limits], reason: str) -> Motion:
        fallback_modes: Any = PerJoint(optimal_modes) if shared is None else optimal_modes
        # the fallback keeps the options it shares with the law (the band law's tolerance and band for SI)
        kept = {k: v for k, v in options.items() if k in law_row(row.fallback).options}
        motion = build_motion(row.fallback, start, target, fallback_limits, fallback_modes, kept)  # type: ignore[arg-type]
        motion.law = law
        motion.metadata["fallback"] = {"law": row.fallback, "reason": reason}
        return motion

    mode_options = ([shared.mode_options()] * len(tunings) if shared is not None
                    else [t.mode_options() for t in tunings])
    job = PlanJob(law, start, target, distances, limits, filters, shared is not None, meta, first.options,
                  optimal_modes, sample_period_s, fallback, mode_options)
    return row.base.plan(job)


def validate_move(start: Any, target: Any, limits: Limits) -> tuple[np.ndarray, np.ndarray, list[Limits], bool]:
    """Start/target as (J,) arrays, per-joint scalar limits, and whether the move is scalar."""
    if not isinstance(limits, Limits):
        raise ValueError(f"limits must be a Limits, got {type(limits).__name__}")
    scalar = np.ndim(start) == 0 and np.ndim(target) == 0
    s = require_vector("start", start)
    g = require_vector("target", target)
    if s.size != g.size:
        raise ValueError(f"start and target must have the same length, got {s.size} and {g.size}")
    if scalar and limits.joints_count not in (None, 1):
        raise ValueError(f"a scalar move needs scalar limits, got {limits.joints_count} joints")
    return np.array(s), np.array(g), limits.per_joint(s.size), scalar


def plan(law: str, start: Any, target: Any, limits: Limits, mode: ModeSpec = None,
         dt: float = 1e-3, **options: Any) -> Trajectory:
    """Plan ``law`` from ``start`` to ``target`` (scalars, or 1-D arrays one per joint) and sample it at ``dt``.

    ``limits`` may hold per-joint arrays; ``mode`` (shared, or per joint: module docs) is required
    by every filtered law. Options: ``tolerance`` (EI family, SI, optimal_robust), ``band_hz``/``band_fraction``
    (SI, optimal_robust), ``jerk_multiple``/``jerk_time_s`` (jerk laws); all but ``jerk_time_s`` one value or one
    per joint. Raises ValueError on bad input.
    """
    law_row(law)
    step = require_positive("dt", dt)
    s, g, per_joint, scalar = validate_move(start, target, limits)
    motion = build_motion(law, s, g, per_joint, mode_spec(mode), options, sample_period_s=step)
    return motion.sample(step, scalar)
