"""Eq. (1) simulated exactly and its residual as a projection: the one reference of the planner and study tests.

Eq. (1) is written as a state space in physical coordinates (motor lag q, load position x,
scaled load rate), discretised exactly for the samples joined linearly (first-order hold) or
held (zero-order hold, as a drive holds each setpoint for one servo period), and only the
oscillatory mode's own modal coordinate is run, a first-order complex recursion. The residual
is that coordinate's distance from its rest value once the reference stops: a projection of
the exact discrete state onto the mode, with no transfer-function round trip and no fit. It
shares no code with flexaxis_planner or flexaxis_sim.

Round-off: each step of the recursion rounds at eps·|z| (z ~ the move's distance D), so the
state after N steps carries about sqrt(N)·eps·D, and the rest value's 1 − e^{λΔt} carries
eps/|λΔt| relative (4e-14 at 9.8 Hz and 0.1 ms): about 1e-13 of the move in all. The former
references (tf2ss → cont2discrete → zpk2sos → sosfilt, or a companion-form dlsim, and a fit)
left 1e-8 of it: the z-domain polynomials of a near-identity discrete system cancel to
(ωΔt)³ ≈ 2e-7, and their round-off varied with the platform.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import linalg, signal


def eq1_state_space(frequency_hz: float, damping_ratio: float, kv: float | None = None,
                    kfv: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C) of eq. (1), x/x_ref = (k_fv s/k_v + 1)/(s/k_v + 1) · (2ζs/ω + 1)/(s²/ω² + 2ζs/ω + 1).

    Motor y = k_fv·u + q with q' = −k_v q + k_v (1 − k_fv) u (kv=None: y = u, the bare mode);
    load x' = ω r + 2ζω y, r' = ω (y − x) − 2ζ x' (r = (x' − 2ζω y)/ω, so no derivative of y
    enters). Every entry is of the order of ω or k_v: the realisation is well scaled.
    """
    w = 2.0 * math.pi * frequency_hz
    z = damping_ratio
    # load block: states (x, r), input y
    a_load = np.array([[0.0, w], [-w, -2.0 * z * w]])
    b_load = np.array([2.0 * z * w, w * (1.0 - 4.0 * z * z)])
    if kv is None:
        return a_load, b_load[:, None], np.array([[1.0, 0.0]])
    a = np.zeros((3, 3))
    a[0, 0] = -kv
    a[1:, 0] = b_load          # y's q part drives the load
    a[1:, 1:] = a_load
    b = np.concatenate([[kv * (1.0 - kfv)], kfv * b_load])[:, None]
    return a, b, np.array([[0.0, 1.0, 0.0]])


def mode_coordinate(position: np.ndarray, dt: float, frequency_hz: float, damping_ratio: float,
                    kv: float | None = None, kfv: float = 0.0, hold: str = "foh") -> tuple[complex, complex, complex]:
    """(λ, z_N − z*, c): the mode's pole, its modal coordinate's offset from rest at the last sample, its output gain.

    ``position`` is sampled at k·dt, linear between samples (``hold="foh"``) or each held for one
    period (``"zoh"``), and at rest on its last value from the last sample on (the system starts
    at rest on position[0]). The load's oscillation after the last sample is 2·Re(c·(z_N − z*)·e^{λτ}).
    """
    a, b, c_out = eq1_state_space(frequency_hz, damping_ratio, kv, kfv)
    poles, vectors = np.linalg.eig(a)
    k = int(np.argmax(poles.imag))        # the pair's upper pole
    lam = complex(poles[k])
    left = np.linalg.inv(vectors)[k]       # row k of V⁻¹: the projection onto the mode
    g = complex(left @ b[:, 0])            # z' = λ z + g u
    c = complex(c_out[0] @ vectors[:, k])  # x's part of the mode
    # exact first-order hold over one step: [e^{λh}, φ1, φ2] from the exponential of an augmented matrix
    row = linalg.expm(np.array([[lam * dt, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]], dtype=complex))[0]
    e, phi1, phi2 = row
    u = np.asarray(position, dtype=float) - float(position[0])
    if hold == "foh":
        drive = g * dt * ((phi1 - phi2) * u[:-1] + phi2 * u[1:])   # z_{k+1} = e z_k + drive_k
    elif hold == "zoh":
        drive = g * dt * phi1 * u[:-1]
    else:
        raise ValueError(f"hold must be 'foh' or 'zoh', got {hold!r}")
    z_n = signal.lfilter([1.0], [1.0, -e], drive)[-1] if drive.size else 0.0
    rest = -g * u[-1] / lam                # the coordinate at rest on the last value
    return lam, complex(z_n - rest), c


def mode_residual(position: np.ndarray, dt: float, t_ref: float, frequency_hz: float, damping_ratio: float,
                  kv: float | None = None, kfv: float = 0.0, hold: str = "foh") -> float:
    """Amplitude (m) of the load's free oscillation e^{−σ(t − t_ref)} cos(ω_d t + φ) once ``position`` stops,
    at t = ``t_ref``; ``position`` ends on its first sample at rest."""
    lam, offset, c = mode_coordinate(position, dt, frequency_hz, damping_ratio, kv, kfv, hold)
    t_last = (np.asarray(position).shape[0] - 1) * dt
    return float(2.0 * abs(c * offset) * math.exp(lam.real * (t_ref - t_last)))
