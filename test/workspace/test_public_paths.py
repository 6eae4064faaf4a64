"""The import paths and entry points that users already rely on keep working after the restructuring.

The README names the thin re-exports kept for existing users; each must be the very object
of its new home, so that the two can never drift apart.
"""

from __future__ import annotations

import importlib
from importlib.metadata import entry_points

import pytest

KEPT_PATHS = [
    ("flexaxis_planner.shapers", "make_shaper", "flexaxis_planner.filters.shapers"),
    ("flexaxis_planner.shapers", "SHAPER_NAMES", "flexaxis_planner.filters.shapers"),
    ("flexaxis_sim.metrics", "move_metrics", "flexaxis_sim.measure.metrics"),
    ("flexaxis_sim.metrics", "fit_residual_vibration", "flexaxis_sim.measure.metrics"),
    ("flexaxis_sim.plant", "ReducedModel", "flexaxis_sim.plant.reduced"),
    ("flexaxis_sim.plant", "TwoMassAxis", "flexaxis_sim.plant.two_mass"),
    ("flexaxis_sim.plant", "AxisParameters", "flexaxis_sim.plant.nominal"),
    ("flexaxis_sim.plant", "simulate_many", "flexaxis_sim.plant.simulate"),
]


@pytest.mark.parametrize("old, name, new", KEPT_PATHS)
def test_kept_import_path_is_the_new_object(old, name, new):
    assert getattr(importlib.import_module(old), name) is getattr(importlib.import_module(new), name)


def test_residual_vibration_is_the_residual_ratio_under_its_old_name():
    from flexaxis_planner.filters import residual_ratio
    from flexaxis_planner.shapers import residual_vibration

    assert residual_vibration is residual_ratio


def test_planner_face_exports_the_library_entry_points():
    import flexaxis_planner

    for name in ("plan", "Limits", "Mode", "make_shaper", "SetpointStreamer", "LAW_NAMES", "Trajectory"):
        assert name in flexaxis_planner.__all__, name
        assert getattr(flexaxis_planner, name) is not None
    trajectory = flexaxis_planner.plan("zv", 0.0, 0.1, flexaxis_planner.Limits(1.0, 4.0),
                                       flexaxis_planner.Mode(9.8, 0.0132), 1e-3)
    assert trajectory.position[-1] == 0.1


EXPECTED_SCRIPTS = {
    "planner": "flexaxis_planner.ros.node:main",
    "flexaxis-planner": "flexaxis_planner.ros.node:main",
    "flexaxis": "flexaxis_planner.cli:main",
    "axis": "flexaxis_sim.nodes.axis_node:main",
    "flexaxis-axis": "flexaxis_sim.nodes.axis_node:main",
    "monitor": "flexaxis_sim.nodes.monitor_node:main",
    "flexaxis-monitor": "flexaxis_sim.nodes.monitor_node:main",
}
EXPECTED_VERBS = {"shaper", "law", "launch", "move", "analyze", "replay", "study", "demo", "identify", "recommend"}


def test_console_scripts_keep_their_names_and_load():
    scripts = {ep.name: ep for ep in entry_points(group="console_scripts") if ep.value.startswith("flexaxis")}
    assert {name: ep.value for name, ep in scripts.items()} == EXPECTED_SCRIPTS
    for ep in scripts.values():
        assert callable(ep.load())


def test_flexaxis_verbs_keep_their_names_and_load():
    verbs = {ep.name: ep for ep in entry_points(group="flexaxis.verbs")}
    assert set(verbs) == EXPECTED_VERBS
    for ep in verbs.values():
        module = ep.load()
        assert module.DESCRIPTION and callable(module.add_arguments) and callable(module.main)
