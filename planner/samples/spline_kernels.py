"""Compiled B-spline kernels (numba) for the least-squares reconstruction of logs.

* :func:`bspline_basis` -- the p + 1 B-splines nonzero at each x and their derivatives, by the
  NURBS Book's algorithm A2.3 (Piegl & Tiller, "DersBasisFuns"); tested equal to scipy's
  ``BSpline`` derivatives of unit coefficient vectors (``tests/trajectories/test_spline_kernels.py``);
* :func:`bspline_sum` -- the spline's derivatives from those values and its coefficients;
* :func:`bspline_variance` -- the variance d^T Sigma d of each derivative from the band of a
  coefficient covariance (tied coefficients summed);
* :func:`lsq_residual` -- the least-squares residual sum of squares of a spline fit to samples
  (of q and its given derivatives), by Givens rotations of each sample's rows into the banded
  triangular factor (FITPACK's scheme, O(samples p^2), no design matrix built): the model
  comparisons of :mod:`.jumps` make many such fits; tested equal to ``numpy.linalg.lstsq``;
* :class:`BandQR`, :func:`inverse_band` -- a least-squares spline by Givens rotations into its
  banded triangular factor (FITPACK's scheme again, several right-hand sides, tied coefficients,
  the samples added in blocks), and the band of the inverse normal matrix (Takahashi's
  recursion) from that factor.

The basis, the sums and the variances (independent per sample) run on one thread per core from
512 samples on (``dynamics.compiled.split_over_threads``); the residual is one sequential pass
(a window's fit). Compiled code is cached on disk as the other kernels are.
"""

from __future__ import annotations

import math

import numpy as np

from dynamics.compiled import split_over_threads
from dynamics.native import njit

__all__ = ["BandQR", "bspline_basis", "bspline_variance", "bspline_sum", "inverse_band",
           "lsq_residual"]

_JIT = dict(cache=True, nogil=True, error_model="numpy")


@njit(**_JIT)
def _span(u, knots, p):
    """The last s in [p, n-1] with knots[s] <= u (right-continuous at a knot)."""
    lo, hi = p, len(knots) - p - 2
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if knots[mid] <= u:
            lo = mid
        else:
            hi = mid - 1
    return lo


@njit(**_JIT)
def _basis_at(u, knots, p, order, ndu, a, left, right, out):
    """out[k, j] = B_{s-p+j}^(k)(u), k = 0..order (zero above p), for u in the knots' span;
    returns the span s (the last s in [p, n-1] with knots[s] <= u: right-continuous)."""
    K = min(order, p)
    s = _span(u, knots, p)
    ndu[0, 0] = 1.0
    for j in range(1, p + 1):
        left[j] = u - knots[s + 1 - j]
        right[j] = knots[s + j] - u
        saved = 0.0
        for r in range(j):
            ndu[j, r] = right[r + 1] + left[j - r]  # knot differences (lower triangle)
            temp = ndu[r, j - 1] / ndu[j, r]
            ndu[r, j] = saved + right[r + 1] * temp  # basis values (upper triangle)
            saved = left[j - r] * temp
        ndu[j, j] = saved
    for j in range(p + 1):
        out[0, j] = ndu[j, p]
    for r in range(p + 1):  # derivatives: differences of the lower-degree values
        s1, s2 = 0, 1
        a[0, 0] = 1.0
        for k in range(1, K + 1):
            d = 0.0
            rk, pk = r - k, p - k
            if r >= k:
                a[s2, 0] = a[s1, 0] / ndu[pk + 1, rk]
                d = a[s2, 0] * ndu[rk, pk]
            j1 = 1 if rk >= -1 else -rk
            j2 = k - 1 if r - 1 <= pk else p - r
            for j in range(j1, j2 + 1):
                a[s2, j] = (a[s1, j] - a[s1, j - 1]) / ndu[pk + 1, rk + j]
                d += a[s2, j] * ndu[rk + j, pk]
            if r <= pk:
                a[s2, k] = -a[s1, k - 1] / ndu[pk + 1, r]
                d += a[s2, k] * ndu[r, pk]
            out[k, r] = d
            s1, s2 = s2, s1
    factor = float(p)
    for k in range(1, order + 1):
        for j in range(p + 1):
            out[k, j] = out[k, j] * factor if k <= K else 0.0
        factor *= p - k
    return s


@njit(**_JIT)
def _bspline_basis(x, knots, p, order, first, out, start, stop):
    n = len(knots) - p - 1
    ndu = np.empty((p + 1, p + 1))
    a = np.empty((2, p + 1))
    left = np.empty(p + 1)
    right = np.empty(p + 1)
    for i in range(start, stop):
        u = min(max(x[i], knots[p]), knots[n])
        first[i] = _basis_at(u, knots, p, order, ndu, a, left, right, out[i]) - p


def bspline_basis(x: np.ndarray, knots: np.ndarray, degree: int, order: int) -> tuple[np.ndarray, np.ndarray]:
    """The B-splines of ``degree`` p on clamped ``knots`` that are nonzero at each x (clipped to
    the knots' span; right-continuous at a knot), and their derivatives: (first (T,), values
    (T, order+1, p+1)) with values[i, k, j] = d^k/dx^k B_{first[i]+j}(x[i])."""
    x = np.ascontiguousarray(x, dtype=np.float64).ravel()
    knots = np.ascontiguousarray(knots, dtype=np.float64)
    first = np.empty(len(x), dtype=np.int64)
    out = np.empty((len(x), order + 1, degree + 1))
    split_over_threads(lambda start, stop: _bspline_basis(x, knots, int(degree), int(order), first, out,
                                                          start, stop), len(x))
    return first, out


@njit(**_JIT)
def _bspline_sum(first, values, coeffs, out, start, stop):
    for i in range(start, stop):
        for k in range(values.shape[1]):
            for c in range(coeffs.shape[1]):
                acc = 0.0
                for j in range(values.shape[2]):
                    acc += values[i, k, j] * coeffs[first[i] + j, c]
                out[i, k, c] = acc


def bspline_sum(first: np.ndarray, values: np.ndarray, coeffs: np.ndarray) -> np.ndarray:
    """s^(k)(x_i) = sum_j values[i, k, j] coeffs[first[i] + j]: (T, K+1, N) from
    :func:`bspline_basis` and the spline's coefficients (ncoef, N)."""
    coeffs = np.ascontiguousarray(coeffs, dtype=np.float64)
    out = np.empty((len(first), values.shape[1], coeffs.shape[1]))
    split_over_threads(lambda start, stop: _bspline_sum(first, values, coeffs, out, start, stop),
                       len(first))
    return out


@njit(**_JIT)
def _bspline_variance(first, values, free, band, out, start, stop):
    width = values.shape[2]
    d = np.empty(width)
    for i in range(start, stop):
        f0 = free[first[i]]
        span = free[first[i] + width - 1] - f0 + 1
        for k in range(values.shape[1]):
            for a in range(width):
                d[a] = 0.0
            for j in range(width):
                d[free[first[i] + j] - f0] += values[i, k, j]
            v = 0.0
            for a in range(span):
                if d[a] == 0.0:
                    continue
                row = 0.0
                for b in range(a + 1, span):
                    row += d[b] * band[f0 + a, b - a]
                v += d[a] * (d[a] * band[f0 + a, 0] + 2.0 * row)
            out[i, k] = max(v, 0.0)


def bspline_variance(first: np.ndarray, values: np.ndarray, free: np.ndarray, band: np.ndarray) -> np.ndarray:
    """Var(s^(k)(x_i)) = d^T Sigma d, d the basis of :func:`bspline_basis` with coefficient i
    mapped to free column ``free[i]`` (tied coefficients summed), Sigma symmetric banded:
    ``band`` (m, w+1) with band[a, o] = Sigma[a, a + o]: (T, K+1), clipped at zero."""
    free = np.ascontiguousarray(free, dtype=np.int64)
    band = np.ascontiguousarray(band, dtype=np.float64)
    out = np.empty((len(first), values.shape[1]))
    split_over_threads(lambda start, stop: _bspline_variance(first, values, free, band, out, start, stop),
                       len(first))
    return out


@njit(**_JIT)
def _lsq_residual(x, y, weights, knots, p):
    n = len(knots) - p - 1
    w = p + 1
    orders = y.shape[1]
    ndu = np.empty((w, w))
    a = np.empty((2, w))
    left = np.empty(w)
    right = np.empty(w)
    values = np.empty((orders, w))
    row = np.empty(w)
    R = np.zeros(n * w)  # R[c * w + o]: the triangular factor's entry (c, c + o)
    z = np.zeros(n)
    used = np.zeros(n, dtype=np.bool_)
    chi2 = 0.0
    for i in range(len(x)):
        u = min(max(x[i], knots[p]), knots[n])
        first = _basis_at(u, knots, p, orders - 1, ndu, a, left, right, values) - p
        for g in range(orders):
            scale = weights[g]
            if scale == 0.0:
                continue
            for j in range(w):
                row[j] = values[g, j] * scale
                if g == 0 and row[j] != 0.0:
                    used[first + j] = True
            rest = y[i, g] * scale
            for j in range(w):  # rotate the row (row | y) into R, column by column
                piv = row[j]
                if piv == 0.0:
                    continue
                base = (first + j) * w
                diag = R[base]
                if diag == 0.0:  # an empty row of R takes the sample's row
                    for o in range(w - j):
                        R[base + o] = row[j + o]
                    z[first + j] = rest
                    rest = 0.0
                    break
                r = math.sqrt(diag * diag + piv * piv)
                cos, sin = diag / r, piv / r
                R[base] = r
                for o in range(1, w - j):
                    upper, lower = R[base + o], row[j + o]
                    R[base + o] = cos * upper + sin * lower
                    row[j + o] = cos * lower - sin * upper
                upper = z[first + j]
                z[first + j] = cos * upper + sin * rest
                rest = cos * rest - sin * upper
            chi2 += rest * rest
    return chi2, np.count_nonzero(used)


def lsq_residual(x: np.ndarray, y: np.ndarray, knots: np.ndarray, degree: int,
                 weights: np.ndarray | None = None) -> tuple[float, int]:
    """min_c sum_i sum_g w_g^2 (s_c^(g)(x_i) - y_(i,g))^2 over splines s_c of ``degree`` on
    ``knots`` (x clipped to their span), y (n,) or (n, G+1) the values of orders 0..G with
    ``weights`` (G+1,) (default 1), and the number of B-splines nonzero at some x (the fit's
    parameters)."""
    y = np.asarray(y, dtype=np.float64)
    y = y[:, None] if y.ndim == 1 else y
    weights = np.ones(y.shape[1]) if weights is None else np.asarray(weights, dtype=np.float64)
    chi2, used = _lsq_residual(np.ascontiguousarray(x, dtype=np.float64), np.ascontiguousarray(y),
                               np.ascontiguousarray(weights), np.ascontiguousarray(knots, dtype=np.float64),
                               int(degree))
    return float(chi2), int(used)


@njit(**_JIT)
def _inverse_band(factor, band):
    w = factor.shape[0] - 1
    m = factor.shape[1]
    for i in range(m - 1, -1, -1):
        d = factor[0, i]
        inv_d = 1.0 / (d * d)
        n = min(w, m - 1 - i)
        # Sigma[i, i+o] = -sum_k L[i+k, i] Sigma[i+k, i+o] (k = 1..n), L unit lower
        for o in range(1, n + 1):
            acc = 0.0
            for k in range(1, n + 1):
                a, b = i + k, i + o
                s = band[a, b - a] if b >= a else band[b, a - b]
                acc += factor[k, i] / d * s
            band[i, o] = -acc
        acc = 0.0
        for k in range(1, n + 1):
            acc += factor[k, i] / d * band[i, k]
        band[i, 0] = inv_d - acc


def inverse_band(factor: np.ndarray) -> np.ndarray:
    """S (m, w+1) with S[i, o] = (A^-1)[i, i + o] from the lower banded Cholesky factor
    ``factor`` (w+1, m) of A (Takahashi's recursion: with A = L D L^T, L unit lower,
    Sigma_ij = delta_ij / d_i - sum_(k>i) L_ki Sigma_kj, only ever inside the band)."""
    factor = np.ascontiguousarray(factor, dtype=np.float64)
    band = np.zeros((factor.shape[1], factor.shape[0]))
    _inverse_band(factor, band)
    return band


@njit(**_JIT)
def _band_qr(first, values, y, weights, free, m, R, z, chi2):
    """Givens rotations of every sample's rows (orders g, weight w_g; coefficients mapped to
    free ones) into the upper band R (m, w) and the rotated right-hand sides z (m, C); chi2 (C,)
    gathers what no coefficient can fit."""
    w = R.shape[1]
    width = values.shape[2]
    columns = y.shape[2]
    row = np.zeros(w)
    rest = np.zeros(columns)
    for s in range(len(first)):
        for g in range(values.shape[1]):
            scale = weights[g]
            if scale == 0.0:
                continue
            start = free[first[s]]
            for j in range(w):
                row[j] = 0.0
            for j in range(width):
                row[free[first[s] + j] - start] += values[s, g, j] * scale
            for c in range(columns):
                rest[c] = y[s, g, c] * scale
            for j in range(w):
                piv = row[j]
                if piv == 0.0:
                    continue
                i = start + j
                if i >= m:
                    break
                diag = R[i, 0]
                if diag == 0.0:  # an empty row of R takes the sample's row
                    for o in range(w - j):
                        R[i, o] = row[j + o]
                    for c in range(columns):
                        z[i, c] = rest[c]
                        rest[c] = 0.0
                    break
                r = math.sqrt(diag * diag + piv * piv)
                cos, sin = diag / r, piv / r
                R[i, 0] = r
                for o in range(1, w - j):
                    upper, lower = R[i, o], row[j + o]
                    R[i, o] = cos * upper + sin * lower
                    row[j + o] = cos * lower - sin * upper
                for c in range(columns):
                    upper = z[i, c]
                    z[i, c] = cos * upper + sin * rest[c]
                    rest[c] = cos * rest[c] - sin * upper
            for c in range(columns):
                chi2[c] += rest[c] * rest[c]


@njit(**_JIT)
def _back_substitute(R, z, out):
    m, w = R.shape
    for c in range(z.shape[1]):
        for i in range(m - 1, -1, -1):
            acc = z[i, c]
            for o in range(1, min(w, m - i)):
                acc -= R[i, o] * out[i + o, c]
            out[i, c] = acc / R[i, 0]


class BandQR:
    """A least-squares spline's banded QR, samples added in blocks (:meth:`add`: the same
    rotations in the same order as one pass over all of them, memory for one block only),
    then :meth:`solve`d: ``m`` free coefficients, basis ``width`` p + 1, ``columns`` right-hand
    sides sharing the weights; by Givens rotations into the banded triangular factor
    (conditioned as the problem, not squared as normal equations are)."""

    def __init__(self, m: int, width: int, columns: int) -> None:
        self.m, self.width = int(m), int(width)
        self.R = np.zeros((self.m, self.width))
        self.z = np.zeros((self.m, columns))
        self.chi2 = np.zeros(columns)

    def add(self, first: np.ndarray, values: np.ndarray, y: np.ndarray, weights: np.ndarray,
            free: np.ndarray) -> None:
        """Rotate samples with basis (``first``, ``values``) of :func:`bspline_basis` (orders
        0..G), data y (T, G+1, C), weights (G+1,) per order and the map ``free`` into the factor."""
        _band_qr(np.ascontiguousarray(first, dtype=np.int64), np.ascontiguousarray(values, dtype=np.float64),
                 np.ascontiguousarray(y, dtype=np.float64), np.ascontiguousarray(weights, dtype=np.float64),
                 np.ascontiguousarray(free, dtype=np.int64), self.m, self.R, self.z, self.chi2)

    def solve(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(coefficients (m, C), the factor's lower band (w, m): L = R^T, A = L L^T, the
        residual sum of squares (C,)); coefficients no sample reaches get a tiny prior."""
        R, m, width = self.R, self.m, self.width
        top = np.abs(R[:, 0]).max() if m else 1.0
        tiny = np.abs(R[:, 0]) < 1e-12 * top  # coefficients no sample reaches: a tiny prior
        R[tiny, 0] = 1e-12 * top
        R[tiny, 1:] = 0.0
        coeffs = np.empty_like(self.z)
        _back_substitute(R, self.z, coeffs)
        lower = np.zeros((width, m))
        for o in range(width):
            lower[o, :m - o] = R[:m - o, o]
        return coeffs, lower, self.chi2

