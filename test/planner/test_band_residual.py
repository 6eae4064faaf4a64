"""The band residual measure (``band_residual``) against independent references.

- a direct simulation of the mode x'' + 2ζωx' + ω²x = ω²x_ref with scipy's solve_ivp, driven by the held
  samples of a bang-bang move, its free-oscillation amplitude after the move read from the state;
- the literature's closed forms at ζ = 0: V_ZV(ω) = |cos(πω/2ω_n)|, V_ZVD(ω) = cos²(πω/2ω_n) for an
  acceleration step shaped by ZV / ZVD (Singer & Seering);
- the staircase closed form of ``planner_reference`` (a separate implementation, one frequency at a time).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from planner_reference import band_residual_reference
from scipy.integrate import solve_ivp

from flexaxis_planner.band_residual import (band_frequencies, held_residual, residual_of_steps,
                                            worst_band_residual)
from flexaxis_planner.laws import plan
from flexaxis_planner.machine import Limits, Mode

DT = 1e-3


def _simulated(position: np.ndarray, dt: float, frequency_hz: float, zeta: float, a_max: float) -> float:
    """solve_ivp on each held interval; the amplitude √(e² + ((ė + ζωe)/ω_d)²) at the end over a_max/(ω·ω_d)."""
    w = 2 * math.pi * frequency_hz
    wd = w * math.sqrt(1 - zeta**2)
    state = np.array([position[0], 0.0])
    for x_ref in position[:-1]:  # sample k held on [k·dt, (k+1)·dt); the last one, from K·dt on, is the target
        sol = solve_ivp(lambda t, y: [y[1], w * w * (x_ref - y[0]) - 2 * zeta * w * y[1]], (0.0, dt), state,
                        method="DOP853", rtol=1e-12, atol=1e-15)
        state = sol.y[:, -1]
    e, de = state[0] - position[-1], state[1]  # from K·dt on: a free oscillation about the target
    return math.hypot(e, (de + zeta * w * e) / wd) * w * wd / a_max


def test_held_residual_matches_a_direct_simulation_of_the_damped_mode():
    traj = plan("bangbang", 0.0, 0.05, Limits(1.0, 4.0), dt=DT)
    for f, z in ((3.0, 0.0), (7.3, 0.1)):
        ours = held_residual(traj.position, DT, f, z, 4.0)[0]
        simulated = _simulated(traj.position, DT, f, z, 4.0)
        # solve_ivp at rtol 1e-12 over ~220 steps: ~1e-10 of the move; the amplitude is ≥ 1e-2 of it
        assert ours == pytest.approx(simulated, rel=1e-7)


def test_a_shaped_acceleration_step_gives_the_shapers_closed_form_v():
    fn = 5.0
    w = np.linspace(0.5, 1.5, 41) * fn
    zv = residual_of_steps(np.array([0.0, 0.5 / fn]), np.array([0.5, 0.5]) * 3.0, 2, w, 0.0, 3.0)
    np.testing.assert_allclose(zv, np.abs(np.cos(np.pi * w / (2 * fn))), atol=1e-13)
    zvd = residual_of_steps(np.array([0.0, 0.5 / fn, 1.0 / fn]), np.array([0.25, 0.5, 0.25]), 2, w, 0.0, 1.0)
    np.testing.assert_allclose(zvd, np.cos(np.pi * w / (2 * fn)) ** 2, atol=1e-13)
    # one unshaped jump of a_max leaves exactly the unit, at every frequency and damping
    np.testing.assert_allclose(residual_of_steps(np.array([0.2]), np.array([2.0]), 2, w, 0.07, 2.0), 1.0, rtol=1e-14)


def test_the_forms_agree_and_the_bangbang_leaves_what_the_issue_measured():
    traj = plan("bangbang", 0.0, 0.9, Limits(2.0, 4.0), dt=DT)
    f = band_frequencies((9.8 * 0.8, 9.8 * 1.2), 81)
    ours = held_residual(traj.position, DT, f, 0.0132, 4.0)
    np.testing.assert_allclose(ours, band_residual_reference(traj.position, DT, f, 0.0132, 4.0), rtol=1e-9)
    # the triangular move's acceleration jumps +a, −2a, +a: 4 at most, 2.85 at worst over ±20 % here
    assert worst_band_residual(traj.position, DT, [(9.8 * 0.8, 9.8 * 1.2, 0.0132)], 4.0) == pytest.approx(2.85,
                                                                                                            abs=0.01)


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="damping_ratio"):
        held_residual(np.zeros(3), DT, 5.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="max_acceleration"):
        residual_of_steps(np.zeros(1), np.ones(1), 2, 5.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="band_hz"):
        band_frequencies((5.0, 4.0))
