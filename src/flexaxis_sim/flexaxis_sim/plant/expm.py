"""Matrix exponential of small matrices: balancing, then scaling and squaring with the [13/13] Pade approximant.

The matrix is first balanced by an exact power-of-two diagonal similarity,
B = D^-1 M D (LAPACK gebal, scaling only), so that badly scaled closed loops
(forces in N next to positions in m) keep full relative accuracy; then
exp(M) = D exp(B) D^-1. The exponential of B is Higham's algorithm (SIAM J. Matrix Anal. Appl. 26(4), 2005), written
with numpy products and one ``numpy.linalg.solve``. It exists because
``scipy.linalg.expm``'s compiled Pade kernel stalls for milliseconds on a busy
2-core machine (its thread hand-off waits for a core), which dominated
frequency sweeps; the result agrees with ``scipy.linalg.expm`` (tested).

    s = max(0, ceil(log2(||A||_1 / theta_13))),  A <- A / 2^s,
    U = A [A6 (b13 A6 + b11 A4 + b9 A2) + b7 A6 + b5 A4 + b3 A2 + b1 I],
    V = A6 (b12 A6 + b10 A4 + b8 A2) + b6 A6 + b4 A4 + b2 A2 + b0 I,
    exp(A) = ((V - U)^-1 (V + U))^(2^s).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

_THETA_13 = 5.371920351148152
_B = (
    64764752532480000.0,
    32382376266240000.0,
    7771770303897600.0,
    1187353796428800.0,
    129060195264000.0,
    10559470521600.0,
    670442572800.0,
    33522128640.0,
    1323241920.0,
    40840800.0,
    960960.0,
    16380.0,
    182.0,
    1.0,
)


def expm(matrix: np.ndarray) -> np.ndarray:
    """exp(M) for a small square float matrix M."""
    balanced, (scale, _) = scipy.linalg.matrix_balance(np.asarray(matrix, dtype=float), permute=False, separate=True)
    return (_pade_expm(balanced) / scale[None, :]) * scale[:, None]


def _pade_expm(a: np.ndarray) -> np.ndarray:
    norm = float(np.max(np.sum(np.abs(a), axis=0))) if a.size else 0.0
    squarings = max(0, math.ceil(math.log2(norm / _THETA_13))) if norm > _THETA_13 else 0
    a = a / 2.0**squarings
    eye = np.eye(a.shape[0])
    a2 = a @ a
    a4 = a2 @ a2
    a6 = a2 @ a4
    b = _B
    u = a @ (a6 @ (b[13] * a6 + b[11] * a4 + b[9] * a2) + b[7] * a6 + b[5] * a4 + b[3] * a2 + b[1] * eye)
    v = a6 @ (b[12] * a6 + b[10] * a4 + b[8] * a2) + b[6] * a6 + b[4] * a4 + b[2] * a2 + b[0] * eye
    result = np.linalg.solve(v - u, v + u)
    for _ in range(squarings):
        result = result @ result
    return result
