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
each instead of a least-squares problem over all the window's rows; :func:`break_residuals` solves
those small problems (the left side's factor and the right side's rows, with the one-sided
terms), many at once, by the same rotations.

Conditioned as the problem (rotations, not normal equations). Cached on disk as the other
kernels are.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["break_residuals", "prefix_factors"]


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
def _breaks(RL, zL, chiL, RR, zR, chiR, u, degree, taus, C, exponents, factor, out):
    p, M, n = degree + 1, exponents.shape[1], len(u)
    w = p + M
    R, z, row = np.zeros((w, w)), np.zeros(w), np.empty(w)
    terms, monomial, power = np.empty((p, M)), np.empty((p, M)), np.empty(p)
    for t in range(len(taus)):
        tau = taus[t]
        s = np.searchsorted(u, tau)  # samples with u < tau on the left
        power[0] = 1.0
        for e in range(1, p):
            power[e] = power[e - 1] * -tau
        for j in range(p):
            for m in range(M):
                monomial[j, m] = power[exponents[j, m]] * factor[j, m]
        for i in range(p):  # Legendre coefficients of (u - tau)^m / m!
            for m in range(M):
                acc = 0.0
                for j in range(p):
                    acc += C[i, j] * monomial[j, m]
                terms[i, m] = acc
        R[:] = 0.0
        z[:] = 0.0
        for i in range(p):  # the left side's factor as it is
            for o in range(i, p):
                R[i, o] = RL[s, i, o]
            z[i] = zL[s, i]
        acc = chiL[s, degree] + chiR[n - s, degree]
        for i in range(p):  # the right side's rows: its polynomial and the one-sided terms
            for o in range(p):
                row[o] = RR[n - s, i, o]
            for m in range(M):
                v = 0.0
                for o in range(i, p):
                    v += RR[n - s, i, o] * terms[o, m]
                row[p + m] = v
            rest = _rotate_in(R, z, row, zR[n - s, i])
            acc += rest * rest
        out[t] = acc


def break_residuals(left, right, u: np.ndarray, degree: int, taus: np.ndarray, terms) -> np.ndarray:
    """(T,) chi^2 of the break at each of ``taus`` (module docstring): ``left``, ``right`` the
    factors (R, z, residual per degree (n + 1, p)) of the prefixes and of the reversed
    suffixes, ``u`` the samples, ``terms`` (C, exponents, factor): the Legendre coefficients of
    the one-sided terms (u - tau)^m / m! as sum_j C[:, j] (-tau)^exponents[j, m] factor[j, m]."""
    out = np.empty(len(taus))
    C, exponents, factor = terms
    _breaks(left[0], left[1], left[2], right[0], right[1], right[2], np.ascontiguousarray(u, dtype=np.float64),
            int(degree), np.ascontiguousarray(taus, dtype=np.float64), np.ascontiguousarray(C[:degree + 1, :degree + 1]),
            np.ascontiguousarray(exponents, dtype=np.int64), np.ascontiguousarray(factor), out)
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
