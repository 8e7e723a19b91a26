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
terms), many at once, by the same rotations, and :func:`least_break` the least of them over
an interval of tau (Brent's bounded search, as scipy's, in one compiled call).

Conditioned as the problem (rotations, not normal equations). Cached on disk as the other
kernels are.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["break_residuals", "least_break", "prefix_factors"]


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
def _break_at(tau, RL, zL, chiL, RR, zR, chiR, u, degree, C, exponents, factor, R, z, row, terms, monomial, power):
    """chi^2 of the break at tau: the left side's factor as it is, the right side's rows (its
    polynomial and the one-sided terms) rotated in."""
    p, M, n = degree + 1, exponents.shape[1], len(u)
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
    for i in range(p):
        for o in range(i, p):
            R[i, o] = RL[s, i, o]
        z[i] = zL[s, i]
    acc = chiL[s, degree] + chiR[n - s, degree]
    for i in range(p):
        for o in range(p):
            row[o] = RR[n - s, i, o]
        for m in range(M):
            v = 0.0
            for o in range(i, p):
                v += RR[n - s, i, o] * terms[o, m]
            row[p + m] = v
        rest = _rotate_in(R, z, row, zR[n - s, i])
        acc += rest * rest
    return acc


@njit(**_JIT)
def _breaks(RL, zL, chiL, RR, zR, chiR, u, degree, taus, C, exponents, factor, bounds, out):
    p, M = degree + 1, exponents.shape[1]
    R, z, row = np.zeros((p + M, p + M)), np.zeros(p + M), np.empty(p + M)
    terms, monomial, power = np.empty((p, M)), np.empty((p, M)), np.empty(p)
    args = (RL, zL, chiL, RR, zR, chiR, u, degree, C, exponents, factor, R, z, row, terms, monomial, power)
    if bounds[1] <= bounds[0]:
        for t in range(len(taus)):
            out[t] = _break_at(taus[t], *args)
        return
    # the minimum on [bounds]: Brent's bounded search as scipy.optimize.minimize_scalar(method=
    # "bounded") does it (golden sections and parabolic steps), xatol bounds[2]
    xatol, sqrt_eps, golden_mean = bounds[2], math.sqrt(2.2e-16), 0.5 * (3.0 - math.sqrt(5.0))
    a, b = bounds[0], bounds[1]
    fulc = a + golden_mean * (b - a)
    nfc, xf = fulc, fulc
    rat = e = 0.0
    fx = _break_at(xf, *args)
    num, fu = 1, np.inf
    ffulc = fnfc = fx
    xm = 0.5 * (a + b)
    tol1 = sqrt_eps * abs(xf) + xatol / 3.0
    tol2 = 2.0 * tol1
    while abs(xf - xm) > tol2 - 0.5 * (b - a):
        golden = True
        if abs(e) > tol1:
            golden = False
            r = (xf - nfc) * (fx - ffulc)
            q = (xf - fulc) * (fx - fnfc)
            pp = (xf - fulc) * q - (xf - nfc) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                pp = -pp
            q = abs(q)
            r = e
            e = rat
            if abs(pp) < abs(0.5 * q * r) and pp > q * (a - xf) and pp < q * (b - xf):
                rat = pp / q
                x = xf + rat
                if x - a < tol2 or b - x < tol2:
                    rat = tol1 * (np.sign(xm - xf) + (xm - xf == 0))
            else:
                golden = True
        if golden:
            e = a - xf if xf >= xm else b - xf
            rat = golden_mean * e
        x = xf + (np.sign(rat) + (rat == 0)) * max(abs(rat), tol1)
        fu = _break_at(x, *args)
        num += 1
        if fu <= fx:
            if x >= xf:
                a = xf
            else:
                b = xf
            fulc, ffulc = nfc, fnfc
            nfc, fnfc = xf, fx
            xf, fx = x, fu
        else:
            if x < xf:
                a = x
            else:
                b = x
            if fu <= fnfc or nfc == xf:
                fulc, ffulc = nfc, fnfc
                nfc, fnfc = x, fu
            elif fu <= ffulc or fulc == xf or fulc == nfc:
                fulc, ffulc = x, fu
        xm = 0.5 * (a + b)
        tol1 = sqrt_eps * abs(xf) + xatol / 3.0
        tol2 = 2.0 * tol1
        if num >= 500:
            break
    out[0], out[1] = fx, xf


def break_residuals(left, right, u: np.ndarray, degree: int, taus: np.ndarray, terms) -> np.ndarray:
    """(T,) chi^2 of the break at each of ``taus`` (module docstring): ``left``, ``right`` the
    factors (R, z, residual per degree (n + 1, p)) of the prefixes and of the reversed
    suffixes, ``u`` the samples, ``terms`` (C, exponents, factor): the Legendre coefficients of
    the one-sided terms (u - tau)^m / m! as sum_j C[:, j] (-tau)^exponents[j, m] factor[j, m]."""
    out = np.empty(len(taus))
    _call(left, right, u, degree, np.ascontiguousarray(taus, dtype=np.float64), terms, (0.0, 0.0, 0.0), out)
    return out


def least_break(left, right, u: np.ndarray, degree: int, bounds: tuple[float, float], terms,
                xatol: float = 1e-12) -> tuple[float, float]:
    """(chi^2, tau): the least chi^2 of the break (as :func:`break_residuals`) for tau in
    ``bounds``, by Brent's bounded search (scipy's ``minimize_scalar(method="bounded")``,
    compiled: one call)."""
    out = np.empty(2)
    _call(left, right, u, degree, np.empty(0), terms, (float(bounds[0]), float(bounds[1]), xatol), out)
    return float(out[0]), float(out[1])


def _call(left, right, u, degree, taus, terms, bounds, out) -> None:
    C, exponents, factor = terms
    _breaks(left[0], left[1], left[2], right[0], right[1], right[2], np.ascontiguousarray(u, dtype=np.float64),
            int(degree), taus, np.ascontiguousarray(C[:degree + 1, :degree + 1]),
            np.ascontiguousarray(exponents, dtype=np.int64), np.ascontiguousarray(factor), np.array(bounds), out)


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
