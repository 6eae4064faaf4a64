"""Property tests: for random models and references, streaming equals batch bit for bit,
and the reduced model equals python-control's ZOH simulation."""

from __future__ import annotations

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flexaxis_sim.plant import ReducedModel, TwoMassAxis

finite = st.floats(-1.0, 1.0, allow_nan=False)


@pytest.mark.filterwarnings("ignore:Badly conditioned filter coefficients")  # tf2ss with kfv ~ 0
@settings(max_examples=25, deadline=None)
@given(
    frequency_hz=st.floats(1.0, 40.0),
    damping_ratio=st.floats(0.0, 0.9),
    kv=st.floats(2.0, 80.0),
    kfv=st.floats(0.0, 1.2),
    samples=st.lists(finite, min_size=2, max_size=40),
    dt=st.sampled_from([1e-3, 5e-4, 1e-4]),
)
def test_reduced_model_stream_equals_batch_equals_python_control(frequency_hz, damping_ratio, kv, kfv, samples, dt):
    model = ReducedModel(frequency_hz, damping_ratio, kv, kfv)
    reference = np.repeat(np.array(samples), 25)  # piecewise-constant setpoints, 25 periods each
    batch = model.simulate(reference, dt, initial_position=0.0)
    stepper = model.stepper(dt, initial_position=0.0)
    assert np.array_equal([stepper.step(p).motor_position for p in reference], batch)
    w = 2 * np.pi * frequency_hz
    tf = control.tf([kfv / kv, 1], [1 / kv, 1]) * control.tf([2 * damping_ratio / w, 1], [1 / w**2, 2 * damping_ratio / w, 1])
    t = np.arange(reference.size) * dt
    theirs = control.forced_response(control.c2d(control.ss(tf), dt, "zoh"), t, reference).outputs
    np.testing.assert_allclose(batch, theirs, rtol=0, atol=1e-9)


@settings(max_examples=15, deadline=None)
@given(
    scale=st.floats(0.5, 1.5),
    kfv=st.floats(0.0, 1.0),
    kfa=st.floats(0.0, 1.0),
    samples=st.lists(finite, min_size=2, max_size=20),
    with_velocity=st.booleans(),
)
def test_two_mass_stream_equals_batch(scale, kfv, kfa, samples, with_velocity):
    axis = TwoMassAxis(stiffness_scale=scale, kfv=kfv, kfa=kfa)
    position = np.repeat(np.array(samples), 20)
    velocity = np.gradient(position, 1e-3) if with_velocity else None

    class Reference:
        pass

    reference = Reference()
    reference.position, reference.velocity = position, velocity
    batch = axis.simulate_outputs(reference, 1e-3, initial_position=0.0)
    stepper = axis.stepper(1e-3, initial_position=0.0)
    vs = velocity if with_velocity else [None] * position.size
    streamed = [stepper.step(p, v) for p, v in zip(position, vs)]
    assert np.array_equal([s.motor_position for s in streamed], batch.motor_position)
    assert np.array_equal([s.load_position for s in streamed], batch.load_position)
