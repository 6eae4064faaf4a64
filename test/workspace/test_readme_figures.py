"""The README's figures regenerate from the commands named beside them (issue 25, item 3).

The JTC table is recomputed with the expression the README names and compared cell for cell; the
kfv paragraph's claims are recomputed on the study's scenario. The demo's wall time is checked by
`make bench` (bench/bench_demo_time.py: minutes of graph runs).
"""

from __future__ import annotations

import re
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from readme_blocks import readme_section

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text()


def _section(title: str) -> str:
    return readme_section(title, README)


def test_the_jtc_table_is_what_its_command_prints():
    section = _section("Driving a ros2_control controller")
    (command,) = re.findall(r"\(`(flexaxis_sim\.study\.interpolation\.format_jtc_table\(.*?\))`\)", section)
    table: list[str] = []  # the first table after the command
    for line in section.split(command, 1)[1].splitlines():
        if line.startswith("|"):
            table.append(line)
        elif table:
            break
    from flexaxis_sim.study import interpolation
    from flexaxis_sim.study.scenario import Scenario

    expression = command.removeprefix("flexaxis_sim.study.interpolation.")
    printed = eval(expression, {**vars(interpolation), "Scenario": Scenario})  # the README's own words
    # deterministic offline cores printed to 4 decimals (mm): a cell that moved is drift (or a change to look at)
    assert table == printed.splitlines()  # before: si 1.051 s / 0.1135 mm, it prints 1.050 / 0.1197


def _residual_m(scenario, law: str = "bangbang") -> float:
    from flexaxis_planner.laws import build_motion
    from flexaxis_sim.study.measurement import measure

    motion = build_motion(law, np.array([0.0]), np.array([scenario.distance_m]), [scenario.limits], [scenario.mode], {})
    (measured,), _ = measure([scenario.plant()], [motion.sample(scenario.dt, scalar=True)], scenario)
    return measured[0].residual_m


def test_the_kfv_paragraph_holds():
    from flexaxis_sim.study.scenario import Scenario

    text = " ".join(_section("Two commands").split())  # where the demo's numbers are explained
    found = re.search(r"([0-9.]+) times the residual of eq\. \(1\) without feedforward", text)
    assert found, "the README names the factor the default kfv: 1 costs"
    factor = float(found.group(1))
    base = Scenario()
    assert base.kfv == 1.0  # the default the paragraph is about
    with_ff = {kv: _residual_m(replace(base, kv=kv)) for kv in (7.0, 14.0, 28.0)}
    # kfv 1 cancels the servo lag: kv drops out of the residual (to the fit's precision)
    assert max(with_ff.values()) == pytest.approx(min(with_ff.values()), rel=1e-6)
    without = _residual_m(replace(base, kfv=0.0))
    # the README rounds the ratio to 2 digits; the closed form is |k_v + p| / k_v at the mode's pole p
    pole = complex(-base.damping_ratio * base.omega, base.omega * np.sqrt(1 - base.damping_ratio ** 2))
    assert with_ff[14.0] / without == pytest.approx(abs(base.kv + pole) / base.kv, rel=1e-3)
    assert with_ff[14.0] / without == pytest.approx(factor, abs=0.05)


def test_the_bench_checks_the_demo_time_the_readme_states():
    sys.path.insert(0, str(ROOT / "bench"))
    try:
        from bench_demo_time import stated_range_s
    finally:
        sys.path.pop(0)
    low, high = stated_range_s(README)
    assert 0 < low < high
