"""The paper's move (section 3.1) on eq. (1), and the sweep grids of the study.

The move: 900 mm on X at 2 m/s and 4 m/s², a mode of 9.8 Hz with ζ = 0.0132 and a
position gain k_v = 14 1/s. The paper does not give the velocity feedforward k_fv;
the study runs k_fv = 1 (full feedforward, as ``AxisParameters`` assumes), which makes
eq. (1)'s servo factor L(s) = (1 + k_fv s/k_v)/(1 + s/k_v) equal to 1, and repeats
the cycle times with k_fv = 0 (pure proportional loop).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from flexaxis_msgs_py.checks import require_damping, require_nonnegative, require_positive
from flexaxis_planner.machine import Limits, Mode
from flexaxis_sim.plant.nominal import AxisParameters
from flexaxis_sim.plant.reduced import ReducedModel

_AXIS = AxisParameters()  # the paper's axis, defined once

__all__ = ["Scenario", "StudyGrid", "paper_scenario"]


@dataclass(frozen=True)
class Scenario:
    """One rest-to-rest move of ``distance_m`` on eq. (1), sampled every ``dt`` s.

    ``band_m`` is the settling band of the cycle time (0.2 mm); ``tail_s`` is how long
    the simulation runs after the longest reference of a batch has stopped.
    """

    distance_m: float = 0.9
    max_velocity: float = _AXIS.max_velocity
    max_acceleration: float = _AXIS.max_acceleration
    frequency_hz: float = _AXIS.frequency_hz
    damping_ratio: float = _AXIS.damping_ratio
    kv: float = _AXIS.kv
    kfv: float = _AXIS.kfv
    dt: float = _AXIS.servo_period_s
    band_m: float = 2.0e-4
    tail_s: float = 6.0

    def __post_init__(self) -> None:
        for name in ("distance_m", "max_velocity", "max_acceleration", "frequency_hz", "kv", "dt", "band_m", "tail_s"):
            object.__setattr__(self, name, require_positive(name, getattr(self, name)))
        object.__setattr__(self, "damping_ratio", require_damping("damping_ratio", self.damping_ratio))
        object.__setattr__(self, "kfv", require_nonnegative("kfv", self.kfv))
        if self.dt * self.frequency_hz > 0.05:
            raise ValueError(f"dt must be at most 1/20 of the mode period ({0.05 / self.frequency_hz:g} s), got {self.dt}")

    @property
    def limits(self) -> Limits:
        return Limits(self.max_velocity, self.max_acceleration)

    @property
    def mode(self) -> Mode:
        return Mode(self.frequency_hz, self.damping_ratio)

    @property
    def omega(self) -> float:
        return 2.0 * math.pi * self.frequency_hz

    def design_mode(self, frequency_hz: float | None = None) -> Mode:
        """The mode a filter is designed for: ``frequency_hz`` (default the true one) with the true ζ."""
        return Mode(self.frequency_hz if frequency_hz is None else frequency_hz, self.damping_ratio)

    def plant(self, frequency_hz: float | None = None, *, damping_ratio: float | None = None,
              kfv: float | None = None) -> ReducedModel:
        """Eq. (1) with this scenario's gains; the mode and k_fv may be overridden."""
        return ReducedModel(self.frequency_hz if frequency_hz is None else frequency_hz,
                            self.damping_ratio if damping_ratio is None else damping_ratio,
                            self.kv, self.kfv if kfv is None else kfv)

    def with_kfv(self, kfv: float) -> "Scenario":
        return replace(self, kfv=kfv)

    def as_dict(self) -> dict[str, float]:
        return {name: getattr(self, name) for name in self.__dataclass_fields__}


def paper_scenario(axis: AxisParameters | None = None, distance_m: float = 0.9) -> Scenario:
    """The paper's move on the nominal axis (``AxisParameters``)."""
    p = axis or AxisParameters()
    return Scenario(distance_m, p.max_velocity, p.max_acceleration, p.frequency_hz, p.damping_ratio, p.kv, p.kfv,
                    p.servo_period_s)


def _grid(low: float, high: float, count: int, keep: tuple[float, ...] = ()) -> np.ndarray:
    """``count`` evenly spaced values in [low, high] plus the ``keep`` values inside it."""
    values = np.concatenate([np.linspace(low, high, count), [k for k in keep if low <= k <= high]])
    return np.unique(np.round(values, 12))


@dataclass(frozen=True)
class StudyGrid:
    """Sweep resolutions: simulation points (markers) and theory points (lines)."""

    a_points: int = 77
    shaper_a_points: int = 41
    period_points: int = 81
    band_points: int = 61
    tau_points: int = 56
    two_mass_a_points: int = 13
    theory_points: int = 801
    band_half_widths: tuple[float, ...] = (0.05, 0.10, 0.20, 0.30)
    key_a: tuple[float, ...] = field(default=(1.0 / 3.0, 0.5, 1.0, 2.0, 3.0))

    @classmethod
    def quick(cls) -> "StudyGrid":
        """A coarse grid for tests: every figure and claim, a fraction of the points."""
        return cls(a_points=12, shaper_a_points=9, period_points=15, band_points=31, tau_points=12,
                   two_mass_a_points=5, theory_points=201)

    # Ranges of the sweeps -------------------------------------------------------------
    A_RANGE = (0.2, 4.0)  # a = ω_design/ω (jerk: ω_j = 2π/T_j)
    SHAPER_A_RANGE = (0.5, 1.5)  # Fig. 7
    PERIOD_ERROR_RANGE = (-0.5, 0.5)  # Fig. 4: (T_true − T_j)/T_j
    TAU_RANGE = (0.4, 6.0)  # eqs. (2), (4): duration in mode periods

    def a_values(self) -> np.ndarray:
        return _grid(*self.A_RANGE, self.a_points, self.key_a)

    def shaper_a_values(self) -> np.ndarray:
        return _grid(*self.SHAPER_A_RANGE, self.shaper_a_points, (1.0,))

    def two_mass_a_values(self) -> np.ndarray:
        return _grid(*self.A_RANGE, self.two_mass_a_points, (1.0,))

    def period_errors(self) -> np.ndarray:
        return _grid(*self.PERIOD_ERROR_RANGE, self.period_points, (0.0,))

    def band_offsets(self) -> np.ndarray:
        """Relative frequency offsets δ (true f = f₀(1 + δ)), band edges included."""
        top = max(self.band_half_widths)
        edges = tuple(s * x for x in self.band_half_widths for s in (-1.0, 1.0)) + (0.0,)
        return _grid(-top, top, self.band_points, edges)

    def tau_values(self) -> np.ndarray:
        return _grid(*self.TAU_RANGE, self.tau_points, (1.0, 2.0, 3.0, 4.0))

    def theory_grid(self, low: float, high: float) -> np.ndarray:
        return np.linspace(low, high, self.theory_points)
