"""Plain-float algebra for the small matrices of the models: 2×2 operational-space terms, 3×3 discretisations.

Matrices are tuples of rows, vectors tuples. The FMUs run these at every step in any Python host, with the standard
library only: for 2×2 and 3×3 problems plain floats are also several times faster than numpy's per-call overhead.
"""

from __future__ import annotations

import math
from typing import Sequence

Vector = tuple[float, ...]
Matrix = tuple[tuple[float, ...], ...]


def mat_vec(A: Sequence[Sequence[float]], v: Sequence[float]) -> Vector:
    """A v."""
    return tuple(sum(a * b for a, b in zip(row, v)) for row in A)


def mat_mul(A: Sequence[Sequence[float]], B: Sequence[Sequence[float]]) -> Matrix:
    """A B."""
    columns = tuple(zip(*B))
    return tuple(tuple(sum(a * b for a, b in zip(row, col)) for col in columns) for row in A)


def transpose(A: Sequence[Sequence[float]]) -> Matrix:
    """Aᵀ."""
    return tuple(tuple(col) for col in zip(*A))


def inverse2(A: Sequence[Sequence[float]]) -> Matrix:
    """The inverse of a 2×2 matrix; ZeroDivisionError when it is singular."""
    (a, b), (c, d) = A
    det = a * d - b * c
    return ((d / det, -b / det), (-c / det, a / det))


def add(*vectors: Sequence[float]) -> Vector:
    """The element-wise sum of vectors of one length."""
    return tuple(sum(values) for values in zip(*vectors))


def scale(factor: float, v: Sequence[float]) -> Vector:
    """factor · v."""
    return tuple(factor * x for x in v)


def expm(A: Sequence[Sequence[float]]) -> Matrix:
    """The matrix exponential e^A of a small square matrix, by scaling and squaring a Taylor series.

    A is scaled by 2^-s until its 1-norm is at most 1/4; 18 Taylor terms then leave a truncation error below 1e-23
    of the norm, and s squarings undo the scaling. Accurate to rounding for the well-conditioned 3×3 blocks of the
    zero-order-hold discretisations (checked against scipy.linalg.expm in the tests).
    """
    n = len(A)
    norm = max(sum(abs(A[i][j]) for i in range(n)) for j in range(n))
    squarings = max(0, math.ceil(math.log2(norm / 0.25))) if norm > 0.25 else 0
    factor = 2.0**-squarings
    scaled = tuple(tuple(factor * a for a in row) for row in A)
    identity = tuple(tuple(1.0 if i == j else 0.0 for j in range(n)) for i in range(n))
    result, term = identity, identity
    for k in range(1, 19):
        term = tuple(tuple(x / k for x in row) for row in mat_mul(term, scaled))
        result = tuple(tuple(r + t for r, t in zip(rr, tr)) for rr, tr in zip(result, term))
    for _ in range(squarings):
        result = mat_mul(result, result)
    return result
