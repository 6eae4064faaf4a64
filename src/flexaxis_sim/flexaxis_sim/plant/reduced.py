"""The reduced closed-loop model of the paper, eq. (1).

    x / x_ref = (1 + (k_fv / k_v) s) / (1 + s / k_v)
              * (1 + (2 zeta / omega) s) / (1 + (2 zeta / omega) s + s^2 / omega^2)

with omega = 2 pi frequency_hz. The first factor is the position loop with
velocity feedforward k_fv around an ideal velocity loop; the second is the
flexible mode. The model takes the position reference only: the feedforward is
the s in its numerator, applied to the held staircase, so ``.velocity`` and
``.acceleration`` of a reference are ignored here.

The model has one position; its stepper reports it as both the motor and the
load position of an :class:`AxisSample`.

Realisation (states w, r, r'): y1 = w + k_fv x_ref is the first factor's output,
w' = -k_v w + k_v (1 - k_fv) x_ref; r'' = -2 zeta omega r' - omega^2 r + omega^2 y1;
x = r + (2 zeta / omega) r'. At rest at p: w = (1 - k_fv) p, r = p, r' = 0.

``structure``: the load's structural modes beyond eq. (1)'s (:mod:`.structure`), driven by x; with them
the stepper's load position is the tool's, its motor position x.
"""

from __future__ import annotations

import math

import numpy as np

from flexaxis_msgs_py.checks import require_damping, require_nonnegative, require_positive
from flexaxis_sim.plant.model import AxisModel
from flexaxis_sim.plant.structure import StructuralMode, append_structure, check_structure, structure_rest_state


class ReducedModel(AxisModel):
    """Eq. (1) with ``frequency_hz``, ``damping_ratio``, ``kv`` (1/s) and ``kfv`` (fraction, >= 0); ``structure``:
    the load's structural modes ((frequency_hz, damping_ratio, participation) each, or :class:`StructuralMode`)."""

    n_inputs = 1

    def __init__(
        self,
        frequency_hz: float = 9.8,
        damping_ratio: float = 0.0132,
        kv: float = 14.0,
        kfv: float = 1.0,
        structure: tuple[StructuralMode | tuple[float, float, float], ...] = (),
    ) -> None:
        super().__init__()
        self.frequency_hz = require_positive("frequency_hz", frequency_hz)
        self.damping_ratio = require_damping("damping_ratio", damping_ratio)
        self.kv = require_positive("kv", kv)
        self.kfv = require_nonnegative("kfv", kfv)
        self.structure = check_structure(structure)

    def __repr__(self) -> str:
        return (
            f"ReducedModel(frequency_hz={self.frequency_hz!r}, damping_ratio={self.damping_ratio!r}, "
            f"kv={self.kv!r}, kfv={self.kfv!r}" + (f", structure={self.structure!r})" if self.structure else ")")
        )

    @property
    def mode_frequency_hz(self) -> float:
        return max([self.frequency_hz, *(m.frequency_hz for m in self.structure)])

    def continuous_model(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        omega = 2.0 * math.pi * self.frequency_hz
        zeta, kv, kfv = self.damping_ratio, self.kv, self.kfv
        a = np.array(
            [
                [-kv, 0.0, 0.0],
                [0.0, 0.0, 1.0],
                [omega**2, -(omega**2), -2.0 * zeta * omega],
            ]
        )
        b = np.array([[kv * (1.0 - kfv)], [0.0], [omega**2 * kfv]])
        c = np.array([[0.0, 1.0, 2.0 * zeta / omega]])
        if self.structure:
            return append_structure(a, b, c[0], c[0], self.structure)
        return a, b, c

    def rest_state(self, position: np.ndarray) -> np.ndarray:
        position = np.asarray(position, dtype=float)
        drive = np.stack([(1.0 - self.kfv) * position, position, np.zeros_like(position)], axis=-1)
        if not self.structure:
            return drive
        return np.concatenate([drive, structure_rest_state(position, self.structure)], axis=-1)

    def transfer_function(self) -> tuple[np.ndarray, np.ndarray]:
        """(numerator, denominator) of eq. (1) in descending powers of s (the drive's, without the structure)."""
        omega = 2.0 * math.pi * self.frequency_hz
        zeta, kv, kfv = self.damping_ratio, self.kv, self.kfv
        numerator = np.polymul([kfv / kv, 1.0], [2.0 * zeta / omega, 1.0])
        denominator = np.polymul([1.0 / kv, 1.0], [1.0 / omega**2, 2.0 * zeta / omega, 1.0])
        return numerator, denominator
