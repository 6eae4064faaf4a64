"""MoveTracker: cutting streams into moves, in any arrival order, with losses counted."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from flexaxis_msgs_py.convert import EncoderSample, Setpoint
from flexaxis_msgs_py.moves import MoveStart
from flexaxis_sim.measure.identification import identify_mode
from flexaxis_sim.measure.move_tracker import MoveTracker, measure_move
from flexaxis_sim.plant import ReducedModel

PERIOD_NS = 1_000_000
T0 = 5_000_000_000


def synthetic_move(duration_s=0.6, settle_s=0.8, distance=0.2):
    """A smooth reference (min-jerk) through the reduced model: samples and the move event."""
    n = round((duration_s + settle_s) / 1e-3) + 1
    t = np.arange(n) * 1e-3
    s = np.clip(t / duration_s, 0, 1)
    reference = distance * (10 * s**3 - 15 * s**4 + 6 * s**5)
    measured = ReducedModel(9.8, 0.0132, 14.0, 1.0).simulate(reference, 1e-3)
    move = MoveStart(1, "minjerk", T0, duration_s, ("x",), np.array([distance]), frequency_hz=9.8, damping_ratio=0.0132)
    return t, reference, measured, move


def feed(tracker, t, reference, measured, drop=()):
    results = []
    for kind, k in [("sp", k) for k in range(t.size)] + [("ms", k) for k in range(t.size)]:
        stamp = T0 + k * PERIOD_NS
        if kind == "sp" and k not in drop:
            results += tracker.add_setpoint(Setpoint(stamp, ("x",), np.array([reference[k]]), np.zeros(1), np.zeros(1)))
        elif kind == "ms":
            results += tracker.add_encoder(EncoderSample(stamp, ("x",), np.array([measured[k]])))
    return results


@pytest.mark.parametrize("order", ["in_order", "shuffled"])
def test_window_metrics_equal_the_direct_measurement(order):
    t, reference, measured, move = synthetic_move()
    tracker = MoveTracker(PERIOD_NS, settle_s=0.8)
    # The event arrives after the first 50 samples: they come from the backlog.
    for k in range(50):
        tracker.add_setpoint(Setpoint(T0 + k * PERIOD_NS, ("x",), np.array([reference[k]]), np.zeros(1), np.zeros(1)))
        tracker.add_encoder(EncoderSample(T0 + k * PERIOD_NS, ("x",), np.array([measured[k]])))
    results = tracker.start(move)
    rest = range(50, t.size)
    events = [("sp", k) for k in rest] + [("ms", k) for k in rest]
    if order == "shuffled":
        # Each subscription delivers in order, but the two interleave in no fixed order (up to 0.1 s apart).
        jitter = random.Random(2)
        keys = {kind: sorted(k + jitter.uniform(0, 100) for k in rest) for kind in ("sp", "ms")}
        events.sort(key=lambda e: keys[e[0]][e[1] - rest.start])
    for kind, k in events:
        stamp = T0 + k * PERIOD_NS
        if kind == "sp":
            results += tracker.add_setpoint(Setpoint(stamp, ("x",), np.array([reference[k]]), np.zeros(1), np.zeros(1)))
        else:
            results += tracker.add_encoder(EncoderSample(stamp, ("x",), np.array([measured[k]])))
    (result,) = results
    direct = measure_move(t, reference, measured, move, 0, 2e-4)
    assert result.values["lost_setpoints"] == 0 and result.values["lost_encoder"] == 0
    for key, value in direct.items():
        got = result.values[key]
        assert math.isclose(got, value, rel_tol=1e-9, abs_tol=1e-12) or (math.isnan(value) and math.isnan(got)), key
    assert result.values["residual_vibration_m"] > 0


def test_lost_samples_are_counted_and_preemption_is_flagged():
    t, reference, measured, move = synthetic_move()
    tracker = MoveTracker(PERIOD_NS, settle_s=0.8)
    tracker.start(move)
    feed(tracker, t[:300], reference[:300], measured[:300], drop={10, 11, 200})
    second = MoveStart(2, "zv", T0 + 300 * PERIOD_NS, 0.5, ("x",), np.array([0.0]))
    (preempted,) = tracker.start(second)
    assert preempted.values["preempted"] is True
    # Expected up to the preemption, not over the whole window: only the three dropped are lost.
    assert preempted.values["lost_setpoints"] == 3
    assert preempted.values["lost_encoder"] == 0
    assert tracker.open_move == second
    (last,) = tracker.finish()
    assert last.move.move_id == 2 and last.values["settled"] is False


def test_a_report_names_lost_samples_as_the_reason_apart_from_settling():
    t, reference, measured, move = synthetic_move()
    complete = MoveTracker(PERIOD_NS, settle_s=0.8)
    complete.start(move)
    (whole,) = feed(complete, t, reference, measured)
    assert whole.to_report().level == "ok" and "lost" not in whole.to_report().message
    lossy = MoveTracker(PERIOD_NS, settle_s=0.8)
    lossy.start(move)
    (cut,) = feed(lossy, t, reference, measured, drop=set(range(400, 1400)))
    report = cut.to_report()
    assert report.level == "warn"
    assert "1000 setpoint(s) and 0 measurement(s) of the window lost" in report.message
    assert "not settled" not in report.message  # the loss is the reason, not the axis


def test_bad_tracker_settings_name_the_parameter():
    with pytest.raises(ValueError, match="period_ns"):
        MoveTracker(0)
    with pytest.raises(ValueError, match="settle_s"):
        MoveTracker(PERIOD_NS, settle_s=math.nan)
    with pytest.raises(ValueError, match="band_m"):
        MoveTracker(PERIOD_NS, band_m=-1.0)


def test_a_cancelled_mode_falls_back_to_the_planners_mode():
    """Nothing but noise after T_f: no mode is reported, and the residual is read at the tuned mode."""
    t, reference, _, move = synthetic_move()
    noise = np.random.default_rng(3).normal(0.0, 1e-9, t.size)
    values = measure_move(t, reference, reference + noise, move, 0, 2e-4, kv=14.0)
    assert math.isnan(values["identified_frequency_hz"]) and math.isnan(values["identified_damping_ratio"])
    assert math.isnan(values["identified_frequency_std_hz"]) and math.isnan(values["identified_damping_std"])
    assert 0.0 <= values["residual_vibration_m"] < 1e-8


def test_the_report_carries_the_identifications_uncertainty():
    """The std of frequency and damping is the spread over sub-windows of the same free response."""
    t, reference, measured, move = synthetic_move()
    tracker = MoveTracker(PERIOD_NS, settle_s=0.8)
    tracker.start(move)
    (result,) = feed(tracker, t, reference, measured)
    values = result.to_report().values
    after = t >= move.duration_s
    direct = identify_mode(t[after] - t[after][0], reference[after] - measured[after])
    assert values["identified_frequency_hz"] == pytest.approx(9.8, rel=1e-4)
    assert values["identified_frequency_std_hz"] == pytest.approx(direct.frequency_std_hz, rel=1e-6)
    assert values["identified_damping_std"] == pytest.approx(direct.damping_std, rel=1e-6)
    assert 0 < values["identified_frequency_std_hz"] < 1e-3 * 9.8


@pytest.mark.parametrize("pacing", ["realtime", "lockstep"])
def test_setpoints_far_ahead_close_the_window_early_only_in_realtime(pacing):
    """Lockstep loses nothing: setpoints 3 s past the window's end (the planner free-running, the axis
    starved) do not close the window before the measurements arrive; realtime gives up on them."""
    from flexaxis_sim.measure.move_tracker import late_grace_for

    t, reference, measured, move = synthetic_move()
    tracker = MoveTracker(PERIOD_NS, settle_s=0.8, late_grace_ns=late_grace_for(pacing))
    tracker.start(move)
    results = []
    for k in range(t.size + 3000):  # the setpoint stream goes on, holding the target
        value = reference[min(k, t.size - 1)]
        results += tracker.add_setpoint(Setpoint(T0 + k * PERIOD_NS, ("x",), np.array([value]), np.zeros(1), np.zeros(1)))
    if pacing == "realtime":
        (early,) = results
        assert early.values["lost_encoder"] == t.size  # reported without its measurements
        return
    assert results == []  # still waiting for the measurements
    for k in range(t.size):
        results += tracker.add_encoder(EncoderSample(T0 + k * PERIOD_NS, ("x",), np.array([measured[k]])))
    (result,) = results
    assert result.values["lost_encoder"] == 0 and result.values["lost_setpoints"] == 0
    direct = measure_move(t, reference, measured, move, 0, 2e-4)
    assert result.values["residual_vibration_m"] == pytest.approx(direct["residual_vibration_m"], rel=1e-9)
