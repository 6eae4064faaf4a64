"""Timed paths through the planner's streamer (issue 29): the node's planned stream is the offline shaped path
sample for sample, the mode's residual falls with the law's filter, refusals name the law, the point or the
parameter, and a path replaced mid-way (by a path or a point goal) carries on without a jump."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from flexaxis_planner.bases.timed_path import PathPoints, sample_path, shape_path, timed_path
from flexaxis_planner.filters.shapers import make_shaper
from flexaxis_planner.ros.planner_params import PLANNER_PARAMS, build_streamer
from flexaxis_planner.safe_stream import SafeStream

DEFAULTS = {p.name: p.default for p in PLANNER_PARAMS}
F_HZ, ZETA, DT = 9.8, 0.0132, 1e-3
V_MAX, A_MAX = 2.0, 4.0
JOINTS = ["x", "y"]

VIA = PathPoints(np.array([0.5, 1.2, 1.9, 2.5]),
                 np.array([[0.1, 0.2], [0.4, 0.35], [0.7, 0.2], [0.7, 0.05]]),
                 np.array([[0.2, 0.2], [0.4, 0.0], [0.2, -0.25], [0.0, 0.0]]))
"""Three via points and the end, cubic (p and v at each point), from rest at 0."""


def streamer(law: str = "zvd", **overrides):
    config = {**DEFAULTS, "law": law, "joints": JOINTS, "frequency_hz": F_HZ, "damping_ratio": ZETA,
              "max_velocity": [V_MAX], "max_acceleration": [A_MAX], "initial_position": [0.0, 0.0], **overrides}
    return build_streamer(config)


def stream(s, ticks: int | None = None) -> np.ndarray:
    out = []
    while s.is_moving if ticks is None else len(out) < ticks:
        out.append(np.stack(s.step()))
    return np.array(out)


def rest(joints: int = 2) -> np.ndarray:
    return np.zeros((3, joints))


@pytest.mark.parametrize("law", ["zv", "zvd", "ei", "jerk", "damped_jerk"])
def test_the_streamed_path_is_the_offline_shaped_path_sample_for_sample(law):
    s = streamer(law)
    info = s.set_path(VIA)
    out = stream(s)
    path = timed_path(VIA.times_s, VIA.positions, VIA.velocities, start=rest())
    if law in ("zv", "zvd", "ei"):
        design = make_shaper(law, F_HZ, ZETA)  # designed here, not taken from the streamer
        offline = shape_path(path, [design, design], DT)
    else:
        from flexaxis_planner.filters import box_for_mode, damped_box_for_mode
        from flexaxis_planner.machine import Mode

        make = box_for_mode if law == "jerk" else damped_box_for_mode
        box = make(Mode(F_HZ, ZETA))
        offline = shape_path(path, [box, box], DT)
    assert out.shape == offline.shape
    # the same knots through the same filter, evaluated by two evaluators: O(1) values, round-off ~1e-15
    np.testing.assert_allclose(out, offline, rtol=0, atol=1e-12)
    assert info.end_tick == out.shape[0] - 1
    np.testing.assert_array_equal(out[-1, 0], VIA.positions[-1])  # it ends exactly on the last point, at rest
    assert np.all(out[-1, 1:] == 0.0)


def test_the_path_deviation_is_the_shaped_path_against_the_path_delayed_by_the_filter_s_mean():
    s = streamer("zvd")
    s.set_path(VIA)
    values = s.motion.metadata["timed_path"]
    out = stream(s)
    zvd = make_shaper("zvd", F_HZ, ZETA)
    t_c = float(zvd.amplitudes @ zvd.times)  # ZVD's centre of its impulses, written out
    path = timed_path(VIA.times_s, VIA.positions, VIA.velocities, start=rest())
    t = np.arange(out.shape[0]) * DT
    error = out[:, 0] - path.at(t - t_c)[:, 0]
    # shaped samples against the path's: the same O(1) values, round-off ~1e-15
    np.testing.assert_allclose(values["deviation_m"], np.abs(error).max(axis=0), rtol=0, atol=1e-12)
    assert values["deviation_joint_space_m"] == pytest.approx(np.linalg.norm(error, axis=1).max(), abs=1e-12)
    assert values["added_s"] == pytest.approx(zvd.duration_s, rel=1e-12)
    assert values["mean_delay_s"] == pytest.approx([t_c, t_c], rel=1e-12)
    assert values["points"] == 4 and values["interpolation"] == "cubic"


def _mode_amplitude(position: np.ndarray, target: float, omega: float, zeta: float) -> float:
    """Residual amplitude of a mode x'' + 2ζωx' + ω²x = ω²u driven by the held samples ``position`` (ZOH at DT),
    after they end at ``target``: the free response's amplitude, brought back to the instant the samples end
    (× e^{ζω·t}), so two drives of different lengths compare at one instant."""
    a = np.array([[0.0, 1.0], [-omega**2, -2 * zeta * omega]])
    b = np.array([0.0, omega**2])
    big = expm(np.block([[a, b[:, None]], [np.zeros((1, 3))]]) * DT)
    phi, gamma = big[:2, :2], big[:2, 2]
    x = np.zeros(2)
    for u in position:
        x = phi @ x + gamma * u
    e, de = x[0] - target, x[1]
    wd = omega * np.sqrt(1 - zeta**2)
    return float(np.hypot(e, (de + zeta * omega * e) / wd))


@pytest.mark.parametrize("law,options", [("zv", {}), ("zvd", {}), ("ei", {"tolerance": 0.015})])
def test_a_shaped_path_ending_with_an_acceleration_step_leaves_under_2_percent_of_the_unshaped_residual(law, options):
    """A cubic path from rest to rest: at its last point the acceleration steps to 0. At the nominal mode
    the shaped path keeps |F(p)|/F(0) of the unshaped path's residual (ZV, ZVD: ~0; EI: its tolerance V as a
    ratio, ≈ V·e^{ζωT}, so EI is run at tolerance 0.015: at its default 0.05 it keeps 5 % by design)."""
    s = streamer(law, **options)
    s.set_path(VIA)
    shaped = stream(s)
    path = timed_path(VIA.times_s, VIA.positions, VIA.velocities, start=rest())
    unshaped = shape_path(path, [None, None], DT)
    omega = 2 * np.pi * F_HZ
    for j in range(2):
        given = _mode_amplitude(unshaped[:, 0, j], VIA.positions[-1, j], omega, ZETA)
        left = _mode_amplitude(shaped[:, 0, j], VIA.positions[-1, j], omega, ZETA)
        later = (shaped.shape[0] - unshaped.shape[0]) * DT  # the shaped drive ends later: compare at one instant
        assert given > 1e-4  # the step leaves a real residual (a_step/ω² ≈ mm)
        assert left * np.exp(ZETA * omega * later) <= 0.02 * given, (law, j)


@pytest.mark.parametrize("law,text", [("bangbang", "has no filter"), ("sine", "has no filter"),
                                      ("optimal", "has no filter"), ("um_zv", "has negative impulses")])
def test_laws_that_cannot_shape_a_path_are_refused_naming_the_laws_that_can(law, text):
    s = streamer(law)
    with pytest.raises(ValueError) as err:
        s.set_path(VIA)
    assert text in str(err.value) and "'zvd'" in str(err.value) and "'jerk'" in str(err.value)
    assert not s.is_moving


def test_a_point_out_of_stroke_is_refused_naming_it():
    s = streamer("zvd")
    outside = PathPoints(VIA.times_s, VIA.positions * np.array([1.0, 1.0]) + np.array([[0, 0], [0, 0], [0.35, 0], [0, 0]]),
                         VIA.velocities)
    with pytest.raises(ValueError, match=r"timed path refused: point 2 at 1.9 s:") as err:
        s.set_path(outside)
    assert "x" in str(err.value) and not s.is_moving


def test_max_path_deviation_refuses_a_path_shaped_beyond_it():
    s = streamer("zvd")
    s.set_path(VIA)
    deviation = s.motion.metadata["timed_path"]["deviation_joint_space_m"]
    fresh = streamer("zvd")
    with pytest.raises(ValueError, match=r"beyond max_path_deviation .* m \(0 = no limit\)"):
        fresh.set_path(VIA, max_deviation_m=0.5 * deviation)
    assert not fresh.is_moving
    fresh.set_path(VIA, max_deviation_m=2.0 * deviation)
    assert fresh.is_moving


def _assert_continuous(out: np.ndarray) -> None:
    """Consecutive setpoints within the limits and the mean value theorem (1e-6 relative: round-off scale)."""
    p, v, a = out[:, 0], out[:, 1], out[:, 2]
    assert np.abs(v).max() <= V_MAX * (1 + 1e-6) and np.abs(a).max() <= A_MAX * (1 + 1e-6)
    assert np.abs(np.diff(p, axis=0)).max() <= V_MAX * DT * (1 + 1e-6) + 1e-12
    assert np.abs(np.diff(v, axis=0)).max() <= A_MAX * DT * (1 + 1e-6) + 1e-12
    assert p.min() >= -1e-9 and p.max() <= 1.0 + 1e-9


REPLACEMENT = PathPoints(np.array([0.8, 1.6]), np.array([[0.5, 0.4], [0.4, 0.4]]), np.array([[-0.1, 0.0], [0.0, 0.0]]))
ABRUPT = PathPoints(np.array([0.1, 0.3]), np.array([[0.9, 0.9], [0.9, 0.9]]))
"""Positions alone, a tenth of a second to cross most of the stroke: far beyond the limits from any state."""


@pytest.mark.parametrize("law", ["zvd", "jerk"])
@pytest.mark.parametrize("at", [400, 900, 1500, 1750])
def test_a_path_replaced_mid_way_by_a_path_carries_on_from_the_base_state(law, at):
    s = streamer(law)
    s.set_path(VIA)
    before = stream(s, at)
    info = s.set_path(REPLACEMENT)
    assert info.preempted
    after = stream(s)
    out = np.concatenate([before, after])
    _assert_continuous(out)
    np.testing.assert_array_equal(out[-1, 0], REPLACEMENT.positions[-1])


@pytest.mark.parametrize("at", [300, 1000, 1700])
def test_a_point_goal_mid_path_replans_the_path_s_base_without_a_jump(at):
    s = streamer("zvd")
    s.set_path(VIA)
    before = stream(s, at)
    s.set_goal([0.9, 0.1])
    after = stream(s)
    out = np.concatenate([before, after])
    _assert_continuous(out)
    np.testing.assert_array_equal(out[-1, 0], [0.9, 0.1])


def test_a_path_mid_move_replaces_a_point_move_from_its_base_state():
    s = streamer("zvd")
    s.set_goal([0.8, 0.5])
    before = stream(s, 250)
    s.set_path(REPLACEMENT)
    after = stream(s)
    out = np.concatenate([before, after])
    _assert_continuous(out)
    np.testing.assert_array_equal(out[-1, 0], REPLACEMENT.positions[-1])


def test_the_safe_stream_passes_a_path_unchanged():
    s = streamer("zvd")
    gate = SafeStream(s, s.envelope)
    s.set_path(VIA)
    out = []
    while s.is_moving:
        out.append(np.stack(gate.step()))
    assert gate.trips_total == 0
    fresh = streamer("zvd")
    fresh.set_path(VIA)
    np.testing.assert_array_equal(np.array(out), stream(fresh))


def test_a_replacement_past_the_limits_is_refused_and_the_path_in_progress_runs_on():
    s, twin = streamer("zvd"), streamer("zvd")
    s.set_path(VIA)
    twin.set_path(VIA)
    before = stream(s, 800)
    with pytest.raises(ValueError, match=r"timed path refused: point 0 at 0.1 s: .*beyond max_velocity"):
        s.set_path(ABRUPT)
    np.testing.assert_array_equal(np.concatenate([before, stream(s)]), stream(twin))


def replaced_base(t_p: float):
    """JTC's interpolation (``jtc_interpolate``) of VIA up to t_p, then of REPLACEMENT from VIA's state at t_p
    (JTC replacing a trajectory from the state it commands): t -> (n, 3, J) p, v, a."""
    from flexaxis_planner.outputs.jtc import TrajectoryPoints, jtc_interpolate

    zero = np.zeros(2)
    first = TrajectoryPoints(VIA.times_s, VIA.positions, VIA.velocities, np.zeros_like(VIA.positions))
    second = TrajectoryPoints(REPLACEMENT.times_s, REPLACEMENT.positions, REPLACEMENT.velocities,
                              np.zeros_like(REPLACEMENT.positions))
    state = [x[0] for x in jtc_interpolate(first, np.array([t_p]), interpolation="cubic", before=(0.0, zero, zero, zero))]

    def base(t: np.ndarray) -> np.ndarray:
        early = np.stack(jtc_interpolate(first, t, interpolation="cubic", before=(0.0, zero, zero, zero)), axis=1)
        late = np.stack(jtc_interpolate(second, t - t_p, interpolation="cubic", before=(0.0, *state)), axis=1)
        return np.where((t < t_p)[:, None, None], early, late)

    return base


@pytest.mark.parametrize("at", [700, 1600])
def test_a_replacement_is_the_old_path_then_the_new_one_from_the_old_base_s_state_through_the_filter(at):
    """Independent twin: JTC's interpolation (``jtc_interpolate``) of the first path up to the replacement
    instant t_p, of the second from the first's state at t_p (JTC replacing a trajectory from the state it
    commands), and ZVD's impulses summed over that base by hand."""
    s = streamer("zvd")
    s.set_path(VIA)
    before = stream(s, at)
    s.set_path(REPLACEMENT)
    out = np.concatenate([before, stream(s)])
    t_p = at * DT
    base = replaced_base(t_p)

    zvd = make_shaper("zvd", F_HZ, ZETA)
    t = np.arange(out.shape[0]) * DT
    twin = sum(amp * base(t - at_s) for amp, at_s in zip(zvd.amplitudes, zvd.times))
    # cubic pieces of O(1) values, two evaluations: round-off ~1e-15
    np.testing.assert_allclose(out[:, :2], twin[:, :2], rtol=0, atol=1e-12)
    # the acceleration steps at the points: a sample that falls on one (to round-off) takes either side
    knots = np.concatenate([VIA.times_s[VIA.times_s < t_p], [t_p], t_p + REPLACEMENT.times_s])
    on_knot = np.zeros(t.size, dtype=bool)
    for at_s in zvd.times:
        on_knot |= np.min(np.abs((t - at_s)[:, None] - knots[None, :]), axis=1) < 1e-9
    assert on_knot.sum() < 10
    np.testing.assert_allclose(out[~on_knot, 2], twin[~on_knot, 2], rtol=0, atol=1e-12)


def test_a_refused_path_at_the_tick_a_move_begins_leaves_that_move_running():
    s, twin = streamer("zvd"), streamer("zvd")
    s.set_goal([0.6, 0.3])
    twin.set_goal([0.6, 0.3])
    with pytest.raises(ValueError, match="timed path refused"):
        s.set_path(ABRUPT)  # nothing of the move was output yet
    np.testing.assert_array_equal(stream(s), stream(twin))


def test_the_joint_trajectory_output_carries_the_shaped_path_at_its_rate():
    """What the node sends a trajectory controller for a path (``trajectory_points`` of its motion, 100 Hz):
    every point is the shaped path's sample at that instant, the last one the path's end at rest."""
    from flexaxis_planner.outputs.jtc import trajectory_points

    s = streamer("zvd")
    s.set_path(VIA)
    points = trajectory_points(s.motion, 100.0)
    offline = stream(s)
    every = np.rint(points.times[:-1] / DT).astype(int)  # 10 ms: every tenth servo sample
    np.testing.assert_allclose(points.positions[:-1], offline[every, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(points.velocities[:-1], offline[every, 1], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(points.positions[-1], VIA.positions[-1])
    assert np.all(points.velocities[-1] == 0.0)


def zvd_mean_delay(frequency_hz: float) -> float:
    """Singer and Seering's ZVD, impulses (1, 2K, K²)/(1+K)² at 0, T_d/2, T_d: its mean delay T_d·K/(1+K)."""
    k = np.exp(-ZETA * np.pi / np.sqrt(1 - ZETA**2))
    return float(k / (1 + k) / (frequency_hz * np.sqrt(1 - ZETA**2)))


def test_joints_tuned_to_their_own_modes_shape_the_path_with_their_own_filters():
    """Each joint through its own ZVD, the 14 Hz joint's base later by the difference of the two mean delays, so
    both lag the path by the 9.8 Hz ZVD's: the path keeps its geometry (the joint-space deviation is against that
    one delay, and the via points are passed within it)."""
    s = streamer("zvd", frequency_hz=[9.8, 14.0])
    s.set_path(VIA)
    values = s.motion.metadata["timed_path"]
    out = stream(s)
    path = timed_path(VIA.times_s, VIA.positions, VIA.velocities, start=rest())
    common = zvd_mean_delay(9.8)
    offline = shape_path(path, [make_shaper("zvd", 9.8, ZETA), make_shaper("zvd", 14.0, ZETA)], DT,
                         [0.0, common - zvd_mean_delay(14.0)])
    assert out.shape == offline.shape  # until the longer filter (9.8 Hz) has ended: the shorter one, shifted, first
    # one filter per joint, the same knots shifted by an exact difference: O(1) values, round-off ~1e-15
    np.testing.assert_allclose(out, offline, rtol=0, atol=1e-12)
    assert values["mean_delay_s"] == pytest.approx([common, common], rel=1e-12)
    error = out[:, 0] - path.at(np.arange(out.shape[0]) * DT - common)[:, 0]
    assert values["deviation_joint_space_m"] == pytest.approx(np.linalg.norm(error, axis=1).max(), abs=1e-12)
    assert max(values["points_passed_m"]) <= values["deviation_joint_space_m"]
    s = streamer("zvd", frequency_hz=[9.8, 14.0])
    s.set_path(VIA)
    before = stream(s, 1000)
    s.set_goal([0.2, 0.9])  # a point goal mid-path: the joints' own filters kept, both finish together
    after = stream(s)
    _assert_continuous(np.concatenate([before, after]))
    np.testing.assert_array_equal(after[-1, 0], [0.2, 0.9])


@pytest.mark.parametrize("at", [700, 1600])
def test_a_replacement_with_joints_of_their_own_modes_is_the_replaced_base_delayed_per_joint(at):
    """Joints tuned to 9.8 and 14 Hz: each joint's output is the JTC replacement of the previous test (the first
    path to t_p, the second from its state there) delayed by that joint's alignment (0 and the difference of the
    two ZVD mean delays, written out), through its own textbook ZVD; continuous, within the limits, at rest on
    the second path's end."""
    s = streamer("zvd", frequency_hz=[9.8, 14.0])
    s.set_path(VIA)
    before = stream(s, at)
    s.set_path(REPLACEMENT)
    out = np.concatenate([before, stream(s)])
    _assert_continuous(out)
    np.testing.assert_array_equal(out[-1, 0], REPLACEMENT.positions[-1])
    t_p = at * DT
    base = replaced_base(t_p)

    t = np.arange(out.shape[0]) * DT
    for j, (f_hz, tau) in enumerate(((9.8, 0.0), (14.0, zvd_mean_delay(9.8) - zvd_mean_delay(14.0)))):
        zvd = make_shaper("zvd", f_hz, ZETA)
        twin = sum(amp * base(t - tau - at_s)[:, 0, j] for amp, at_s in zip(zvd.amplitudes, zvd.times))
        # cubic pieces of O(1) values, two evaluations: round-off ~1e-15
        np.testing.assert_allclose(out[:, 0, j], twin, rtol=0, atol=1e-12)
