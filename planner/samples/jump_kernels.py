"""Compiled kernel (numba) of the jump tests (:mod:`planner.samples.jumps`): the least-squares
triangular factor of every prefix of a window's samples.

:func:`prefix_factors` rotates the rows of one sample after another (q and its given
derivatives, weighted) into the upper-triangular factor R of a dense polynomial design by
Givens rotations (as FITPACK's banded scheme in :mod:`.spline_kernels`, here dense: a
polynomial, every column nonzero) and keeps the state after each sample: R, the rotated data
z and the residual sum of squares. For the first s samples, ||A c - y||^2 = ||R c - z||^2 + rss
for every coefficient vector c; with the columns ordered by degree, the fit of degree d uses the
leading (d + 1) x (d + 1) block, and its residual is rss + sum_(i > d) z_i^2. So one pass gives
the fits of every degree on every prefix (and, on the reversed samples, every suffix): the
models of a window's break, which differ only in where the samples split, cost a small solve
each instead of a least-squares problem over all the window's rows; :func:`residuals` solves
those small problems (a few dozen rows), many at once, by the same rotations.

Conditioned as the problem (rotations, not normal equations). Cached on disk as the other
kernels are.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["prefix_factors", "residuals"]


_JIT = dict(cache=True, nogil=True, error_model="numpy")


@njit(**_JIT)
def _rotate_in(R, z, row, rest):
    """Rotate one weighted row (``row`` its design, scratch; ``rest`` its datum) into the upper
    triangular R (p, p) and the rotated data z (p,); returns the datum's residual left over."""
    p = len(row)
    for i in range(p):
        piv = row[i]
        if piv == 0.0:
            continue
        diag = R[i, i]
        if diag == 0.0:  # an empty row of R takes the sample's row
            for o in range(i, p):
                R[i, o] = row[o]
            z[i] = rest
            return 0.0
        r = math.sqrt(diag * diag + piv * piv)
        cos, sin = diag / r, piv / r
        R[i, i] = r
        for o in range(i + 1, p):
            upper, lower = R[i, o], row[o]
            R[i, o] = cos * upper + sin * lower
            row[o] = cos * lower - sin * upper
        upper = z[i]
        z[i] = cos * upper + sin * rest
        rest = cos * rest - sin * upper
    return rest


@njit(**_JIT)
def _prefix_factors(rows, y, R, z, rss):
    n, orders, p = rows.shape
    row = np.empty(p)
    for s in range(n):
        R[s + 1] = R[s]
        z[s + 1] = z[s]
        acc = rss[s]
        for g in range(orders):
            row[:] = rows[s, g]
            rest = _rotate_in(R[s + 1], z[s + 1], row, y[s, g])
            acc += rest * rest
        rss[s + 1] = acc


@njit(**_JIT)
def _residuals(a, b, out):
    count, m, p = a.shape
    R, z, row = np.zeros((p, p)), np.zeros(p), np.empty(p)
    for t in range(count):
        R[:] = 0.0
        z[:] = 0.0
        acc = 0.0
        for i in range(m):
            row[:] = a[t, i]
            rest = _rotate_in(R, z, row, b[t, i])
            acc += rest * rest
        out[t] = acc


def residuals(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(T,) the least-squares residual sums of squares min_x ||a_t x - b_t||^2 of T small
    problems, a (T, m, p), b (T, m), by the same rotations."""
    out = np.empty(a.shape[0])
    _residuals(np.ascontiguousarray(a, dtype=np.float64), np.ascontiguousarray(b, dtype=np.float64), out)
    return out


def prefix_factors(rows: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The least-squares factors of every prefix of the samples (module docstring): ``rows``
    (n, G+1, p) the weighted design rows of each sample's orders, ``y`` (n, G+1) the weighted
    data. Returns R (n + 1, p, p) upper triangular, z (n + 1, p) and rss (n + 1,), index s
    the state after the first s samples (s = 0: nothing)."""
    n, _, p = rows.shape
    R, z, rss = np.zeros((n + 1, p, p)), np.zeros((n + 1, p)), np.zeros(n + 1)
    _prefix_factors(np.ascontiguousarray(rows, dtype=np.float64), np.ascontiguousarray(y, dtype=np.float64),
                    R, z, rss)
    return R, z, rss
