"""Nominal parameters of the paper's X axis, shared by the plant, the nodes and the demo."""

from __future__ import annotations

from dataclasses import dataclass

DEFAULT_SERVO_PERIOD_S = 1.0e-3
"""Servo period of the axis node (1 kHz)."""


@dataclass(frozen=True)
class AxisParameters:
    """What the planner and the monitor assume about the axis (paper, section 3.1).

    frequency_hz, damping_ratio: the closed-loop mode (9.8 Hz, 0.0132).
    kv: position-loop gain in 1/s (paper: k_p = 14 s^-1). kfv: velocity
    feedforward fraction (1 = full feedforward, as CNC drives run).
    max_velocity in m/s (120 m/min), max_acceleration in m/s^2, the X stroke in m
    (1000 mm), and the servo period in s.
    """

    frequency_hz: float = 9.8
    damping_ratio: float = 0.0132
    kv: float = 14.0
    kfv: float = 1.0
    max_velocity: float = 2.0
    max_acceleration: float = 4.0
    stroke_min_m: float = 0.0
    stroke_max_m: float = 1.0
    servo_period_s: float = DEFAULT_SERVO_PERIOD_S
