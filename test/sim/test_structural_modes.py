"""Axes with several modes: the drive train's mode plus structural modes of the load (plant/structure.py).

- One mode: the plants' outputs are those of the code before structural modes existed (every 25th sample
  stored from commit 76d7e5b; bit for bit on the machine where they were taken, within round-off elsewhere).
- Two modes: the reduced model's tool position against an independent modal sum (residues of the
  transfer function at its known poles, the held staircase as a sum of steps); the two-mass axis's
  against scipy's expm of a series connection realised by scipy.signal.tf2ss.
- A ZV cascade tuned to both modes leaves far less than a ZV tuned to the drive's mode alone.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from flexaxis_msgs_py.mode_description import joint_modes_from_parameters, mode_params
from flexaxis_msgs_py.runtime.parameters import ParameterSet
from flexaxis_planner import plan
from flexaxis_planner.machine import Limits, Mode
from flexaxis_sim.nodes.axis_params import AXIS_PARAMS, build_axis_model, check_axis_config
from flexaxis_sim.plant import ReducedModel, TwoMassAxis
from flexaxis_sim.plant.two_mass import closed_loop_matrices

DT = 1e-3
JOINTS = ["x"]
SPECS = (*AXIS_PARAMS, *mode_params(JOINTS))
DEFAULTS = {p.name: p.default for p in SPECS}
TWO_MODES = {"modes.x.frequency_hz": [9.8, 23.0], "modes.x.damping_ratio": [0.0132, 0.02], "modes.x.participation": 0.3}


def config(**changes):
    return {**DEFAULTS, **changes}


def smooth_reference(n: int = 1500) -> np.ndarray:
    """0.1 m -> 0.4 m by a quintic over 0.6 s, then held (independent of the planner)."""
    s = np.clip(np.arange(n) * DT / 0.6, 0.0, 1.0)
    return 0.1 + 0.3 * (10 * s**3 - 15 * s**4 + 6 * s**5)


ONE_MODE = json.loads((Path(__file__).with_name("one_mode_reference.json")).read_text())
"""Every 25th sample of the one-mode plants' outputs (batch and stepper, motor and load) for the reference
below, computed with the code of commit 76d7e5b, before structural modes existed."""
ONE_MODE_TOLERANCE_M = 1e-11
"""The same algorithms on another BLAS or CPU move each matrix entry by a few ulps; the stable closed loop
carries such a perturbation with a gain of order one per step, so over 1500 steps of a 0.4 m move the outputs
move by well under 1e-12 m. (On the machine where the reference was taken the outputs are bit-identical.)"""


@pytest.mark.parametrize("case", sorted(ONE_MODE["cases"]))
def test_one_mode_outputs_are_those_of_the_code_before_structural_modes(case):
    expected = ONE_MODE["cases"][case]
    (model,) = build_axis_model(config(**expected["changes"]), JOINTS)
    ref = smooth_reference()
    batch = model.simulate_outputs(ref, DT)
    stepper = model.stepper(DT, initial_position=float(ref[0]))
    steps = np.array([stepper.step(float(x)) for x in ref])
    every = ONE_MODE["every"]
    for name, got in (("batch_motor", batch.motor_position), ("batch_load", batch.load_position),
                      ("step_motor", steps[:, 0]), ("step_load", steps[:, 1])):
        np.testing.assert_allclose(np.asarray(got)[::every], expected[name], rtol=0, atol=ONE_MODE_TOLERANCE_M,
                                   err_msg=f"{case} {name}")


def _modal_sum_response(poles: np.ndarray, residues: np.ndarray, gain: float, u: np.ndarray, x0: float) -> np.ndarray:
    """y[n] of a strictly proper H (distinct poles, residues, H(0) = gain) for u held over each period, from rest at x0.

    Step k (size u[k] - u[k-1]) contributes s(t_n - t_k) for n > k, s(t) = gain + sum_i r_i / p_i e^{p_i t}
    (H(s) / s in partial fractions; s(0) = 0)."""
    n = u.size
    du = np.diff(np.concatenate([[x0], u]))
    lags = np.arange(1, n) * DT  # t_n - t_k for n - k = 1 .. n-1
    step = gain + np.sum((residues / poles)[:, None] * np.exp(np.outer(poles, lags)), axis=0).real
    kernel = np.concatenate([[0.0], step])
    return x0 + np.convolve(du, kernel)[:n]


def test_two_mode_reduced_model_matches_a_modal_sum():
    """eq. (1) with a structural mode (23 Hz, zeta 0.02, 30 %): the tool is loop * M1 * ((1 - p) + p M2).

    The reference is built from the factors' poles and residues only (no state space). Tolerance: the
    residues are exact functions of distinct poles (separation > 40 rad/s, condition ~1), each step's
    response is summed over 1500 terms of size <= the move (0.3 m): rounding ~1500 * eps * 0.3 m = 1e-13 m
    (1.3e-15 m measured); 1e-12 m fails on any modelling slip (the
    second mode alone rings at ~1e-4 m).
    """
    f1, z1, f2, z2, p, kv, kfv = 9.8, 0.0132, 23.0, 0.02, 0.3, 14.0, 1.0
    model = ReducedModel(f1, z1, kv, kfv, structure=((f2, z2, p),))
    ref = smooth_reference()
    tool = model.simulate(ref, DT, output="load")
    drive = model.simulate(ref, DT, output="motor")

    w1, w2 = 2 * math.pi * f1, 2 * math.pi * f2
    poles = np.array([-kv] + [(-z * w + s * 1j * w * math.sqrt(1 - z * z)) for z, w in ((z1, w1), (z2, w2))
                              for s in (1, -1)])

    def numerator(s):  # N(s) of H = N / D, D = c prod(s - p_i), from the factors
        m2_blend = (1 - p) * (1 + 2 * z2 / w2 * s + s * s / w2**2) + p * (1 + 2 * z2 / w2 * s)
        return (1 + kfv / kv * s) * (1 + 2 * z1 / w1 * s) * m2_blend

    c = 1.0 / (kv * w1**2 * w2**2)

    def residue(k):
        return numerator(poles[k]) / (c * np.prod(poles[k] - np.delete(poles, k)))

    residues = np.array([residue(k) for k in range(poles.size)])
    expected = _modal_sum_response(poles, residues, 1.0, ref, float(ref[0]))
    assert np.max(np.abs(tool - expected)) < 1e-12
    # The drive is eq. (1) unchanged: it does not ring at 23 Hz.
    assert np.max(np.abs(drive - ReducedModel(f1, z1, kv, kfv).simulate(ref, DT))) < 1e-12
    assert np.max(np.abs(tool - drive)) > 1e-5



def _series_reference(axis: TwoMassAxis, f2: float, z2: float, p: float, ref: np.ndarray) -> np.ndarray:
    """The tool of the two-mass axis with one structural mode, from scipy alone: the drive's loop
    (closed_loop_matrices) in series with (1 - p) + p M2(s) realised by scipy.signal.tf2ss, discretised
    by scipy.linalg.expm of the balanced augmented matrix, stepped by a plain loop."""
    a, b = closed_loop_matrices(axis.parameters, axis.stiffness_n_per_m)
    b = b[:, :2]  # x_ref, v_ref (k_fa = 0: a_ref does not enter)
    c_load = np.array([0.0, 0, 1, 0, 0, 0])
    w = 2 * math.pi * f2
    d2 = np.array([1 / w**2, 2 * z2 / w, 1.0])
    n2 = np.array([0.0, 2 * z2 / w, 1.0])
    a_s, b_s, c_s, d_s = scipy.signal.tf2ss((1 - p) * d2 + p * n2, d2)
    n, m = a.shape[0], a_s.shape[0]
    big = np.zeros((n + m + 2, n + m + 2))
    big[:n, :n] = a
    big[n:n + m, :n] = b_s @ c_load[None, :]
    big[n:n + m, n:n + m] = a_s
    big[:n, n + m:] = b
    balanced, (scale, _) = scipy.linalg.matrix_balance(big * DT, permute=False, separate=True)
    phi = (scipy.linalg.expm(balanced) / scale[None, :]) * scale[:, None]
    ad, bd = phi[:n + m, :n + m], phi[:n + m, n + m:]
    x = np.concatenate([axis.rest_state(np.array(ref[0]))[:n], -np.linalg.solve(a_s, b_s[:, 0] * ref[0])])
    velocity = np.diff(np.concatenate([[ref[0]], ref])) / DT
    out = np.empty(ref.size)
    for k in range(ref.size):
        out[k] = (c_s @ x[n:])[0] + d_s[0, 0] * (c_load @ x[:n])
        x = ad @ x + bd @ np.array([ref[k], velocity[k]])
    return out


def test_two_mode_two_mass_axis_matches_scipy_in_series():
    """The node's two-mass axis with modes [9.8, 23] Hz (the second at 30 %) against the series reference.

    The linear path steps in Schur coordinates, whose eigenvector bases round: on the drive alone
    (participation 0: the structure passes the load through) the one-mode plant, bit-identical to the code
    before structure, keeps ~1e-10 m from this reference (which the per-step path matches to 1e-14 m, below).
    The structure carries that error with at most its peak gain |(1 - p) + p M2| <= 1 + p / (2 zeta2), so the
    two-mode tool must agree within that multiple (plus rounding)."""
    ref = smooth_reference()
    (axis,) = build_axis_model(config(**TWO_MODES), JOINTS)
    (plain,) = build_axis_model(config(**{"modes.x.frequency_hz": [9.8], "modes.x.damping_ratio": [0.0132]}), JOINTS)
    reference_error = np.max(np.abs(plain.simulate(ref, DT, output="load") - _series_reference(plain, 23.0, 0.02, 0.0, ref)))
    assert reference_error < 1e-9  # 3e-9 of the 0.3 m move: the bound below is not vacuous
    tool = axis.simulate(ref, DT, output="load")
    error = np.max(np.abs(tool - _series_reference(axis, 23.0, 0.02, 0.3, ref)))
    assert error <= (1 + 0.3 / (2 * 0.02)) * reference_error + 1e-12
    assert np.max(np.abs(tool - plain.simulate(ref, DT, output="load"))) > 1e-5  # the structure rings
    # The motor encoder and the drive's mode are the joint's without structure.
    assert axis.closed_loop_mode() == plain.closed_loop_mode()
    # (quantised: rounding on either side of a count boundary may flip one count)
    assert np.max(np.abs(axis.simulate(ref, DT) - plain.simulate(ref, DT))) <= 1.000001 * plain.parameters.encoder_resolution_m
    # The batch and streaming paths agree bit for bit, structure included, relative to the origin as the node runs them.
    relative = ref - ref[0]
    stepper = axis.stepper(DT, initial_position=0.0)
    assert np.array_equal(np.array([stepper.step(float(x)).load_position for x in relative]),
                          axis.simulate(relative, DT, output="load"))


def test_the_per_step_path_rings_the_structure_exactly():
    """A one-entry mode table (the nonlinear per-step path, constant stiffness) against the series reference.

    Both are exact ZOH steps of the same system in physical states ([Ad | Bd] from a balanced expm): they
    differ by the rounding of 1500 steps of states <= 0.4 m, ~1500 * eps * 0.4 m = 1.3e-13 m."""
    ref = smooth_reference()
    (per_step,) = build_axis_model(config(**TWO_MODES, **{"mode_table.x.position": [0.5],
                                                          "mode_table.x.frequency_hz": [9.8]}), JOINTS)
    assert not per_step.parameters.is_linear
    tool = per_step.simulate(ref, DT, output="load")
    assert np.max(np.abs(tool - _series_reference(per_step, 23.0, 0.02, 0.3, ref))) < 1e-12
    stepper = per_step.stepper(DT, initial_position=float(ref[0]))
    assert np.array_equal(np.array([stepper.step(float(x)).load_position for x in ref]), tool)


def _tool_residual(axis, trajectory, target: float) -> float:
    """Largest |tool - target| from 0.3 s after the move's end (the lag has decayed to < 2 %) for 1.5 s."""
    n = trajectory.position.size
    reference = np.concatenate([trajectory.position, np.full(2000, target)])
    tool = axis.simulate(reference, DT, output="load")
    return float(np.max(np.abs(tool[n + 300:n + 1800] - target)))


def test_a_zv_cascade_tuned_to_both_modes_leaves_far_less_than_one_tuned_to_the_drive():
    """ZV on the drive's mode alone leaves the 23 Hz structural mode ringing (V_ZV(23 Hz; 9.8 Hz) ~ 0.6, times
    its 30 %); the cascade of ZVs on both cancels it. Fails on a plant that does not simulate the second mode."""
    (axis,) = build_axis_model(config(**TWO_MODES), JOINTS)
    limits = Limits(2.0, 4.0)
    drive = Mode(*axis.closed_loop_mode())
    one = _tool_residual(axis, plan("zv", 0.1, 0.4, limits, drive, DT), 0.4)
    both = _tool_residual(axis, plan("zv", 0.1, 0.4, limits, [drive, Mode(23.0, 0.02)], DT), 0.4)
    assert one > 3e-6  # the second mode rings at micrometres (the drive's own, shaped, at 0.4 um)
    assert both < 0.1 * one


@pytest.mark.parametrize("changes, words", [
    ({"modes.x.participation": [0.6, 0.6], "modes.x.frequency_hz": [9.8, 23.0, 41.0], "modes.x.damping_ratio": 0.01},
     "modes.x.participation must sum to at most 1"),
    ({"modes.x.participation": 1.5}, "modes.x.participation must be in [0, 1]"),
    ({"modes.x.participation": [0.1, 0.2]}, "modes.x.participation must hold 1 or 1 values"),
    ({"modes.x.frequency_hz": [9.8], "modes.x.damping_ratio": None}, "modes.x.participation is given for a joint of one mode"),
    ({"modes.x.frequency_hz": [9.8, 600.0]}, "servo_rate_hz 1000 is too slow"),
])
def test_a_bad_participation_or_mode_is_refused_with_the_parameter_name(changes, words):
    values = {**TWO_MODES, **changes}
    params = ParameterSet(SPECS, check=check_axis_config)
    reason = params.reason(values, config(**values))
    assert reason is not None and words in reason, reason


def test_participation_defaults_and_reaches_both_models():
    (modes,) = joint_modes_from_parameters(JOINTS, config(**{"modes.x.frequency_hz": [9.8, 23.0, 41.0]}))
    assert modes.participation == (0.3, 0.3)
    reduced, two_mass = (build_axis_model(config(model=m, **TWO_MODES), JOINTS)[0] for m in ("reduced", "two_mass"))
    assert [(s.frequency_hz, s.damping_ratio, s.participation) for s in reduced.structure] == [(23.0, 0.02, 0.3)]
    assert two_mass.parameters.structural_modes == ((23.0, 0.02, 0.3),)
    assert reduced.mode_frequency_hz == two_mass.mode_frequency_hz == 23.0
