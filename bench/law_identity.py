"""Bit identity of every law's plan, the streamer with preemptions, the study's numbers and the law selection.

    python bench/law_identity.py --write bench/law_identity.json      # the reference, from a known state
    python bench/law_identity.py --check bench/law_identity.json      # every hash must be equal

Each case is a SHA-256 of the exact float bytes (``np.asarray(x, float).tobytes()``) of what it
computes, in a fixed order; metadata is hashed as sorted JSON (planning times left out: they are
wall-clock). Cases, for every law of ``LAW_NAMES``:

- ``plan``: 1 joint, short and long moves, without and with a jerk limit; 3 joints with a shared mode
  and with per-joint modes (``PerJoint``, one a cascade of two modes) and per-joint limits; the
  contract's ``JointModes`` with a position table; options where the law takes them (tolerance,
  band_fraction, jerk_multiple, jerk_time_s, intervals), shared and per joint;
- ``stream``: the streamer from rest with preemptions at several ticks (mid-base, after the base,
  during the filter's tail, repeated), 1 and 3 joints, with and without a jerk limit; the planner's
  shipped configuration (envelope on) with goals that force the ``after_end`` fallback and refusals;
  ``start_request``/``preemption`` planned off the tick path and installed;
- ``study``: ``compute_numbers`` on the quick grid (cycle times, design sweep, robustness, smooth laws);
- ``select``: ``tuning.select_law`` and ``identify.recommend.recommend`` on a few modes.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from typing import Any

import numpy as np

from flexaxis_msgs_py.mode_description import JointModes, ModeTable
from flexaxis_planner.joint_tuning import PerJoint
from flexaxis_planner.laws import LAW_NAMES, plan
from flexaxis_planner.machine import Limits, Mode
from flexaxis_planner.streamer import SetpointStreamer

DT = 1e-3
MODE = Mode(4.0, 0.05)
MODES3 = PerJoint([Mode(3.0, 0.02), [Mode(5.0, 0.05), Mode(11.0, 0.01)], Mode(7.5, 0.0)])
MODES3_ONE = PerJoint([Mode(3.0, 0.02), Mode(5.0, 0.05), Mode(7.5, 0.0)])  # a cascade holds one damped box at most


LIMITS = (Limits(1.0, 4.0), Limits(1.0, 4.0, 100.0), Limits(np.array([1.0, 0.8, 1.5]), np.array([4.0, 3.0, 6.0])),
          Limits(np.array([1.0, 0.8, 1.5]), np.array([4.0, 3.0, 6.0]), np.array([100.0, 60.0, 200.0])))
"""One joint without and with a jerk limit, three joints without and with one."""


def modes3(law: str) -> PerJoint:
    return MODES3_ONE if law == "damped_jerk" else MODES3


def _digest(parts: list[Any]) -> str:
    h = hashlib.sha256()
    for p in parts:
        if isinstance(p, (str, bytes)):
            h.update(p.encode() if isinstance(p, str) else p)
        else:
            h.update(np.asarray(p, float).tobytes())
    return h.hexdigest()


def _meta(meta: dict[str, Any]) -> str:
    clean = {k: v for k, v in meta.items() if k != "planning_time_s"}
    return json.dumps(clean, sort_keys=True, default=repr)


def law_options(law: str, per_joint: bool) -> list[dict[str, Any]]:
    """Option sets for ``law``: defaults first, then what it takes."""
    sets: list[dict[str, Any]] = [{}]
    if law in ("ei", "2hump_ei", "3hump_ei"):
        sets.append({"tolerance": [0.05, 0.03, 0.08] if per_joint else 0.03})
    if law == "si":
        sets.append({"tolerance": 0.04, "band_fraction": [0.1, 0.2, 0.3] if per_joint else 0.3})
        sets.append({"band_hz": (3.5, 4.6)} if not per_joint else {"tolerance": [0.05, 0.02, 0.05]})
    if law in ("jerk", "damped_jerk"):
        sets.append({"jerk_multiple": [1, 2, 3] if per_joint else 2})
        if not per_joint:
            sets.append({"jerk_time_s": 0.3})
    if law in ("optimal", "optimal_robust"):
        sets = [{}, {"intervals": 40}] if not per_joint else [{}]
    return sets


def plan_cases() -> dict[str, str]:
    out = {}
    lim1, lim1j, lim3, lim3j = LIMITS
    table = ModeTable((0.0, 0.5, 1.0), (3.0, 4.0, 5.0), (0.03, 0.03, 0.03))
    for law in LAW_NAMES:
        y_modes = ((6.0, 0.02),) if law == "damped_jerk" else ((6.0, 0.02), (13.0, 0.01))
        joint_modes = [JointModes("x", ((4.0, 0.03),), table), JointModes("y", y_modes), JointModes("z", ((5.0, 0.0),))]
        optimal = law.startswith("optimal")
        for opts in law_options(law, False):
            key = json.dumps(opts, sort_keys=True)
            for dist in ((0.01, 0.5) if not optimal else (0.02, 0.4)):
                for name, lim in (("v_a", lim1), ("v_a_j", lim1j)):
                    tr = plan(law, 0.1, 0.1 + dist, lim, MODE, DT, **opts)
                    out[f"plan/{law}/1j/{name}/{dist}/{key}"] = _digest(
                        [tr.t, tr.position, tr.velocity, tr.acceleration, tr.jerk, [tr.duration_s], _meta(tr.metadata)])
            start, target = np.array([0.0, 0.2, -0.1]), np.array([0.4, 0.25, 0.5])
            for name, lim in (("v_a", lim3), ("v_a_j", lim3j)):
                if optimal and opts:
                    continue
                tr = plan(law, start, target, lim, MODE, DT, **opts)
                out[f"plan/{law}/3j_shared/{name}/{key}"] = _digest(
                    [tr.t, tr.position, tr.velocity, tr.acceleration, tr.jerk, [tr.duration_s], _meta(tr.metadata)])
        for opts in law_options(law, True):
            key = json.dumps(opts, sort_keys=True)
            start, target = np.array([0.0, 0.2, -0.1]), np.array([0.4, 0.25, 0.5])
            for name, lim in (("v_a", lim3), ("v_a_j", lim3j)):
                for mname, modes in (("perjoint", modes3(law)), ("jointmodes", joint_modes)):
                    if optimal and mname == "jointmodes" and name == "v_a_j":
                        continue
                    tr = plan(law, start, target, lim, modes, DT, **opts)
                    out[f"plan/{law}/3j_{mname}/{name}/{key}"] = _digest(
                        [tr.t, tr.position, tr.velocity, tr.acceleration, tr.jerk, [tr.duration_s], _meta(tr.metadata)])
    return out


def _run_stream(streamer: SetpointStreamer, goals: list[tuple[int, Any]], tail_max: int = 20000) -> list[Any]:
    """Step ``wait`` ticks then set each goal; record every setpoint and each PlanInfo (or refusal)."""
    parts: list[Any] = []
    for wait, goal in goals:
        for _ in range(wait):
            parts.append(np.stack(streamer.step()))
        try:
            info = streamer.set_goal(goal)
            parts += [info.strategy, [info.start_tick, info.end_tick, info.duration_s], _meta(info.metadata)]
        except ValueError as exc:
            parts.append("refused:" + str(exc))
    for _ in range(tail_max):
        parts.append(np.stack(streamer.step()))
        if not streamer.is_moving:
            break
    parts.append(np.stack(streamer.step()))
    return parts


def stream_cases() -> dict[str, str]:
    from flexaxis_planner.ros.planner_params import PLANNER_PARAMS, build_streamer

    out = {}
    lim1, lim1j, lim3, lim3j = LIMITS
    for law in LAW_NAMES:
        optimal = law.startswith("optimal")
        for name, lim in (("v_a", lim1), ("v_a_j", lim1j)):
            s = SetpointStreamer(law, [0.0], lim, MODE, DT)
            goals = [(0, [0.5]), (150, [0.2]), (300, [0.9]), (40, [0.85]), (900, [0.1])]
            if optimal:
                goals = goals[:3]
            out[f"stream/{law}/1j/{name}"] = _digest(_run_stream(s, goals))
        for name, lim in (("v_a", lim3), ("v_a_j", lim3j)):
            if optimal and name == "v_a_j":
                continue
            s = SetpointStreamer(law, np.array([0.0, 0.2, -0.1]), lim, modes3(law), DT)
            goals = [(0, [0.4, 0.25, 0.5]), (120, [0.1, 0.4, 0.0]), (500, [0.6, 0.1, 0.3])]
            if optimal:
                goals = goals[:2]
            out[f"stream/{law}/3j_perjoint/{name}"] = _digest(_run_stream(s, goals))
    defaults = {p.name: p.default for p in PLANNER_PARAMS}
    for law in LAW_NAMES:
        for jerk in (0.0, 60.0):
            if law.startswith("optimal") and jerk:
                continue
            s = build_streamer({**defaults, "law": law, "max_jerk": [jerk]})
            # goals near the stroke's ends and reversals: after_end fallbacks and refusals
            goals = [(0, [0.95]), (80, [0.02]), (60, [0.99]), (200, [0.0]), (30, [1.0]), (400, [0.5])]
            out[f"stream/{law}/shipped/jerk{jerk}"] = _digest(_run_stream(s, goals))
    # off the tick path: start_request and preemption planned ahead, installed at their tick
    for law in ("zv", "jerk", "sine", "si"):
        s = SetpointStreamer(law, [0.0, 0.0], Limits(1.0, 4.0, 80.0), MODE, DT)
        parts: list[Any] = []
        planned = s.start_request([0.3, 0.6]).plan()
        for _ in range(5):
            parts.append(np.stack(s.step()))
        info = s.start(planned)
        parts += [info.strategy, [info.start_tick, info.end_tick]]
        for at in (60, 200, 380):
            while s.tick < at - 20:
                parts.append(np.stack(s.step()))
            req = s.preemption([0.1 + at / 1000, 0.2], at)
            if req is None:
                parts.append("none")
                continue
            p = req.plan()
            while s.tick < at:
                parts.append(np.stack(s.step()))
            info = s.install(p)
            parts += [info.strategy, [info.start_tick, info.end_tick]]
        while s.is_moving:
            parts.append(np.stack(s.step()))
        out[f"stream/{law}/off_path"] = _digest(parts)
    return out


def study_cases() -> dict[str, str]:
    from flexaxis_sim.study.progress import Progress
    from flexaxis_sim.study.report import json_ready
    from flexaxis_sim.study.runner import compute_numbers
    from flexaxis_sim.study.scenario import StudyGrid, paper_scenario

    numbers = compute_numbers(paper_scenario(), StudyGrid.quick(), Progress())
    out = {}
    for key, value in numbers.items():
        out[f"study/{key}"] = _digest([json.dumps(json_ready(value), sort_keys=True, default=repr)])
    return out


def select_cases() -> dict[str, str]:
    from flexaxis_planner.tuning import robustness_table, select_law
    from flexaxis_sim.identify.recommend import recommend
    from flexaxis_sim.identify.report import _recommendation_json

    def fields(c: Any) -> list[Any]:
        return [c.law, json.dumps(c.options, sort_keys=True, default=repr), [c.added_time_s, c.worst_residual],
                repr((c.meets_tolerance, c.needs_headroom))]

    out = {}
    for f, z, tol, unc in ((4.0, 0.0, 0.05, 0.2), (7.0, 0.05, 0.03, 0.1), (2.5, 0.1, 0.05, 0.4)):
        sel = select_law(f, tol, uncertainty=unc, damping_ratio=z, allow_negative=True)
        out[f"select/{f}/{z}"] = _digest([sel.law, json.dumps(sel.options, sort_keys=True), [sel.added_time_s,
                                          sel.worst_residual, *sel.band_hz, sel.tolerance]]
                                         + [x for c in sel.candidates for x in fields(c)])
        out[f"robustness/{f}/{z}"] = _digest([repr(robustness_table(f, z, tol))])
        rec = recommend("x", f, z, (f * (1 - unc), f * (1 + unc * 0.5)), tolerance=tol)
        out[f"recommend/{f}/{z}"] = _digest([json.dumps(_recommendation_json(rec), sort_keys=True, default=repr)])
    return out


def compute(parts: list[str]) -> dict[str, str]:
    result: dict[str, str] = {}
    for name, fn in (("plan", plan_cases), ("stream", stream_cases), ("select", select_cases), ("study", study_cases)):
        if parts and name not in parts:
            continue
        t0 = time.perf_counter()
        result.update(fn())
        print(f"{name}: {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return result


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write")
    ap.add_argument("--check")
    ap.add_argument("--only", default="", help="comma-separated: plan,stream,select,study")
    args = ap.parse_args()
    hashes = compute([p for p in args.only.split(",") if p])
    if args.write:
        with open(args.write, "w") as fh:
            json.dump(hashes, fh, indent=1, sort_keys=True)
        print(f"{len(hashes)} cases written to {args.write}")
    if args.check:
        with open(args.check) as fh:
            ref = json.load(fh)
        checked = [k for k in hashes if k in ref]
        differ = [k for k in checked if hashes[k] != ref[k]]
        part_of = {"robustness": "select", "recommend": "select"}
        missing = [k for k in ref if k not in hashes and (not args.only or part_of.get(k.split("/")[0], k.split("/")[0])
                                                          in args.only.split(","))]
        for k in differ:
            print("DIFFERS", k)
        for k in missing:
            print("MISSING", k)
        print(f"{len(checked)} cases checked, {len(differ)} differ, {len(missing)} missing")
        return 1 if differ or missing else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
