"""Layering of the three packages, read from the sources with ``ast`` (no ROS graph).

(a) contract ← planner ← sim: ``flexaxis_msgs_py`` imports neither of the others,
    ``flexaxis_planner`` never imports ``flexaxis_sim``, and ``flexaxis_sim`` imports
    ``flexaxis_planner`` only where it needs motion laws (:data:`PLANNER_USERS`);
(b) module-level imports form no cycle (imports inside functions may break one: they
    must be listed in :data:`CYCLE_BREAKERS`);
(c) no module imports a private name or module (``_x``) of another sub-package;
(d) the pure modules import in a process where rclpy cannot be imported.
"""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Iterable, Mapping

import pytest
from source_imports import PACKAGES, Import, all_modules, imports, modules, subpackage, targets

KNOWN = all_modules()
ALL_IMPORTS = [imp for name, path in KNOWN.items() for imp in imports(name, path)]

FORBIDDEN = {
    "flexaxis_msgs_py": ("flexaxis_planner", "flexaxis_sim"),
    "flexaxis_planner": ("flexaxis_sim",),
    "flexaxis_sim": (),
}
PLANNER_USERS = ("flexaxis_sim.study", "flexaxis_sim.graph.demo", "flexaxis_sim.graph.demo_paths", "flexaxis_sim.verbs.demo",
                 "flexaxis_sim.identify.recommend", "flexaxis_sim.plant.controller_inputs", "flexaxis_sim.analysis.bound")
"""The flexaxis_sim modules (or sub-packages) that may import flexaxis_planner: the study,
the demo's list of law names, the demo's paths part (the given path as JTC interpolates it and the planner's
command stream, offline: its unshaped figures), identify's recommendation (law selection and planning), the
axis's joint_trajectory_controller stand-in (JTC's interpolation, one implementation) and
the analysis's zero-vibration bound (law optimal)."""

CYCLE_BREAKERS: frozenset[tuple[str, str]] = frozenset()
"""(importer, imported) pairs imported inside a function because a module-level import would close a cycle."""

def within(module: str, prefixes: Iterable[str]) -> bool:
    return any(module == p or module.startswith(p + ".") for p in prefixes)


RCLPY_FREE = (
    [m for m in modules("flexaxis_planner") if not m.startswith("flexaxis_planner.ros")]
    + ["flexaxis_planner.ros", "flexaxis_planner.ros.planner_params", "flexaxis_planner.ros.pacing",
       "flexaxis_planner.ros.stream_input"]
    + [m for m in modules("flexaxis_sim") if within(m, [f"flexaxis_sim.{s}" for s in ("plant", "measure", "study", "analysis", "bag", "identify")])]
    + [f"flexaxis_msgs_py.{m}" for m in ("checks", "topics", "pacing", "stamps", "moves", "cdr", "convert", "runtime.parameters",
                                          "runtime.publish", "runtime.silence", "runtime.one_graph", "runtime.backlog")]
    + [f"flexaxis_sim.{m}" for m in ("graph.compare_runs", "graph.liveness", "graph.load", "replay.verify")]
)
MUST_USE_RCLPY: frozenset[str] = frozenset()
"""Modules of the sub-packages above that may import rclpy (none today)."""
NEEDS_RCLPY = "flexaxis_msgs_py.qos"  # the control: it must fail to import without rclpy


# --- (a) who imports whom --------------------------------------------------------------------
def layering_violations(found: Iterable[Import]) -> list[str]:
    bad = []
    for imp in found:
        pkg = imp.importer.split(".")[0]
        if imp.top in FORBIDDEN.get(pkg, ()):
            bad.append(f"{imp.importer}:{imp.line} imports {imp.module}")
        elif pkg == "flexaxis_sim" and imp.top == "flexaxis_planner" and not within(imp.importer, PLANNER_USERS):
            bad.append(f"{imp.importer}:{imp.line} imports {imp.module}, but only {PLANNER_USERS} may")
    return bad


def test_packages_import_only_downwards():
    assert layering_violations(ALL_IMPORTS) == []


def test_every_planner_user_exists_and_uses_the_planner():
    users = {imp.importer for imp in ALL_IMPORTS if imp.importer.startswith("flexaxis_sim") and imp.top == "flexaxis_planner"}
    for allowed in PLANNER_USERS:
        assert allowed in KNOWN, f"{allowed} is no module any more: update PLANNER_USERS"
        assert any(within(u, [allowed]) for u in users), f"{allowed} no longer imports flexaxis_planner: drop it"


@pytest.mark.parametrize(
    ("importer", "module"),
    [
        ("flexaxis_msgs_py.cdr", "flexaxis_planner.laws"),
        ("flexaxis_msgs_py.cdr", "flexaxis_sim.plant"),
        ("flexaxis_planner.streamer", "flexaxis_sim.plant.model"),
        ("flexaxis_sim.nodes.axis_node", "flexaxis_planner.laws"),
    ],
)
def test_layering_check_catches_an_upward_import(importer, module):
    assert layering_violations([Import(importer, module, (), 1, True)])


# --- (b) no import cycles ----------------------------------------------------------------------
def import_graph(runtime: bool) -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {name: set() for name in KNOWN}
    for imp in ALL_IMPORTS:
        if imp.runtime == runtime:
            graph[imp.importer].update(targets(imp, KNOWN))
    return graph


def path_between(graph: Mapping[str, set[str]], start: str, goal: str) -> list[str] | None:
    """A shortest import chain start → … → goal, or None."""
    previous: dict[str, str | None] = {start: None}
    queue = [start]
    while queue:
        node = queue.pop(0)
        if node == goal:
            chain = [node]
            while (node := previous[node]) is not None:
                chain.append(node)
            return chain[::-1]
        for nxt in sorted(graph.get(node, ())):
            if nxt not in previous:
                previous[nxt] = node
                queue.append(nxt)
    return None


def cycles(graph: Mapping[str, set[str]]) -> list[list[str]]:
    """One cycle through each module that lies on one, as a chain m → … → m."""
    found = []
    for module, deps in graph.items():
        for dep in sorted(deps):
            chain = path_between(graph, dep, module)
            if chain is not None:
                found.append([module, *chain])
                break
    return found


def test_module_level_imports_form_no_cycle():
    assert cycles(import_graph(runtime=True)) == []


def test_imports_inside_functions_that_break_a_cycle_are_listed():
    module_level = import_graph(runtime=True)
    breakers = {
        (importer, dep)
        for importer, deps in import_graph(runtime=False).items()
        for dep in deps
        if path_between(module_level, dep, importer) is not None
    }
    assert breakers == CYCLE_BREAKERS


def test_cycle_check_catches_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c", "a"], ["b", "c", "a", "b"], ["c", "a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


# --- (c) private names stay in their sub-package ---------------------------------------------------
def is_private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def private_violations(found: Iterable[Import]) -> list[str]:
    bad = []
    for imp in found:
        if imp.importer not in KNOWN or imp.top not in PACKAGES:
            continue
        home = subpackage(imp.importer, KNOWN[imp.importer])
        for target in [imp.module] + [f"{imp.module}.{n}" for n in imp.names if f"{imp.module}.{n}" in KNOWN]:
            if any(is_private(part) for part in target.split(".")) and target.rpartition(".")[0] != home:
                bad.append(f"{imp.importer}:{imp.line} imports the private module {target}")
        owner = subpackage(imp.module, KNOWN[imp.module]) if imp.module in KNOWN else imp.module
        for name in imp.names:
            if is_private(name) and f"{imp.module}.{name}" not in KNOWN and owner != home:
                bad.append(f"{imp.importer}:{imp.line} imports the private name {name} of {imp.module}")
    return bad


def test_no_private_name_crosses_a_subpackage():
    assert private_violations(ALL_IMPORTS) == []


@pytest.mark.parametrize(
    ("importer", "module", "names", "caught"),
    [
        ("flexaxis_sim.verbs.analyze", "flexaxis_sim.verbs._common", (), False),  # same sub-package
        ("flexaxis_sim.graph.demo", "flexaxis_sim.verbs._common", (), True),
        ("flexaxis_sim.graph.demo", "flexaxis_sim.verbs", ("_common",), True),
        ("flexaxis_planner.streamer", "flexaxis_planner.laws", ("_private",), False),  # same sub-package
        ("flexaxis_planner.ros.node", "flexaxis_planner.laws", ("_private",), True),
        ("flexaxis_sim.study.references", "flexaxis_planner.laws", ("_private",), True),
    ],
)
def test_private_check(importer, module, names, caught):
    assert bool(private_violations([Import(importer, module, names, 1, True)])) == caught


# --- (d) the pure modules import without rclpy ------------------------------------------------------
BLOCKED_IMPORT = r"""
import importlib, json, sys, traceback

class NoRclpy:
    def find_spec(self, name, path=None, target=None):
        if name == "rclpy" or name.startswith("rclpy."):
            raise ImportError(f"rclpy is blocked (importing {name})")
        return None

sys.meta_path.insert(0, NoRclpy())
errors = {}
for module in json.loads(sys.argv[1]):
    try:
        importlib.import_module(module)
    except Exception as exc:
        missing = getattr(exc, "name", None) if isinstance(exc, ModuleNotFoundError) else None
        errors[module] = {"missing": missing, "error": traceback.format_exc(limit=-4)}
print(json.dumps({"errors": errors, "rclpy_loaded": any(m.split(".")[0] == "rclpy" for m in sys.modules)}))
"""


def rclpy_chain(module: str) -> str:
    """The module-level import chain from ``module`` to rclpy, as the sources show it."""
    graph = import_graph(runtime=True)
    for imp in ALL_IMPORTS:
        if imp.runtime and imp.top == "rclpy":
            graph[imp.importer].add("rclpy")
    chain = path_between(graph, module, "rclpy")
    return " -> ".join(chain) if chain else "(no module-level chain: a deferred import ran)"


def test_pure_modules_import_without_rclpy():
    wanted = [m for m in RCLPY_FREE if m not in MUST_USE_RCLPY]
    result = subprocess.run(
        [sys.executable, "-c", BLOCKED_IMPORT, json.dumps(wanted + [NEEDS_RCLPY])],
        capture_output=True, text=True, timeout=240, check=True,
    )
    report = json.loads(result.stdout.strip().splitlines()[-1])
    errors = report.pop("errors")
    assert "rclpy is blocked" in errors.pop(NEEDS_RCLPY, {}).get("error", ""), "the rclpy blocker did not work"
    errors = {m: e for m, e in errors.items() if e["missing"] != "matplotlib"}  # not rclpy's fault
    assert errors == {}, "\n".join(f"{m}: {rclpy_chain(m)}\n{e['error']}" for m, e in errors.items())
    assert not report["rclpy_loaded"]
