"""Exact zero-order-hold discretisation and fast simulation of linear models.

A continuous model x' = A x + B u, y = C x whose input is held over each servo
period dt is, at the sample instants, exactly

    x[k+1] = Ad x[k] + Bd u[k],   y[k] = C x[k],
    [[Ad, Bd], [0, I]] = expm([[A, B], [0, 0]] dt).

Sample k of the output is the state at t_k = k dt, before setpoint k acts (a
drive latches its encoder at the start of the cycle).

For speed and numerical safety the recurrence runs in real Schur coordinates
s = Z^T x, Ad = Z T Z^T, with Z orthogonal and T quasi-upper-triangular (no
ill-conditioned eigenvector basis of the whole model, no polynomial
coefficients). The diagonal blocks are solved from the last to the first:

- a 1x1 block (real pole p): s_j[k+1] = p s_j[k] + d_j[k],
- a 2x2 block (pole pair p, conj(p)) with eigenvectors W = [w, conj(w)]:
  e[k+1] = p e[k] + q^T d[k] with q^T the first row of W^-1, and
  s_block = 2 Re(w e),

where d_j = (Z^T Bd u)_j + sum_{l beyond the block} T_jl s_l. Each block is one
first-order ``scipy.signal.lfilter`` call (a C loop, vectorised over the batch
axis). The streaming stepper performs the same floating-point operations in the
same order, so the batch and the streaming paths agree bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.signal

from flexaxis_sim.plant.expm import expm


def zoh_discretize(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(Ad, Bd) of the exact ZOH discretisation, from the augmented matrix exponential."""
    n, m = b.shape
    augmented = np.zeros((n + m, n + m))
    augmented[:n, :n] = a
    augmented[:n, n:] = b
    phi = expm(augmented * dt)
    bd = phi[:n, n:].copy()
    bd[:, ~np.any(b != 0.0, axis=0)] = 0.0  # an input that does not enter stays exactly out
    return phi[:n, :n], bd


def poles_with_round_off(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The poles of A and, for each, how far (rad/s) their computation may have moved it.

    LAPACK balances A (an exact power-of-two scaling) and reduces it with a backward error of
    about n·eps·‖B‖ (B the balanced matrix); a simple pole moves by that over its condition
    number s = |yᴴx| (unit left and right eigenvectors), a double one by up to sqrt(n·eps)·‖B‖.
    A decision on a computed pole (stable, oscillatory) holds only beyond this margin: within
    it, platforms that round differently decide differently.
    """
    balanced, _ = scipy.linalg.matrix_balance(np.asarray(a, dtype=float), permute=False)
    poles, left, right = scipy.linalg.eig(balanced, left=True, right=True)
    s = np.abs(np.sum(np.conj(left) * right, axis=0)) / (np.linalg.norm(left, axis=0) * np.linalg.norm(right, axis=0))
    n, eps, norm = balanced.shape[0], np.finfo(float).eps, float(np.linalg.norm(balanced, 2))
    return poles, np.minimum(n * eps * norm / np.maximum(s, eps), math.sqrt(n * eps) * norm)


def _terms(row: np.ndarray, skip_before: int = 0) -> tuple[tuple[int, float], ...]:
    """Non-zero entries (index, value) of a real row from ``skip_before`` on."""
    return tuple((i, float(v)) for i, v in enumerate(row) if i >= skip_before and v != 0.0)


@dataclass(frozen=True)
class _Block:
    """One diagonal block of T: rows ``rows``; pole; for a pair, q (drive map) and w (state map)."""

    rows: tuple[int, ...]
    a1_re: float  # lfilter runs s_new = d - a1 * s with a1 = -pole
    a1_im: float
    q: tuple[tuple[float, float], ...]  # pair only: (Re, Im) of q_r for each row r
    w: tuple[tuple[float, float], ...]  # pair only: (2 Re w_r, 2 Im w_r)
    input_terms: tuple  # per row: non-zero (input index, value) of (Z^T Bd)_row
    coupling_terms: tuple  # per row: non-zero (state index, value) of T_row beyond the block


def _blocks(t: np.ndarray, g: np.ndarray) -> tuple[_Block, ...]:
    n = t.shape[0]
    blocks = []
    j = 0
    while j < n:
        pair = j + 1 < n and t[j + 1, j] != 0.0
        rows = (j, j + 1) if pair else (j,)
        end = rows[-1] + 1
        inputs = tuple(_terms(g[r]) for r in rows)
        coupling = tuple(_terms(t[r], skip_before=end) for r in rows)
        if pair:
            values, vectors = np.linalg.eig(t[j:end, j:end])
            k = int(np.argmax(values.imag))
            pole = values[k]
            w = vectors[:, k]
            q = np.linalg.inv(np.column_stack([w, w.conj()]))[0]
            blocks.append(
                _Block(rows, float(-pole.real), float(-pole.imag),
                       tuple((float(v.real), float(v.imag)) for v in q),
                       tuple((2.0 * float(v.real), 2.0 * float(v.imag)) for v in w),
                       inputs, coupling)
            )
        else:
            blocks.append(_Block(rows, float(-t[j, j]), 0.0, (), (), inputs, coupling))
        j = end
    return tuple(blocks)


@dataclass(frozen=True)
class ZohSystem:
    """A ZOH-discretised linear model in real Schur coordinates.

    Build it with :meth:`from_continuous`. ``simulate`` is the batch path and
    ``stepper`` the streaming one; both start from states given in the original
    coordinates.
    """

    ad: np.ndarray
    bd: np.ndarray
    c: np.ndarray
    schur_basis: np.ndarray  # Z
    blocks: tuple[_Block, ...]
    output_terms: tuple  # per output: non-zero (state index, value) of C Z

    @classmethod
    def from_continuous(cls, a: np.ndarray, b: np.ndarray, c: np.ndarray, dt: float) -> ZohSystem:
        """Discretise x' = A x + B u, y = C x with a zero-order hold of period dt."""
        ad, bd = zoh_discretize(np.asarray(a, float), np.asarray(b, float), dt)
        c = np.asarray(c, dtype=float)
        t, z = scipy.linalg.schur(ad, output="real")
        return cls(ad, bd, c, z, _blocks(t, z.T @ bd), tuple(_terms(row) for row in c @ z))

    def uses_input(self, index: int) -> bool:
        """Whether input ``index`` enters the model at all."""
        return bool(np.any(self.bd[:, index] != 0.0))

    @property
    def n_states(self) -> int:
        return self.ad.shape[0]

    @property
    def poles(self) -> np.ndarray:
        """The discrete poles (one per block; a pair is listed by its upper member)."""
        return np.array([complex(-b.a1_re, -b.a1_im) for b in self.blocks])

    def schur_state(self, x0: np.ndarray) -> np.ndarray:
        """s = Z^T x0 for x0 of shape (..., n), summed in a fixed order."""
        x0 = np.asarray(x0, dtype=float)
        z = self.schur_basis
        n = self.n_states
        s = np.zeros(x0.shape[:-1] + (n,))
        for j in range(n):
            for i in range(n):
                s[..., j] = s[..., j] + float(z[i, j]) * x0[..., i]
        return s

    def simulate(self, u: np.ndarray, x0: np.ndarray, outputs: tuple[int, ...] | None = None) -> np.ndarray:
        """Outputs y[p, m, k] for inputs u[i, m, k] held over each period, from states x0[m, :].

        ``outputs`` selects which rows of C to compute (default: all), in that order.
        """
        u = np.asarray(u, dtype=float)
        shape = u.shape[1:]
        s0 = self.schur_state(x0)
        s: list[np.ndarray | None] = [None] * self.n_states
        # Rows that stay exactly zero (no drive, zero start, e.g. a loop state that
        # k_fv = 1 leaves unexcited) are skipped: their terms would add exact zeros.
        zero: set[int] = set()

        def drive(row_inputs: tuple, row_coupling: tuple) -> np.ndarray | None:
            # Same sum, in the same order, as the stepper's 0.0 + g u + ... (0.0 + x == x).
            d = None
            terms = [(g, u[i]) for i, g in row_inputs] + [(tv, s[l]) for l, tv in row_coupling if l not in zero]
            for factor, values in terms:
                if d is None:
                    d = factor * values
                else:
                    d += factor * values
            return d

        for block in reversed(self.blocks):
            drives = [drive(block.input_terms[r], block.coupling_terms[r]) for r in range(len(block.rows))]
            if all(d is None for d in drives) and not np.any(s0[:, list(block.rows)]):
                zero.update(block.rows)
                continue
            drives = [np.zeros(shape) if d is None else d for d in drives]
            if len(block.rows) == 1:
                (j,) = block.rows
                s[j] = scipy.signal.lfilter([0.0, 1.0], [1.0, block.a1_re], drives[0], axis=-1,
                                            zi=s0[:, j, None])[0]
                continue
            (q0r, q0i), (q1r, q1i) = block.q
            forcing = np.empty(shape, dtype=complex)
            np.multiply(drives[0], q0r, out=forcing.real)
            forcing.real += q1r * drives[1]
            np.multiply(drives[0], q0i, out=forcing.imag)
            forcing.imag += q1i * drives[1]
            j0, j1 = block.rows
            e0 = np.empty((shape[0], 1), dtype=complex)
            e0.real[:, 0] = q0r * s0[:, j0] + q1r * s0[:, j1]
            e0.imag[:, 0] = q0i * s0[:, j0] + q1i * s0[:, j1]
            e = scipy.signal.lfilter(np.array([0.0, 1.0], dtype=complex),
                                     np.array([1.0, complex(block.a1_re, block.a1_im)]),
                                     forcing, axis=-1, zi=e0)[0]
            for r, (wr, wi) in zip(block.rows, block.w):
                row = e.real * wr
                row -= wi * e.imag
                s[r] = row
        selected = range(len(self.output_terms)) if outputs is None else outputs
        y = np.zeros((len(selected),) + shape)
        for row, p in enumerate(selected):
            for j, h in self.output_terms[p]:
                if j not in zero:
                    y[row] += h * s[j]
        return y

    def stepper(self, x0: np.ndarray) -> SchurStepper:
        """A streaming stepper starting from state x0 (shape (n,))."""
        return SchurStepper(self, np.asarray(x0, dtype=float))


class SchurStepper:
    """Streaming twin of :meth:`ZohSystem.simulate`: one held input in, outputs at t_k out.

    It performs, per sample, exactly the floating-point operations of the batch
    path (see the module docstring), so the two agree bit for bit.
    """

    __slots__ = ("_system", "_s", "_e")

    def __init__(self, system: ZohSystem, x0: np.ndarray) -> None:
        self._system = system
        self.reset(x0)

    def reset(self, x0: np.ndarray) -> None:
        """Restart from state x0."""
        s = [float(v) for v in self._system.schur_state(np.asarray(x0, dtype=float))]
        self._e = []
        for block in self._system.blocks:
            if len(block.rows) == 2:
                (q0r, q0i), (q1r, q1i) = block.q
                j0, j1 = block.rows
                self._e.append((q0r * s[j0] + q1r * s[j1], q0i * s[j0] + q1i * s[j1]))
            else:
                self._e.append(None)
        self._s = s

    def outputs(self) -> list[float]:
        """y = C Z s at the current sample."""
        s = self._s
        out = []
        for terms in self._system.output_terms:
            acc = 0.0
            for j, h in terms:
                acc = acc + h * s[j]
            out.append(acc)
        return out

    def step(self, u: tuple[float, ...] | list[float]) -> list[float]:
        """Return the outputs at t_k, then advance over one period with input u held."""
        y = self.outputs()
        s = self._s
        new_s = list(s)
        new_e = list(self._e)
        for b, block in enumerate(self._system.blocks):
            drives = []
            for r in range(len(block.rows)):
                d = 0.0
                for i, g in block.input_terms[r]:
                    d = d + g * u[i]
                for l, tv in block.coupling_terms[r]:
                    d = d + tv * s[l]
                drives.append(d)
            if len(block.rows) == 1:
                j = block.rows[0]
                new_s[j] = drives[0] - block.a1_re * s[j]
                continue
            (q0r, q0i), (q1r, q1i) = block.q
            fr = q0r * drives[0] + q1r * drives[1]
            fi = q0i * drives[0] + q1i * drives[1]
            er, ei = self._e[b]
            ar, ai = block.a1_re, block.a1_im
            er, ei = fr - (ar * er - ai * ei), fi - (ar * ei + ai * er)
            new_e[b] = (er, ei)
            for r, (wr, wi) in zip(block.rows, block.w):
                new_s[r] = wr * er - wi * ei
        self._s = new_s
        self._e = new_e
        return y

    def state(self) -> np.ndarray:
        """The current state in the original coordinates, x = Z s."""
        return self._system.schur_basis @ np.array(self._s)
