"""Elementwise 3x3 linear algebra over leading batch axes.

Written out component by component (no matmul/LAPACK), so that a batch of
trials gives bit-identical results to the same trials one at a time.
Matrices are ``(..., 3, 3)``, vectors ``(..., 3)``.
"""

from __future__ import annotations

import numpy as np


def matvec(m: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``m @ v`` for ``(..., 3, 3)`` and ``(..., 3)``."""
    return np.stack(
        [m[..., i, 0] * v[..., 0] + m[..., i, 1] * v[..., 1] + m[..., i, 2] * v[..., 2]
         for i in range(3)], axis=-1)


def tmatvec(m: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``m.T @ v`` for ``(..., 3, 3)`` and ``(..., 3)``."""
    return np.stack(
        [m[..., 0, i] * v[..., 0] + m[..., 1, i] * v[..., 1] + m[..., 2, i] * v[..., 2]
         for i in range(3)], axis=-1)


def solve_sym(a: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Solve ``a x = v`` for symmetric positive-definite ``a`` ``(..., 3, 3)`` by cofactors."""
    a00, a01, a02 = a[..., 0, 0], a[..., 0, 1], a[..., 0, 2]
    a11, a12, a22 = a[..., 1, 1], a[..., 1, 2], a[..., 2, 2]
    c00 = a11 * a22 - a12 * a12
    c01 = a02 * a12 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    c11 = a00 * a22 - a02 * a02
    c12 = a01 * a02 - a00 * a12
    c22 = a00 * a11 - a01 * a01
    det = a00 * c00 + a01 * c01 + a02 * c02
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    return np.stack((c00 * x + c01 * y + c02 * z, c01 * x + c11 * y + c12 * z,
                     c02 * x + c12 * y + c22 * z), axis=-1) / det[..., None]


def jjt(j: np.ndarray) -> np.ndarray:
    """``J @ J.T`` ``(..., 3, 3)``."""
    rows = [[j[..., i, 0] * j[..., k, 0] + j[..., i, 1] * j[..., k, 1] + j[..., i, 2] * j[..., k, 2]
             for k in range(3)] for i in range(3)]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def norm(v: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis of size 3."""
    return np.sqrt(v[..., 0] * v[..., 0] + v[..., 1] * v[..., 1] + v[..., 2] * v[..., 2])
