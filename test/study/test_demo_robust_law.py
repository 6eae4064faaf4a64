"""The demo's robust law against SI in the demo's own stiffness cases, offline on the same plant.

The demo plans ``optimal_robust`` at ``demo.LAW_TOLERANCES`` over the ±30 % band SI uses (the parameter
file's ``insensitivity``), and runs both on the two-mass axis with the true stiffness ×0.7, ×1 and ×1.3. The
lockstep graph reproduces this offline simulation bit for bit (``test_demo``: quiet and loaded runs equal), so
the claim is checked here, where it is cheap: the robust law leaves no more residual than SI in any of the three
cases, and takes less time.
"""

from __future__ import annotations

import yaml

from flexaxis_planner.laws import plan
from flexaxis_planner.machine import Limits, Mode
from flexaxis_sim.graph.demo import CASES, LAW_TOLERANCES, shipped_tolerance
from flexaxis_sim.graph.launcher import default_params_file
from flexaxis_sim.plant.two_mass import TwoMassAxis
from flexaxis_sim.study.measurement import measure
from flexaxis_sim.study.scenario import paper_scenario


def test_the_demo_robust_law_beats_si_in_every_stiffness_case():
    planner = yaml.safe_load(default_params_file().read_text())["planner"]["ros__parameters"]
    band = float(planner["insensitivity"])
    sc = paper_scenario()
    mode, limits = Mode(sc.frequency_hz, sc.damping_ratio), Limits(sc.max_velocity, sc.max_acceleration)
    si = plan("si", 0.0, sc.distance_m, limits, mode, sc.dt, tolerance=shipped_tolerance(), band_fraction=band)
    robust = plan("optimal_robust", 0.0, sc.distance_m, limits, mode, sc.dt,
                  tolerance=LAW_TOLERANCES["optimal_robust"], band_fraction=band)
    assert robust.duration_s < si.duration_s
    for case, scale in CASES.items():
        (row,), _ = measure([TwoMassAxis(stiffness_scale=scale)], [si, robust], sc, output="load")
        # both residuals are tens of micrometres, fitted on the same window: a difference of a few percent is
        # far above the fit's round-off (nanometres)
        assert row[1].residual_m <= row[0].residual_m, (case, row[1].residual_m, row[0].residual_m)
