"""Structural modes of the load: the tool rides on the drive's load through lightly damped modes.

A joint's first mode is the drive train's (the two-mass axis's closed-loop mode, or eq. (1)'s); every
further mode of its description (``modes.<joint>.*``) is a structural mode of the load with frequency
f_i, damping ratio zeta_i and participation p_i. The drive's load position y_d moves the structure's
base; mode i follows it as eq. (1)'s second factor does,

    q_i / y_d = (1 + (2 zeta_i / omega_i) s) / (1 + (2 zeta_i / omega_i) s + s^2 / omega_i^2),

and the tool, where the load is measured, is at

    y = y_d + sum_i p_i (q_i - y_d),

p_i the fraction of the tool's motion carried by mode i (in [0, 1], summing to at most 1; y = y_d at
rest). The structure's modal mass is taken small against the load's: it does not load the drive, so
the drive's mode, its loop and the motor encoder are those of the joint without structure, and every
structural pole is exactly -zeta_i omega_i +- j omega_i sqrt(1 - zeta_i^2). They do not move along the
stroke, nor with the axis node's ``stiffness_scale`` (the transmission's).

Realisation of mode i (states r_i, r_i', as :class:`~flexaxis_sim.plant.reduced.ReducedModel`'s):
r_i'' = -2 zeta_i omega_i r_i' - omega_i^2 r_i + omega_i^2 y_d, q_i = r_i + (2 zeta_i / omega_i) r_i'.
The states follow the drive's: A = [[A_d, 0], [E C_load, A_s]], B = [B_d; 0], one continuous model
discretised exactly (ZOH) like any other. At rest at p: r_i = p, r_i' = 0.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from flexaxis_msgs_py.checks import require_damping, require_frequency, require_in_range
from flexaxis_msgs_py.mode_description import JointModes

__all__ = ["StructuralMode", "check_structure", "append_structure", "structure_rest_state", "structural_modes_of"]


@dataclass(frozen=True)
class StructuralMode:
    """One structural mode of the load: frequency_hz, damping_ratio and participation (fraction of the tool's motion)."""

    frequency_hz: float
    damping_ratio: float
    participation: float

    def __post_init__(self) -> None:
        require_frequency("structural mode frequency_hz", self.frequency_hz)
        require_damping("structural mode damping_ratio", self.damping_ratio)
        require_in_range("structural mode participation", self.participation, 0.0, 1.0)


def check_structure(modes: Sequence[StructuralMode | tuple[float, float, float]]) -> tuple[StructuralMode, ...]:
    """The modes as :class:`StructuralMode` (tuples (frequency_hz, damping_ratio, participation) accepted);
    ValueError when a value is out of range or the participations sum to more than 1."""
    out = tuple(m if isinstance(m, StructuralMode) else StructuralMode(*map(float, m)) for m in modes)
    total = math.fsum(m.participation for m in out)
    if total > 1.0 + 1e-12:
        raise ValueError(f"structural mode participations must sum to at most 1, got {total:g}")
    return out


def append_structure(a: np.ndarray, b: np.ndarray, motor_row: np.ndarray, load_row: np.ndarray,
                     modes: Sequence[StructuralMode]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C) of the drive (a, b; outputs ``motor_row``, ``load_row``) with the structure's states appended.

    C's rows are [motor, tool]; the motor row does not see the structure (module docstring).
    """
    n, m = a.shape[0], len(modes)
    size = n + 2 * m
    a_out = np.zeros((size, size))
    a_out[:n, :n] = a
    b_out = np.zeros((size, b.shape[1]))
    b_out[:n] = b
    c_out = np.zeros((2, size))
    c_out[0, :n] = motor_row
    c_out[1, :n] = load_row * (1.0 - math.fsum(mode.participation for mode in modes))
    for i, mode in enumerate(modes):
        omega = 2.0 * math.pi * mode.frequency_hz
        r = n + 2 * i
        a_out[r, r + 1] = 1.0
        a_out[r + 1, :n] = omega**2 * load_row
        a_out[r + 1, r] = -(omega**2)
        a_out[r + 1, r + 1] = -2.0 * mode.damping_ratio * omega
        c_out[1, r] = mode.participation
        c_out[1, r + 1] = mode.participation * 2.0 * mode.damping_ratio / omega
    return a_out, b_out, c_out


def structure_rest_state(position: np.ndarray, modes: Sequence[StructuralMode]) -> np.ndarray:
    """The structure's states (..., 2 m) at rest at ``position`` (...): r_i = position, r_i' = 0."""
    position = np.asarray(position, dtype=float)
    zero = np.zeros_like(position)
    return np.stack([v for _ in modes for v in (position, zero)], axis=-1) if modes else np.zeros(position.shape + (0,))


def structural_modes_of(modes: JointModes) -> tuple[tuple[float, float, float], ...]:
    """The structural modes of a joint's description: every mode after the first, with its participation."""
    return tuple((f, z, p) for (f, z), p in zip(modes.modes[1:], modes.participation))
