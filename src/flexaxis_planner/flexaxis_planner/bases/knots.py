"""Piecewise-polynomial profiles in the truncated-power basis.

A profile is

    p(t) = p0 + Σ_k c_k · R_{m_k}(t − t_k),      R_m(x) = x₊^m / m!

(R_0 is the unit step, right-continuous). Each knot (t_k, m_k, c_k) is a jump of
size c_k in the m_k-th derivative at t_k: a bang-bang acceleration profile has
order-2 knots (acceleration steps), a jerk-limited one order-3 knots (jerk steps).

The basis makes filtering exact and cheap: a linear filter with impulse response h
maps R_m to its (m+1)-fold integral H_{m+1} = h * R_m, so the filtered profile is
p0 + Σ c_k H_{m_k+1}(t − t_k) — a closed form for impulse trains and boxes (which map
knots to knots, see ``filters``) and for the damped box.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

__all__ = ["KnotProfile", "ramp"]

_FACTORIAL = np.array([math.factorial(m) for m in range(12)], dtype=float)


def ramp(order: int, x: np.ndarray, *, left: bool = False) -> np.ndarray:
    """R_m(x) = x₊^m/m!; R_0 is the step (1 at x = 0 unless ``left``); zero for m < 0 (almost everywhere)."""
    x = np.asarray(x, dtype=float)
    if order < 0:
        return np.zeros_like(x)
    active = x > 0 if left else x >= 0
    if order == 0:
        return active.astype(float)
    return np.where(active, x, 0.0) ** order / _FACTORIAL[order]


_BLOCK = 32
"""Breakpoints per block of :meth:`KnotProfile._table`'s sum (array work ∝ n·_BLOCK, a Python step per block)."""
_WALK_KNOTS = 2048
"""Knots up to which :meth:`KnotProfile._table` walks them one by one (every point move, its shaped copies
included, keeps the walk's exact round-off); a longer profile (a timed path's) is summed in blocks."""
_LOWER = np.tri(_BLOCK)
_LOWER.setflags(write=False)


def _shift_walk(taus: list[float], jumps: list[list[float]]) -> list[list[float]]:
    """d_i = S(τ_i − τ_{i−1}) d_{i−1} + jumps_i from d_{−1} = 0, breakpoint by breakpoint, in plain Python."""
    width = len(jumps[0]) if jumps else 0
    state, rows, previous = [0.0] * width, [], None
    for t, jump in zip(taus, jumps):
        if previous is not None:
            h, powers = t - previous, [1.0]
            for e in range(1, width):
                powers.append(powers[-1] * h / e)
            state = [sum(state[r + e] * powers[e] for e in range(width - r)) for r in range(width)]
        state = [x + y for x, y in zip(state, jump)]
        rows.append(state)
        previous = t
    return rows


def _prefix_shift_sum(taus: np.ndarray, jumps: np.ndarray) -> np.ndarray:
    """d[i] = Σ_{k ≤ i} S(τ_i − τ_k) jumps[k] (rows: Taylor vectors (p, p', …) at τ_i⁺), τ ascending.

    Up to a block of breakpoints, the walk (:func:`_shift_walk`); beyond, the direct sum inside each block over
    arrays, and the walk over the blocks' last breakpoints carries each block's state to the next."""
    n, width = jumps.shape
    if n <= _BLOCK:
        return np.array(_shift_walk(taus.tolist(), jumps.tolist())).reshape(n, width)
    blocks = -(-n // _BLOCK)
    pad = blocks * _BLOCK - n
    tau = np.concatenate([taus, np.full(pad, taus[-1])]).reshape(blocks, _BLOCK)
    jump = np.concatenate([jumps, np.zeros((pad, width))]).reshape(blocks, _BLOCK, width)
    # inside each block: the direct sum over its breakpoints k ≤ i, one power of (τ_i − τ_k) at a time
    h = (tau[:, :, None] - tau[:, None, :]) * _LOWER  # (blocks, i, k), zero for k > i
    power = np.broadcast_to(_LOWER, h.shape).copy()
    out = power @ jump
    for e in range(1, width):
        power *= h
        power /= e
        out[:, :, : width - e] += power @ jump[:, :, e:]
    # before block b, the state at block b − 1's last breakpoint: the walk over the blocks' last breakpoints
    carried = np.zeros((blocks, width))
    carried[1:] = _shift_walk(tau[:-1, -1].tolist(), out[:-1, -1, :].tolist())
    since = tau - np.concatenate([tau[:1, 0], tau[:-1, -1]])[:, None]  # (blocks, i)
    power = np.ones_like(since)
    for e in range(width):
        if e:
            power = power * since / e
        out[:, :, : width - e] += power[:, :, None] * carried[:, None, e:]
    return out.reshape(blocks * _BLOCK, width)[:n]


@dataclass(frozen=True)
class KnotProfile:
    """p(t) = initial + Σ coefficients[k]·R_{orders[k]}(t − times[k]); knots sorted by time."""

    initial: float
    times: np.ndarray
    orders: np.ndarray
    coefficients: np.ndarray

    @staticmethod
    def build(initial: float, knots: list[tuple[float, int, float]]) -> "KnotProfile":
        """From (time, order, jump) triples; zero jumps are dropped, equal (time, order) merged."""
        merged: dict[tuple[float, int], float] = {}
        for t, m, c in knots:
            if c != 0.0:
                key = (float(t), int(m))
                merged[key] = merged.get(key, 0.0) + float(c)
        items = sorted((k[0], k[1], c) for k, c in merged.items() if c != 0.0)
        times = np.array([i[0] for i in items], dtype=float)
        orders = np.array([i[1] for i in items], dtype=int)
        coefficients = np.array([i[2] for i in items], dtype=float)
        return KnotProfile(float(initial), times, orders, coefficients)

    @staticmethod
    def from_arrays(initial: float, times: np.ndarray, orders: np.ndarray, coefficients: np.ndarray) -> "KnotProfile":
        keep = coefficients != 0.0
        times, orders, coefficients = times[keep], orders[keep], coefficients[keep]
        idx = np.argsort(times, kind="stable")
        return KnotProfile(float(initial), times[idx].astype(float), orders[idx].astype(int),
                           coefficients[idx].astype(float))

    def knots(self) -> list[tuple[float, int, float]]:
        """The (time, order, jump) triples in time order, as ``build`` takes them."""
        return list(zip(*self._lists))

    @property
    def end_time(self) -> float:
        """Time of the last knot (the profile is polynomial after it)."""
        return float(self.times[-1]) if self.times.size else 0.0

    @cached_property
    def _lists(self) -> tuple[list[float], list[int], list[float]]:
        return self.times.tolist(), self.orders.tolist(), self.coefficients.tolist()

    def values_at(self, t: float, count: int = 4, *, left: bool = False) -> list[float]:
        """Derivatives 0..count−1 at one instant, in plain Python (cheap for a single point)."""
        out = [self.initial] + [0.0] * (count - 1)
        fact = _FACTORIAL
        for tk, m, c in zip(*self._lists):
            x = t - tk
            if x < 0 or (left and x == 0):
                continue
            for r in range(min(m, count - 1) + 1):
                e = m - r
                out[r] += c * (x**e / fact[e] if e else 1.0)
        return [float(v) for v in out]

    def direct_derivative(self, t: np.ndarray | float, order: int = 0, *, left: bool = False) -> np.ndarray:
        """The ``order``-th derivative by the global sum Σ c_k R_{m_k−order}(t − t_k)."""
        t_arr = np.asarray(t, dtype=float)
        flat = np.atleast_1d(t_arr).ravel()
        out = np.full(flat.shape, self.initial if order == 0 else 0.0)
        if self.times.size:
            out += self._ramps(flat[:, None] - self.times[None, :], order, left) @ self.coefficients
        return out.reshape(t_arr.shape) if t_arr.ndim else out[0]

    def _ramps(self, x: np.ndarray, order: int, left: bool = False) -> np.ndarray:
        """R_{m_k − order}(x[:, k]) for every knot k (zero where m_k < order)."""
        power = self.orders - order
        active = (x > 0) if left else (x >= 0)
        active &= power >= 0
        safe = np.where(active, x, 0.0)
        p = np.maximum(power, 0)
        return np.where(active, safe**p / _FACTORIAL[p], 0.0)

    @cached_property
    def _table(self) -> tuple[np.ndarray, np.ndarray]:
        """Breakpoints τ_i and right-limit derivatives d[i, r] = p^{(r)}(τ_i⁺), r = 0..max order.

        d_i = Σ_{k ≤ i} S(τ_i − τ_k) J_k, with J_k the jumps at τ_k (``initial`` among τ_0's) and S(h) the
        Taylor shift (S(h)[r, r + e] = h^e/e!, S(a)S(b) = S(a + b)): up to ``_WALK_KNOTS`` knots by a walk from
        one breakpoint to the next (:meth:`_walked_table`), beyond in blocks (the sum direct inside each, over
        arrays, and one shift per block carrying the state at a block's last breakpoint to the next), so no shift
        spans more than a block of knot intervals.
        """
        top = int(self.orders.max()) if self.orders.size else 0
        if self.times.size == 0:
            return np.zeros(0), np.zeros((0, top + 1))
        if self.times.size <= _WALK_KNOTS:
            return self._walked_table(top)
        order = np.argsort(self.times, kind="stable")
        times = self.times[order]
        new = np.empty(times.size, dtype=bool)
        new[0], new[1:] = True, times[1:] != times[:-1]
        taus, at = times[new], np.cumsum(new) - 1
        width = top + 1
        jumps = np.bincount(at * width + self.orders[order], self.coefficients[order], taus.size * width)
        jumps = jumps.reshape(taus.size, width)
        jumps[0, 0] += self.initial
        return taus, _prefix_shift_sum(taus, jumps)

    def _walked_table(self, top: int) -> tuple[np.ndarray, np.ndarray]:
        """The table by a walk over the knots in time order: the Taylor vector carried from one breakpoint
        to the next (exact polynomial shift), each knot adding its jump. A point move's few knots take this
        path, bit for bit what they always gave."""
        order = np.argsort(self.times, kind="stable")
        times = self.times[order].tolist()
        orders = self.orders[order].tolist()
        coefficients = self.coefficients[order].tolist()
        fact = [float(math.factorial(k)) for k in range(top + 1)]
        state = [self.initial] + [0.0] * top
        taus: list[float] = []
        rows: list[list[float]] = []
        i, n = 0, len(times)
        while i < n:
            t = times[i]
            if taus:
                h = t - taus[-1]
                state = [sum(state[j] * h ** (j - r) / fact[j - r] for j in range(r, top + 1)) for r in range(top + 1)]
            while i < n and times[i] == t:
                state[orders[i]] += coefficients[i]
                i += 1
            taus.append(t)
            rows.append(list(state))
        return np.array(taus), np.array(rows)

    def derivative(self, t: np.ndarray | float, order: int = 0, *, left: bool = False) -> np.ndarray:
        """The ``order``-th derivative at ``t`` (right limits unless ``left``).

        Evaluated from the local Taylor expansion on each interval between knots
        (p(t) = Σ_r d_{i,r}(t − τ_i)^r/r!), which costs O(len(t)·order) and keeps the
        arguments small.
        """
        if isinstance(t, (float, int)) and not isinstance(t, bool):  # one instant: plain Python
            return self.values_at(float(t), order + 1, left=left)[order]
        t_arr = np.asarray(t, dtype=float)
        if t_arr.size <= 8:  # a few points: the global sum is cheaper than building the table
            return self.direct_derivative(t_arr, order, left=left)
        tau, d = self._table
        flat = np.atleast_1d(t_arr).ravel()
        top = d.shape[1] - 1
        before = self.initial if order == 0 else 0.0
        if tau.size == 0 or order > top:
            out = np.full(flat.shape, before)
            return out.reshape(t_arr.shape) if t_arr.ndim else out[0]
        idx = np.searchsorted(tau, flat, side="left" if left else "right") - 1
        valid = idx >= 0
        i = np.where(valid, idx, 0)
        x = flat - tau[i]
        rows = d[i]
        acc = rows[:, top].copy()
        for r in range(top - 1, order - 1, -1):  # Horner in x with 1/(r − order + 1) factors
            acc = rows[:, r] + x * acc / (r - order + 1)
        out = np.where(valid, acc, before)
        return out.reshape(t_arr.shape) if t_arr.ndim else out[0]

    @cached_property
    def _horner(self) -> np.ndarray:
        """h[q, j, i] = d_{i,q+j}/j!: Taylor coefficients of derivative q on interval i (zero-padded)."""
        tau, d = self._table
        top = d.shape[1] - 1
        out = np.zeros((top + 1, top + 1, tau.size))
        for q in range(top + 1):
            for j in range(top + 1 - q):
                out[q, j] = d[:, q + j] / _FACTORIAL[j]
        return out

    def derivatives(self, t: np.ndarray, count: int = 4) -> np.ndarray:
        """Derivatives 0..count−1 at ``t`` (right limits), shape (count, len(t)); one table lookup for all."""
        flat = np.atleast_1d(np.asarray(t, dtype=float)).ravel()
        if flat.size <= 8:
            return np.stack([self.direct_derivative(flat, r) for r in range(count)])
        tau, d = self._table
        top = d.shape[1] - 1
        out = np.zeros((count, flat.size))
        out[0] = self.initial
        if tau.size == 0:
            return out
        idx = np.searchsorted(tau, flat, side="right") - 1
        valid = idx >= 0
        all_valid = bool(valid[0]) if flat.size and bool(np.all(flat[1:] >= flat[:-1])) else bool(valid.all())
        i = idx if all_valid else np.where(valid, idx, 0)
        x = flat - tau[i]
        h = self._horner
        for q in range(min(count, top + 1)):
            acc = h[q, top - q].take(i)
            for j in range(top - q - 1, -1, -1):
                acc *= x
                acc += h[q, j].take(i)
            out[q] = acc if all_valid else np.where(valid, acc, out[q])
        return out

    def state(self, t: float, *, left: bool = False) -> tuple[float, float, float, float]:
        """(p, v, a, j) at ``t``."""
        return tuple(self.values_at(float(t), 4, left=left))  # type: ignore[return-value]

    def scaled(self, factor: float, offset: float = 0.0) -> "KnotProfile":
        """factor·p(t) + offset."""
        return KnotProfile(self.initial * factor + offset, self.times, self.orders, self.coefficients * factor)

    def delayed(self, delay: float, weight: float = 1.0) -> "KnotProfile":
        """weight·(p(t − delay) − p0) knots only (initial value 0): a building block for filters."""
        return KnotProfile(0.0, self.times + delay, self.orders, self.coefficients * weight)

    def truncated(self, t_cut: float) -> "KnotProfile":
        """The same profile with the knots at or after ``t_cut`` removed."""
        keep = self.times < t_cut
        return KnotProfile(self.initial, self.times[keep], self.orders[keep], self.coefficients[keep])

    def compacted(self, t_c: float) -> "KnotProfile":
        """Equal to this profile from ``t_c`` on, its knots before ``t_c`` folded into one jump per
        order at ``t_c`` (the Taylor state there): the knot count stays bounded under preemptions.

        Before ``t_c`` it holds ``initial``; use it where nothing reads the profile before ``t_c``.
        """
        early = self.times < t_c
        top = int(self.orders[early].max()) if early.any() else 0
        if int(early.sum()) <= top + 1:
            return self
        state = self.truncated(t_c).values_at(float(t_c), top + 1)
        folded = [(float(t_c), 0, state[0] - self.initial)] + [(float(t_c), r, state[r]) for r in range(1, top + 1)]
        later = list(zip(self.times[~early].tolist(), self.orders[~early].tolist(), self.coefficients[~early].tolist()))
        return KnotProfile.build(self.initial, folded + later)

    @staticmethod
    def concatenate(initial: float, parts: list["KnotProfile"]) -> "KnotProfile":
        """initial + the knots of every part (their ``initial`` values are ignored)."""
        if not parts:
            return KnotProfile(float(initial), np.zeros(0), np.zeros(0, dtype=int), np.zeros(0))
        return KnotProfile.from_arrays(
            initial,
            np.concatenate([p.times for p in parts]),
            np.concatenate([p.orders for p in parts]),
            np.concatenate([p.coefficients for p in parts]),
        )

    def closed(self, t_end: float, target: float, max_order: int = 3) -> "KnotProfile":
        """Append knots at ``t_end`` that make the profile exactly ``target`` at rest from ``t_end`` on.

        The jumps are the (round-off sized) residual p − target, v, a, j at ``t_end``.
        """
        values = self.values_at(float(t_end), max_order + 1)
        extra = [(t_end, r, -(values[r] - (target if r == 0 else 0.0))) for r in range(max_order, -1, -1)]
        return KnotProfile.build(self.initial, self.knots() + extra)
