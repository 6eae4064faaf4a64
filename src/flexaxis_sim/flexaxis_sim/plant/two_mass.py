"""The two-mass axis in its cascaded loop: what the axis node runs by default.

Mechanics, in axis-travel coordinates (a motor angle theta is x_m = r theta with
r = ``transmission_m_per_rad``; the motor inertia acts as m_m = J_m / r^2 and a
motor torque tau as the force F = tau / r):

    m_m x_m'' = F - k (x_m - x_l) - c (x_m' - x_l')
    m_l x_l'' = k (x_m - x_l) + c (x_m' - x_l') + F_friction

Loops (a drive with continuous inner loops, fed a setpoint held per servo period):

    velocity command   v_c = k_v (x_ref - x_m) + k_fv v_ref           (P position loop)
    force command      F_c = K_p (e_v + z / T_i) + k_fa (m_m + m_l) a_ref,
                       e_v = v_c - x_m', z' = e_v                      (PI velocity loop)
    current loop       F' = (sat(F_c) - F) / tau_i                     (first-order lag)

with K_p = ``velocity_gain_nms_per_rad`` / r^2. States [x_m, x_m', x_l, x_l', z, F];
outputs: the motor encoder position x_m (quantised to ``encoder_counts_per_rev``)
and the load position x_l.

How this maps onto eq. (1): with an ideal velocity loop (x_m' = v_c), the motor
follows (k_v + k_fv s) / (k_v + s), eq. (1)'s first factor, and the load follows
the motor through (c s + k) / (m_l s^2 + c s + k), its second factor with
omega = sqrt(k / m_l) and zeta = c / (2 sqrt(k m_l)). So eq. (1) is the *load*
response of a stiff velocity loop. A real velocity loop acts on the mode like a
damper of about K_p on the motor: it adds roughly m_l omega / (2 K_p) to the
damping ratio and lets the motor encoder see the mode at about twice that
fraction of the load's amplitude (a few per cent). The closed-loop mode is
therefore computed, not assumed: :func:`closed_loop_mode` takes the lightest
damped eigenvalue pair of the closed-loop state matrix, and the defaults
(:func:`tune_transmission`) place it at 9.8 Hz, zeta = 0.0132.

Optional effects (each switches to a per-step path that keeps the exact ZOH
step of the linear loop between events):
- torque saturation: F_c clipped to +-``torque_limit_nm`` / r, with the integrator
  frozen while saturated (anti-windup); when the command crosses the limit inside
  a servo period, the crossing instant is located and both parts of the period
  are stepped exactly;
- Coulomb friction ``coulomb_friction_n`` on the load guides, held over the period
  and chosen, within +-F_c, to stop the load within the period when it can
  (stiction), else opposing its motion;
- stiffness varying with the load position: ``stiffness_profile`` ((position_m,
  factor) pairs, factor = k / ``stiffness_n_per_m``, linear between them and held
  beyond the ends), or its shorthand ``stiffness_variation`` (0.3 = 30 % from one
  end of the stroke to the other, nominal at mid-stroke: the two-point profile
  (stroke_min, 1 - 0.15), (stroke_max, 1 + 0.15)); the discretisation is
  interpolated from a table over k.

One mode description drives this axis and the planner: :func:`profile_for_table`
solves, once per entry of a position table, the stiffness whose closed-loop mode is
the table's frequency (:func:`stiffness_for_mode`); :func:`mode_table_of` gives back
the table of an axis's profile (what the planner is tuned with to match the axis).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np
import scipy.optimize

from flexaxis_msgs_py.checks import (
    require_damping,
    require_finite,
    require_nonnegative,
    require_positive,
)
from flexaxis_msgs_py.mode_description import JointModes
from flexaxis_sim.plant.lti import poles_with_round_off, zoh_discretize
from flexaxis_sim.plant.model import AxisModel, AxisStepper
from flexaxis_sim.plant.nominal import DEFAULT_SERVO_PERIOD_S, AxisParameters
from flexaxis_sim.plant.reduced import ReducedModel
from flexaxis_sim.plant.reference import TrajectoryBatch
from flexaxis_sim.plant.structure import (
    StructuralMode,
    append_structure,
    check_structure,
    structural_modes_of,
    structure_rest_state,
)


@dataclass(frozen=True)
class TwoMassParameters:
    """Physical and loop parameters of the two-mass axis (SI units).

    The defaults model the paper's X axis: a 30 kg carriage driven through a
    belt and gearbox (40 mm of travel per motor revolution) by a motor of
    1e-3 kg m^2, a drive with a 1.6 kHz current loop, a PI velocity loop of
    1 N m s/rad (the paper's 2 A/(rad/s) with a torque constant of 0.5 N m/A;
    about 70 Hz of bandwidth on the whole axis) and T_i = 10 ms, k_v = 14 1/s
    and full velocity feedforward. Stiffness and damping are those
    that :func:`tune_transmission` returns for a closed-loop mode of 9.8 Hz,
    zeta = 0.0132.
    """

    motor_inertia_kgm2: float = 1.0e-3
    transmission_m_per_rad: float = 0.04 / (2.0 * math.pi)
    load_mass_kg: float = 30.0
    stiffness_n_per_m: float = 1.18231944965e5
    damping_ns_per_m: float = 26.5685076499
    kv: float = 14.0
    kfv: float = 1.0
    kfa: float = 0.0
    velocity_gain_nms_per_rad: float = 1.0
    velocity_integral_time_s: float = 0.01
    current_time_constant_s: float = 1.0e-4
    torque_limit_nm: float = math.inf
    encoder_counts_per_rev: int = 2**20
    coulomb_friction_n: float = 0.0
    stiffness_variation: float = 0.0
    stroke_min_m: float = 0.0
    stroke_max_m: float = 1.0
    stiffness_profile: tuple[tuple[float, float], ...] = ()
    structural_modes: tuple[tuple[float, float, float], ...] = ()
    """The load's structural modes, (frequency_hz, damping_ratio, participation) each (:mod:`.structure`)."""

    def __post_init__(self) -> None:
        for name in (
            "motor_inertia_kgm2",
            "transmission_m_per_rad",
            "load_mass_kg",
            "stiffness_n_per_m",
            "kv",
            "velocity_gain_nms_per_rad",
            "velocity_integral_time_s",
            "current_time_constant_s",
        ):
            require_positive(name, getattr(self, name))
        for name in ("damping_ns_per_m", "kfv", "kfa", "coulomb_friction_n"):
            require_nonnegative(name, getattr(self, name))
        require_positive("torque_limit_nm", self.torque_limit_nm, allow_inf=True)
        counts = self.encoder_counts_per_rev
        if isinstance(counts, bool) or not isinstance(counts, (int, np.integer)) or counts < 0:
            raise ValueError(f"encoder_counts_per_rev must be an integer >= 0 (0: no quantisation), got {counts!r}")
        if not 0.0 <= require_finite("stiffness_variation", self.stiffness_variation) < 2.0:
            raise ValueError(f"stiffness_variation must be in [0, 2), got {self.stiffness_variation!r}")
        low = require_finite("stroke_min_m", self.stroke_min_m)
        if not require_finite("stroke_max_m", self.stroke_max_m) > low:
            raise ValueError(f"stroke_max_m must be > stroke_min_m ({low!r}), got {self.stroke_max_m!r}")
        if self.stiffness_profile:
            if self.stiffness_variation != 0.0:
                raise ValueError("stiffness_profile and stiffness_variation are exclusive: give one")
            positions = [require_finite("stiffness_profile position", x) for x, _ in self.stiffness_profile]
            for _, factor in self.stiffness_profile:
                require_positive("stiffness_profile factor", factor)
            if any(b <= a for a, b in zip(positions, positions[1:])):
                raise ValueError(f"stiffness_profile positions must be strictly increasing, got {positions}")
        check_structure(self.structural_modes)

    @property
    def structure(self) -> tuple[StructuralMode, ...]:
        """The structural modes as :class:`~flexaxis_sim.plant.structure.StructuralMode`."""
        return check_structure(self.structural_modes)

    def stiffness_points(self) -> tuple[np.ndarray, np.ndarray]:
        """(positions_m, factors) of the stiffness along the stroke; one point at mid-stroke when constant."""
        if self.stiffness_profile:
            points = np.array(self.stiffness_profile, dtype=float)
            return points[:, 0], points[:, 1]
        half = 0.5 * self.stiffness_variation
        if half > 0.0:
            return np.array([self.stroke_min_m, self.stroke_max_m]), np.array([1.0 - half, 1.0 + half])
        return np.array([0.5 * (self.stroke_min_m + self.stroke_max_m)]), np.array([1.0])

    # --- derived quantities in axis coordinates --------------------------------------
    @property
    def motor_mass_kg(self) -> float:
        """Motor inertia reflected to the axis, J_m / r^2."""
        return self.motor_inertia_kgm2 / self.transmission_m_per_rad**2

    @property
    def velocity_gain_ns_per_m(self) -> float:
        """Velocity-loop proportional gain in axis coordinates, K_p / r^2."""
        return self.velocity_gain_nms_per_rad / self.transmission_m_per_rad**2

    @property
    def force_limit_n(self) -> float:
        return self.torque_limit_nm / self.transmission_m_per_rad

    @property
    def encoder_resolution_m(self) -> float:
        """Travel per encoder count (0 when the encoder is ideal)."""
        if self.encoder_counts_per_rev == 0:
            return 0.0
        return 2.0 * math.pi * self.transmission_m_per_rad / self.encoder_counts_per_rev

    @property
    def is_linear(self) -> bool:
        return (
            math.isinf(self.torque_limit_nm) and self.coulomb_friction_n == 0.0 and self.stiffness_variation == 0.0
            and not self.stiffness_profile
        )


_NOMINAL = AxisParameters()


# Closed-loop matrices ------------------------------------------------------------------
# Inputs of the full model: [x_ref, v_ref, a_ref, F_friction, F_saturated].
_N_STATES = 6
_LINEAR, _SAT_POS, _SAT_NEG = 0, 1, 2


def _command_gains(p: TwoMassParameters) -> tuple[np.ndarray, np.ndarray]:
    """F_c = Kx x + Ku u (unsaturated force command)."""
    kp = p.velocity_gain_ns_per_m
    m_total = p.motor_mass_kg + p.load_mass_kg
    kx = np.array([-kp * p.kv, -kp, 0.0, 0.0, kp / p.velocity_integral_time_s, 0.0])
    ku = np.array([kp * p.kv, kp * p.kfv, p.kfa * m_total, 0.0, 0.0])
    return kx, ku


def closed_loop_matrices(
    p: TwoMassParameters, stiffness_n_per_m: float, saturated: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) with inputs [x_ref, v_ref, a_ref, F_friction, F_saturated].

    Unsaturated: the current loop follows F_c. Saturated: it follows the input
    F_saturated and the velocity integrator is frozen.
    """
    m_m, m_l = p.motor_mass_kg, p.load_mass_kg
    k, c, tau = stiffness_n_per_m, p.damping_ns_per_m, p.current_time_constant_s
    a = np.zeros((_N_STATES, _N_STATES))
    b = np.zeros((_N_STATES, 5))
    a[0, 1] = 1.0
    a[1, :4] = np.array([-k, -c, k, c]) / m_m
    a[1, 5] = 1.0 / m_m
    a[2, 3] = 1.0
    a[3, :4] = np.array([k, c, -k, -c]) / m_l
    b[3, 3] = 1.0 / m_l
    a[5, 5] = -1.0 / tau
    if saturated:
        b[5, 4] = 1.0 / tau
    else:
        kx, ku = _command_gains(p)
        # z' = e_v = kv (x_ref - x_m) + kfv v_ref - x_m'
        a[4, 0], a[4, 1] = -p.kv, -1.0
        b[4, 0], b[4, 1] = p.kv, p.kfv
        a[5] += kx / tau
        b[5] += ku / tau
    return a, b


_OUTPUT_MATRIX = np.array([[1.0, 0, 0, 0, 0, 0], [0, 0, 1.0, 0, 0, 0]])


def axis_matrices(p: TwoMassParameters, stiffness_n_per_m: float, saturated: bool = False
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C) of the whole axis: the drive's loop (:func:`closed_loop_matrices`) with the load's structural
    modes appended (:func:`~flexaxis_sim.plant.structure.append_structure`); outputs [motor, tool]."""
    a, b = closed_loop_matrices(p, stiffness_n_per_m, saturated)
    if not p.structural_modes:
        return a, b, _OUTPUT_MATRIX
    return append_structure(a, b, _OUTPUT_MATRIX[0], _OUTPUT_MATRIX[1], p.structure)


def _lightest_pole(a: np.ndarray) -> complex:
    poles = np.linalg.eigvals(a)
    pairs = poles[poles.imag > 0]
    if pairs.size == 0:
        raise ValueError("the closed loop has no oscillatory mode")
    zetas = -pairs.real / np.abs(pairs)
    return complex(pairs[int(np.argmin(zetas))])


def _lightest_pair(a: np.ndarray) -> tuple[float, float]:
    pole = _lightest_pole(a)
    return float(abs(pole) / (2.0 * math.pi)), float(-pole.real / abs(pole))


def _pole_round_off(a: np.ndarray) -> float:
    """Relative error of the lightest pole as eigvals computes it (:func:`poles_with_round_off`): 2.5e-13 for
    the default loop, whose ‖A‖ is 2.5e10 unbalanced and 1.1e4 balanced. Platforms that round differently
    scatter the pole, so f/f0 − 1 and ζ − ζ0, by about that much."""
    poles, errors = poles_with_round_off(a)
    k = int(np.argmin(np.abs(poles - _lightest_pole(a))))
    return float(errors[k] / abs(poles[k]))


def closed_loop_mode(axis: TwoMassAxis | TwoMassParameters, stiffness_scale: float = 1.0) -> tuple[float, float]:
    """(frequency_hz, damping_ratio) of the lightest damped closed-loop pole pair.

    frequency_hz is the natural frequency |s| / 2 pi and damping_ratio = -Re(s) / |s|.
    """
    if isinstance(axis, TwoMassAxis):
        parameters, stiffness = axis.parameters, axis.stiffness_n_per_m
    else:
        parameters = axis
        stiffness = axis.stiffness_n_per_m * require_positive("stiffness_scale", stiffness_scale)
    return _lightest_pair(closed_loop_matrices(parameters, stiffness)[0])


def tune_transmission(
    frequency_hz: float, damping_ratio: float, parameters: TwoMassParameters | None = None
) -> TwoMassParameters:
    """Parameters whose stiffness and damping put the closed-loop mode at (frequency_hz, damping_ratio).

    Starts from the open-loop guesses k = m_l w^2, c = 2 zeta sqrt(k m_l) and
    solves the two conditions on the closed-loop eigenvalues. Raises ValueError
    when the loop alone damps the mode more than requested (c would be < 0).
    """
    frequency_hz = require_positive("frequency_hz", frequency_hz)
    damping_ratio = require_damping("damping_ratio", damping_ratio)
    base = parameters or TwoMassParameters()
    w = 2.0 * math.pi * frequency_hz
    k0 = base.load_mass_kg * w**2

    def residual(x: np.ndarray) -> np.ndarray:
        trial = replace(base, stiffness_n_per_m=k0 * math.exp(x[0]), damping_ns_per_m=max(x[1], 0.0) * 1e3)
        f, z = closed_loop_mode(trial)
        return np.array([f / frequency_hz - 1.0, (z - damping_ratio) * 10.0 + min(x[1], 0.0)])

    c0 = 2 * damping_ratio * math.sqrt(k0 * base.load_mass_kg) / 1e3
    # fsolve's own verdict (ier) is not used: with xtol at the eigenvalues' round-off it may stop "not making
    # good progress" (ier 5) on a root, depending on how the platform rounds. The root is judged by its residual
    # and the sign of c, each against 1e-9 or, if larger, a margin over the round-off of the pole they come from.
    x = scipy.optimize.fsolve(residual, np.array([0.0, c0]), xtol=1e-13, full_output=True)[0]
    tuned = replace(base, stiffness_n_per_m=k0 * math.exp(x[0]), damping_ns_per_m=max(x[1], 0.0) * 1e3)
    round_off = _pole_round_off(closed_loop_matrices(tuned, tuned.stiffness_n_per_m)[0])
    tolerance = max(1e-9, 100.0 * round_off)  # the damping condition is scaled by 10: its error too
    if np.max(np.abs(residual(x))) <= tolerance and x[1] >= -tolerance:
        return tuned  # c within the tolerance below 0 is c = 0: the loop alone gives the damping asked for
    if x[1] < 0:
        raise ValueError(
            f"damping_ratio {damping_ratio!r} is below what the velocity loop alone gives at {frequency_hz!r} Hz; "
            "raise velocity_gain_nms_per_rad or damping_ratio"
        )
    raise ValueError(f"no transmission stiffness and damping put the closed-loop mode at frequency_hz {frequency_hz!r}, "
                     f"damping_ratio {damping_ratio!r} with this loop")


def stiffness_for_mode(frequency_hz: float, parameters: TwoMassParameters | None = None) -> float:
    """Stiffness k (N/m) whose closed-loop mode (:func:`closed_loop_mode`) has natural frequency ``frequency_hz``.

    The other parameters (damping c, masses, loop gains) stay; the frequency rises monotonically with k
    over the bracket [k0 / 16, 16 k0] around the open-loop guess k0 = m_l w^2, where a root is found.
    """
    frequency_hz = require_positive("frequency_hz", frequency_hz)
    base = parameters or TwoMassParameters()
    k0 = base.load_mass_kg * (2.0 * math.pi * frequency_hz) ** 2

    def error(log_k: float) -> float:
        return closed_loop_mode(replace(base, stiffness_n_per_m=k0 * math.exp(log_k),
                                        stiffness_variation=0.0, stiffness_profile=()))[0] - frequency_hz

    low, high = -math.log(16.0), math.log(16.0)
    if error(low) * error(high) > 0:
        raise ValueError(f"frequency_hz {frequency_hz!r} cannot be reached by the transmission stiffness of this loop")
    return k0 * math.exp(scipy.optimize.brentq(error, low, high, xtol=1e-14, rtol=1e-13))


def profile_for_table(positions_m: Any, frequencies_hz: Any, parameters: TwoMassParameters | None = None
                      ) -> tuple[tuple[float, float], ...]:
    """The ``stiffness_profile`` whose closed-loop mode at each table position is the table's frequency.

    Solved once per entry (:func:`stiffness_for_mode`); between entries the stiffness is linear in
    position, so the mode there is within (f_i + f_j)/2 * (1 - sqrt((1 + r^2)/2) / ((1 + r)/2)), r = f_j/f_i,
    of the planner's linear interpolation (0.3 % for 30 % of stiffness between neighbouring entries).
    """
    base = parameters or TwoMassParameters()
    return tuple((float(x), stiffness_for_mode(f, base) / base.stiffness_n_per_m)
                 for x, f in zip(positions_m, frequencies_hz))


def mode_table_of(axis: TwoMassAxis, entries: int = 21) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
    """(positions_m, frequency_hz, damping_ratio): the closed-loop mode along the axis's stiffness profile.

    ``entries`` points per segment of the profile (a constant stiffness: its one point). Give these
    to the planner as ``mode_table.<joint>.*`` and it is tuned to this axis at every position.
    """
    positions, _ = axis.parameters.stiffness_points()
    if positions.size == 1:
        grid = positions
    else:
        grid = np.unique(np.concatenate([np.linspace(a, b, entries) for a, b in zip(positions, positions[1:])]))
    modes = [axis.mode_at(float(x)) for x in grid]
    return tuple(float(x) for x in grid), tuple(f for f, _ in modes), tuple(z for _, z in modes)


def transmission_for(modes: JointModes, stiffness_variation: float = 0.0, **overrides: Any) -> TwoMassParameters:
    """The parameters of a joint's axis from its mode description (``overrides``: other fields, e.g. the gains).

    The stiffness puts the closed-loop mode at the joint's first frequency (:func:`stiffness_for_mode`;
    the nominal transmission at 9.8 Hz); the damping ratio is what the loop and the transmission's
    damping give there (the velocity loop alone damps a stiffer axis more than a description may ask).
    A position table becomes the stiffness profile of :func:`profile_for_table`; it excludes
    ``stiffness_variation`` (its shorthand). The joint's other modes are the load's structural modes, each with its
    participation (:mod:`.structure`); they do not move along the stroke.
    """
    base = replace(TwoMassParameters(), structural_modes=structural_modes_of(modes), **overrides)
    if modes.first[0] != _NOMINAL.frequency_hz:
        base = replace(base, stiffness_n_per_m=stiffness_for_mode(modes.first[0], base))
    if modes.table is None:
        return replace(base, stiffness_variation=stiffness_variation)
    if stiffness_variation:
        raise ValueError(f"stiffness_variation and mode_table.{modes.joint}.* both describe how the mode moves: give one")
    return replace(base, stiffness_profile=profile_for_table(modes.table.position_m, modes.table.frequency_hz, base))


class TwoMassAxis(AxisModel):
    """The two-mass axis in a cascaded loop (see the module docstring).

    ``TwoMassAxis(parameters=None, *, stiffness_scale=1.0, **overrides)``: any
    field of :class:`TwoMassParameters` may be overridden by keyword.
    ``stiffness_scale`` is true stiffness / nominal (the demo runs 0.7, 1.0, 1.3).
    The reference may carry ``.velocity`` and ``.acceleration`` for the feedforwards.
    """

    n_inputs = 3

    def __init__(self, parameters: TwoMassParameters | None = None, *, stiffness_scale: float = 1.0,
                 **overrides: Any) -> None:
        super().__init__()
        known = {f.name for f in fields(TwoMassParameters)}
        unknown = sorted(set(overrides) - known)
        if unknown:
            raise ValueError(f"unknown TwoMassAxis parameter(s) {unknown}; allowed: {sorted(known)}")
        self.parameters = replace(parameters or TwoMassParameters(), **overrides)
        self.stiffness_scale = require_positive("stiffness_scale", stiffness_scale)
        self._mode = closed_loop_mode(self)
        positions, factors = self.parameters.stiffness_points()
        self._profile = (positions, factors * self.stiffness_n_per_m)
        stiffest = float(np.max(self._profile[1]))
        self._highest_hz = max(self._mode[0], _lightest_pair(closed_loop_matrices(self.parameters, stiffest)[0])[0],
                               *(f for f, _, _ in self.parameters.structural_modes))
        self._tables: dict[float, _StepTables] = {}

    def __repr__(self) -> str:
        return f"TwoMassAxis({self.parameters!r}, stiffness_scale={self.stiffness_scale!r})"

    @property
    def stiffness_n_per_m(self) -> float:
        """True (scaled) stiffness at mid-stroke."""
        return self.parameters.stiffness_n_per_m * self.stiffness_scale

    @property
    def mode_frequency_hz(self) -> float:
        """The highest mode along the stroke, structural modes included (what the servo period must resolve)."""
        return self._highest_hz

    def closed_loop_mode(self) -> tuple[float, float]:
        """(frequency_hz, damping_ratio) of the closed-loop mode at the reference stiffness (``stiffness_n_per_m``
        times ``stiffness_scale``; mid-stroke for ``stiffness_variation``)."""
        return self._mode

    def stiffness_at(self, load_position_m: float) -> float:
        """True stiffness (N/m) with the load at ``load_position_m``: the profile, linear, held beyond its ends."""
        return float(np.interp(load_position_m, *self._profile))

    def mode_at(self, load_position_m: float) -> tuple[float, float]:
        """(frequency_hz, damping_ratio) of the closed-loop mode with the load at ``load_position_m``."""
        return _lightest_pair(closed_loop_matrices(self.parameters, self.stiffness_at(load_position_m))[0])

    def equivalent_reduced_model(self) -> ReducedModel:
        """Eq. (1) with this axis's closed-loop mode and gains."""
        f, z = self._mode
        return ReducedModel(f, z, self.parameters.kv, self.parameters.kfv)

    def continuous_model(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        a, b, c = axis_matrices(self.parameters, self.stiffness_n_per_m)
        return a, b[:, :3], c

    def rest_state(self, position: np.ndarray) -> np.ndarray:
        position = np.asarray(position, dtype=float)
        zero = np.zeros_like(position)
        drive = np.stack([position, zero, position, zero, zero, zero], axis=-1)
        if not self.parameters.structural_modes:
            return drive
        return np.concatenate([drive, structure_rest_state(position, self.parameters.structure)], axis=-1)

    def quantize_motor(self, motor: np.ndarray) -> np.ndarray:
        q = self.parameters.encoder_resolution_m
        return motor if q == 0.0 else np.rint(motor / q) * q

    # --- nonlinear options: per-step path --------------------------------------------
    def _step_tables(self, dt: float) -> _StepTables:
        tables = self._tables.get(dt)
        if tables is None:
            tables = _StepTables(self, dt)
            self._tables[dt] = tables
        return tables

    def _simulate_rows(
        self, ref: TrajectoryBatch, start: np.ndarray, dt: float, outputs: tuple[str, ...] = ("motor", "load")
    ) -> tuple[np.ndarray | None, np.ndarray | None]:
        if self.parameters.is_linear:
            return super()._simulate_rows(ref, start, dt, outputs)
        u = self.input_rows(ref, start, dt)
        motor = np.empty(ref.position.shape)
        load = np.empty(ref.position.shape)
        tables = self._step_tables(dt)
        for m in range(u.shape[1]):
            core = _NonlinearCore(tables, self.rest_state(np.array(start[m])))
            for k in range(u.shape[2]):
                motor[m, k], load[m, k] = core.step(u[:, m, k])
        return motor, load

    def stepper(self, dt: float = DEFAULT_SERVO_PERIOD_S, *, initial_position: float = 0.0) -> AxisStepper:
        if self.parameters.is_linear:
            return super().stepper(dt, initial_position=initial_position)
        dt = self.check_dt(dt)
        core = _NonlinearCore(self._step_tables(dt), self.rest_state(np.array(0.0)))
        return AxisStepper(self, core, dt, require_finite("initial_position", initial_position))


class _StepTables:
    """Exact ZOH steps [Ad | Bd] of the three loop modes, tabulated over the stiffness range.

    A step maps z = [x (n states: the drive's 6, then 2 per structural mode), u (x_ref, v_ref, a_ref,
    F_friction, F_saturated)] to the next state: x_next = G z with G = [Ad | Bd].
    """

    def __init__(self, axis: TwoMassAxis, dt: float) -> None:
        p = axis.parameters
        self.parameters = p
        self.dt = dt
        self.stiffness_at = axis.stiffness_at
        stiffness = axis._profile[1]
        self.k_low, self.k_high = float(np.min(stiffness)), float(np.max(stiffness))
        self.grid_size = 65 if self.k_high > self.k_low else 1
        grid = np.linspace(self.k_low, self.k_high, self.grid_size)
        n = self.n_states = _N_STATES + 2 * len(p.structural_modes)
        self.tool_row = axis_matrices(p, self.k_low)[2][1] if p.structural_modes else None
        self.steps = np.empty((3, grid.size, n, n + 5))
        for g, k in enumerate(grid):
            for mode in (_LINEAR, _SAT_POS, _SAT_NEG):
                self.steps[mode, g] = self.step_matrix(mode, k, dt)
        self.step_deltas = np.diff(self.steps, axis=1)  # for linear interpolation in stiffness
        kx, ku = _command_gains(p)
        self.command_gain = np.concatenate([kx, np.zeros(n - _N_STATES), ku])
        self.force_limit = p.force_limit_n
        self.friction = p.coulomb_friction_n

    def step_matrix(self, mode: int, stiffness: float, h: float) -> np.ndarray:
        """[Ad | Bd] of ``mode`` over a time h at the given stiffness."""
        a, b, _ = axis_matrices(self.parameters, stiffness, saturated=mode != _LINEAR)
        ad, bd = zoh_discretize(a, b, h)
        return np.hstack([ad, bd])

    def step(self, mode: int, load_position: float) -> np.ndarray:
        """[Ad | Bd] over one period, interpolated in stiffness at the load position."""
        if self.grid_size == 1:
            return self.steps[mode, 0]
        x = (self.stiffness_at(load_position) - self.k_low) / (self.k_high - self.k_low) * (self.grid_size - 1)
        x = min(max(x, 0.0), self.grid_size - 1.0)
        g = min(int(x), self.grid_size - 2)
        w = x - g
        return self.steps[mode, g] + w * self.step_deltas[mode, g]


class _NonlinearCore:
    """Per-step path for saturation, friction and varying stiffness, in physical states.

    Within a period the loop is linear in one of three modes (unsaturated,
    saturated +, saturated -). The step is exact in its mode; when the force
    command crosses the limit inside the period, the crossing instant is found
    by regula falsi and the rest of the period is stepped exactly in the new mode.
    """

    _MAX_ITERATIONS = 60

    def __init__(self, tables: _StepTables, x0: np.ndarray) -> None:
        self._tables = tables
        self._n = n = tables.n_states
        self._FRICTION = n + 3
        self._SATURATED = n + 4
        self._z = np.zeros(n + 5)
        self.reset(x0)

    def reset(self, x0: np.ndarray) -> None:
        self._z[:] = 0.0
        self._z[:self._n] = x0
        self._mode = _LINEAR

    def _command(self, z: np.ndarray) -> float:
        return float(self._tables.command_gain @ z)

    def _mode_for(self, command: float, previous: int) -> int:
        limit = self._tables.force_limit
        if command > limit or (previous == _SAT_POS and command >= limit):
            return _SAT_POS
        if command < -limit or (previous == _SAT_NEG and command <= -limit):
            return _SAT_NEG
        return _LINEAR

    def _set_mode_input(self, z: np.ndarray, mode: int) -> None:
        limit = self._tables.force_limit
        z[self._SATURATED] = limit if mode == _SAT_POS else -limit if mode == _SAT_NEG else 0.0

    def _partial(self, mode: int, load_position: float, h: float) -> np.ndarray:
        tables = self._tables
        return tables.step_matrix(mode, tables.stiffness_at(load_position), h)

    def _advance(self, z: np.ndarray) -> np.ndarray:
        """The state one period later; z holds the state and the held inputs."""
        tables = self._tables
        mode = self._mode_for(self._command(z), self._mode)
        self._set_mode_input(z, mode)
        step = tables.step(mode, float(z[2]))
        x_next = step @ z
        if tables.friction > 0.0:
            # Friction held over the period: stop the load within it if +-F_c can, else oppose the motion.
            gain = step[3, self._FRICTION]
            force = min(max(-x_next[3] / gain, -tables.friction), tables.friction)
            z[self._FRICTION] = force
            x_next = x_next + step[:, self._FRICTION] * force
        if math.isinf(tables.force_limit):
            return x_next
        gain = tables.command_gain
        n = self._n
        command_end = float(gain[:n] @ x_next + gain[n:] @ z[n:])
        switched = self._mode_for(command_end, mode)
        if switched == mode:
            self._mode = mode
            return x_next
        # The command crossed the limit inside the period: find when, then finish in the new mode.
        limit = tables.force_limit
        boundary = limit if (mode == _SAT_POS or switched == _SAT_POS) else -limit
        crossing = self._crossing_time(z, mode, boundary, command_end - boundary)
        z_cross = z.copy()
        z_cross[:self._n] = self._partial(mode, float(z[2]), crossing) @ z
        self._set_mode_input(z_cross, switched)
        self._mode = switched
        return self._partial(switched, float(z_cross[2]), tables.dt - crossing) @ z_cross

    def _crossing_time(self, z: np.ndarray, mode: int, boundary: float, f_end: float) -> float:
        """Instant in (0, dt] where the command reaches ``boundary`` (Illinois regula falsi)."""
        lo, hi = 0.0, self._tables.dt
        f_lo, f_hi = self._command(z) - boundary, f_end
        tolerance = 1e-9 * self._tables.dt
        trial = z.copy()
        side = 0
        for _ in range(self._MAX_ITERATIONS):
            if f_hi == f_lo or hi - lo <= tolerance:
                break
            h = hi - f_hi * (hi - lo) / (f_hi - f_lo)
            if not lo < h < hi:
                h = 0.5 * (lo + hi)
            trial[:self._n] = self._partial(mode, float(z[2]), h) @ z
            f_h = self._command(trial) - boundary
            if f_h == 0.0 or abs(f_h) <= 1e-9 * abs(boundary):
                return h
            if math.copysign(1.0, f_h) == math.copysign(1.0, f_lo):
                lo, f_lo = h, f_h
                if side == -1:
                    f_hi *= 0.5
                side = -1
            else:
                hi, f_hi = h, f_h
                if side == 1:
                    f_lo *= 0.5
                side = 1
        return hi

    def step(self, u: Any) -> tuple[float, float]:
        z = self._z
        n = self._n
        tool = self._tables.tool_row
        motor, load = float(z[0]), float(z[2]) if tool is None else float(tool @ z[:n])
        z[n:n + 3] = u
        z[self._FRICTION] = 0.0
        z[:n] = self._advance(z)
        return motor, load
