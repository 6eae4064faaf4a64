"""The law table: one row per law, the only place that names laws; base kinds that plan and replan themselves;
preemption requests that are frozen snapshots, planned on any thread.

Tolerances: the closed forms of ``theory`` and the planner compute T_f along different float paths
(square roots and sums of a few terms), so they agree to round-off of the durations, ~1e-15 relative;
1e-12 leaves three orders of magnitude.
"""

from __future__ import annotations

import ast
import threading
from pathlib import Path

import numpy as np
import pytest

from flexaxis_planner import laws
from flexaxis_planner.bases.plans import BASE_KINDS, SPACED_BANG_BANG
from flexaxis_planner.filters import box_for_mode
from flexaxis_planner.joint_tuning import PerJoint
from flexaxis_planner.law_table import LAWS, Law, law_row
from flexaxis_planner.laws import LAW_NAMES, build_motion, plan
from flexaxis_planner.machine import Limits, Mode
from flexaxis_planner.streamer import PlanContext, Preemption, SetpointStreamer, StartRequest

ROOT = Path(__file__).resolve().parents[2]
MODE = Mode(4.0, 0.05)
LIM = Limits(1.0, 4.0)
LIM_J = Limits(1.0, 4.0, 100.0)


def test_every_law_is_one_row_and_the_name_lists_are_views_of_the_table():
    assert LAW_NAMES == tuple(LAWS)
    assert [r.name for r in LAWS.values()] == list(LAWS)
    assert set(laws.SHAPER_LAWS) == {n for n, r in LAWS.items() if r.family == "shaper"}
    assert set(laws.JERK_LAWS) == {"jerk", "damped_jerk"}
    assert set(laws.SMOOTH_LAW_NAMES) == {"sine", "square_sine", "minjerk"}
    assert laws.OPTIMAL_LAWS == {"optimal": "zv", "optimal_robust": "si"}
    for name, row in LAWS.items():
        assert laws.law_options(name) == row.options
        assert (row.filter is None) == (laws.law_filter(name, [MODE], {}) is None)
    assert [n for n, r in LAWS.items() if r.takes_tolerance] == ["ei", "2hump_ei", "3hump_ei", "si", "optimal_robust"]
    assert [n for n, r in LAWS.items() if r.takes_band] == ["si", "optimal_robust"]
    assert [n for n, r in LAWS.items() if not r.positive] == ["um_zv"]
    with pytest.raises(ValueError, match="law must be one of"):
        law_row("zvx")


@pytest.mark.parametrize("law", LAW_NAMES)
def test_every_planned_base_kind_replans_itself(law):
    """Each motion's ``base_kind`` names a base kind of ``BASE_KINDS`` (what the streamer replans it with)."""
    for limits in (LIM, LIM_J):
        if law.startswith("optimal") and limits is LIM_J:
            continue
        motion = build_motion(law, np.zeros(1), np.array([0.3]), limits.per_joint(1), [MODE], {}, 1e-3)
        assert motion.base_kind in BASE_KINDS
        assert len(motion.joints) == 1


def test_a_shared_tuning_is_one_equal_entry_per_joint_and_per_joint_tuning_one_each():
    shared = build_motion("zv", np.zeros(3), np.array([0.3, 0.1, 0.2]), LIM.per_joint(3), [MODE], {})
    assert len(shared.joints) == 3 and shared.synchronised
    assert all(j.filter is shared.joints[0].filter for j in shared.joints)
    modes = PerJoint([Mode(3.0, 0.0), Mode(5.0, 0.0), Mode(7.0, 0.0)])
    apart = build_motion("jerk", np.zeros(3), np.array([0.3, 0.1, 0.2]), LIM.per_joint(3), modes, {})
    assert not apart.synchronised
    assert [j.filter.duration_s for j in apart.joints] == pytest.approx([1 / 3, 1 / 5, 1 / 7], rel=1e-15)
    assert [j.spacing_s for j in apart.joints] == [j.filter.duration_s for j in apart.joints]  # T1, T2 >= T_j


@pytest.mark.parametrize("law, distance", [
    ("bangbang", 0.05), ("bangbang", 0.9), ("jerk", 0.05), ("jerk", 0.9),  # triangular and trapezoidal bases
    ("zv", 0.05), ("zv", 0.2), ("zvd", 0.05), ("zvd", 0.2),  # the shapers' closed forms hold below v_max
])
def test_the_rows_closed_form_cycle_time_is_the_planned_duration(law, distance):
    row = law_row(law)
    assert row.cycle_time is not None
    limits = Limits(1.0, 4.0)
    tr = plan(law, 0.0, distance, limits, MODE)
    filt = laws.law_filter(law, [MODE], {})
    assert row.cycle_time(distance, 1.0, 4.0, filt, MODE) == pytest.approx(tr.duration_s, rel=1e-12)


def test_no_cycle_time_where_the_theory_has_none():
    assert {n for n, r in LAWS.items() if r.cycle_time is not None} == {"bangbang", "zv", "zvd", "jerk"}


def test_adding_a_law_is_adding_a_row(monkeypatch):
    """A jerk law with T_j = 2/f, added as one row: it plans and streams (with a preemption) as the jerk law
    with jerk_multiple = 2 does, sample for sample."""
    row = Law("jerk2", SPACED_BANG_BANG, "box", lambda modes, options, per_mode: [box_for_mode(m, 2) for m in modes])
    monkeypatch.setitem(LAWS, "jerk2", row)
    new = plan("jerk2", 0.0, 0.4, LIM, MODE)
    ref = plan("jerk", 0.0, 0.4, LIM, MODE, jerk_multiple=2)
    assert new.duration_s == ref.duration_s
    np.testing.assert_array_equal(new.position, ref.position)
    np.testing.assert_array_equal(new.acceleration, ref.acceleration)

    def stream(law, **options):
        s = SetpointStreamer(law, [0.0], LIM, MODE, 1e-3, **options)
        s.set_goal([0.4])
        out = [np.stack(s.step()) for _ in range(200)]
        info = s.set_goal([0.1])
        while s.is_moving:
            out.append(np.stack(s.step()))
        return info.strategy, np.array(out)

    (strategy_new, out_new), (strategy_ref, out_ref) = stream("jerk2"), stream("jerk", jerk_multiple=2)
    assert strategy_new == strategy_ref
    np.testing.assert_array_equal(out_new, out_ref)


# -- no law-name tests outside the table -------------------------------------------------------------

def _law_name_tests(path: Path) -> list[str]:
    """Comparisons of a name or attribute called ``law``/``name`` with law names, or membership in a law list."""
    found = []
    tree = ast.parse(path.read_text())
    names = set(LAW_NAMES)
    for node in ast.walk(tree):
        if not isinstance(node, ast.Compare):
            continue
        left = node.left
        subject = left.id if isinstance(left, ast.Name) else left.attr if isinstance(left, ast.Attribute) else None
        if subject not in ("law", "name"):
            continue
        for op, right in zip(node.ops, node.comparators):
            literal = [right] if isinstance(right, ast.Constant) else list(getattr(right, "elts", []))
            if any(isinstance(e, ast.Constant) and e.value in names for e in literal):
                found.append(f"{path.name}:{node.lineno}")
            if isinstance(op, (ast.In, ast.NotIn)) and isinstance(right, ast.Name) and right.id.endswith("_LAWS"):
                found.append(f"{path.name}:{node.lineno}")
    return found


def test_no_module_of_laws_or_the_study_tests_law_names():
    files = [ROOT / "src/flexaxis_planner/flexaxis_planner/laws.py",
             ROOT / "src/flexaxis_planner/flexaxis_planner/streamer.py",
             ROOT / "src/flexaxis_planner/flexaxis_planner/tuning.py",
             ROOT / "src/flexaxis_planner/flexaxis_planner/joint_tuning.py",
             ROOT / "src/flexaxis_sim/flexaxis_sim/identify/recommend.py",
             *sorted((ROOT / "src/flexaxis_sim/flexaxis_sim/study").glob("*.py"))]
    found = [hit for f in files for hit in _law_name_tests(f)]
    assert found == []


def test_the_streamer_does_not_switch_on_the_base_kind():
    assert not [n for n in vars(SetpointStreamer) if n.startswith(("_replan", "_after", "_successor"))]
    source = (ROOT / "src/flexaxis_planner/flexaxis_planner/streamer.py").read_text()
    assert "base_kind ==" not in source and "base_kind in" not in source


# -- pure requests -------------------------------------------------------------------------------------

def _moving(law="zv", limits=LIM_J):
    s = SetpointStreamer(law, [0.0, 0.0], limits, MODE, 1e-3)
    s.set_goal([0.5, 0.3])
    for _ in range(120):
        s.step()
    return s


def test_requests_hold_a_snapshot_not_the_streamer():
    s = _moving()
    request = s.preemption([0.2, 0.1], s.tick + 5)
    assert isinstance(request, Preemption)
    assert not any(isinstance(v, SetpointStreamer) for v in vars(request).values())
    assert isinstance(request.context, PlanContext)
    idle = SetpointStreamer("zv", [0.0, 0.0], LIM_J, MODE, 1e-3)
    start = idle.start_request([0.4, 0.4])
    assert isinstance(start, StartRequest)
    assert not any(isinstance(v, SetpointStreamer) for v in vars(start).values())


@pytest.mark.parametrize("law", ["zv", "jerk", "sine"])
def test_a_preemption_planned_on_another_thread_while_ticks_go_on_is_the_one_set_goal_plans(law):
    """The request is planned in a thread while the streamer steps to its tick: the result, installed there,
    streams exactly what ``set_goal`` at that tick streams on a twin streamer."""
    live, twin = _moving(law), _moving(law)
    at = live.tick + 20
    request = live.preemption([0.2, 0.1], at)
    planned = {}
    worker = threading.Thread(target=lambda: planned.setdefault("p", request.plan()))
    worker.start()
    for _ in range(20):
        live.step()
        twin.step()
    worker.join(timeout=30)
    info = live.install(planned["p"])
    twin_info = twin.set_goal([0.2, 0.1])
    assert (info.strategy, info.end_tick) == (twin_info.strategy, twin_info.end_tick)
    out_live, out_twin = [], []
    while live.is_moving or twin.is_moving:
        out_live.append(np.stack(live.step()))
        out_twin.append(np.stack(twin.step()))
    np.testing.assert_array_equal(np.array(out_live), np.array(out_twin))
