"""flexaxis_planner: vibration-free moves of flexible axes.

Every law is a base profile convolved with a filter: ``plan(law, start, target, limits,
mode, dt)`` sizes the base (bang-bang, Ruckig's jerk-limited profile, or a smooth law),
convolves it with the law's filter (an input shaper, the box of the jerk law, the damped
box) and samples the result exactly at servo rate (a ``Trajectory``); ``build_motion``
gives the continuous ``Motion`` behind it. ``SetpointStreamer`` streams a law tick by tick
and preempts it without jumps; ``StreamingFilter`` shapes any setpoint stream online.

Sub-packages and modules: ``bases`` (the profiles), ``filters`` (the Filter type, shapers,
boxes, cascades, the FIR), ``laws``, ``streamer``, ``machine`` (``Limits``, ``Mode``),
``theory`` (the paper's closed forms), ``tuning`` (robustness and law selection), and
``ros`` (the planner node: the only part that imports rclpy, not imported here).
"""

from flexaxis_planner.filters import SHAPER_NAMES, StreamingFilter, make_shaper, residual_ratio
from flexaxis_planner.laws import LAW_NAMES, Motion, Trajectory, build_motion, plan
from flexaxis_planner.machine import Limits, Mode
from flexaxis_planner.streamer import SetpointStreamer

__all__ = [
    "plan",
    "Trajectory",
    "Motion",
    "build_motion",
    "LAW_NAMES",
    "Limits",
    "Mode",
    "make_shaper",
    "SHAPER_NAMES",
    "residual_ratio",
    "SetpointStreamer",
    "StreamingFilter",
]
