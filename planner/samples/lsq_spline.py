"""Least-squares smoothing splines of logged samples, with their covariance.

A log gives q (and maybe q_dot, q_ddot) at times t_i, each value rounded (printed with d
significant digits) or noisy. The motion is reconstructed as the B-spline s(t) of degree p
(p >= K + 1 for a robot needing q^(K): q^(K) continuous) on a knot vector with spacing H far
coarser than the samples, minimising

    sum_g sum_i ((s^(g)(t_i) - y_g,i) / sigma_g)^2        (g = 0 .. G: the orders given)

per joint. The normal equations A c = b are banded (bandwidth p) and solved by a banded
Cholesky factorisation; the band of their inverse (the coefficient covariance, sigma-weighted,
Cov(c) = A^-1) follows from the factor by the Takahashi recursion in O(n p^2), and gives the
standard deviation of every derivative of the fit at any t: std(s^(k)(t)) =
sqrt(d_k(t)^T A^-1 d_k(t)), d_k(t) the k-th derivative of the basis at t, which has at most
p + 1 nonzeros (:meth:`SplineFit.std`). Memory and time are linear in the samples. Nothing here knows about dynamics; how
large H should be (the bias-variance balance of the limited signals) is decided by the limit
check (:mod:`planner.limits.logs`).

Ends: where the log rests at an end (:func:`rests`), the spline is tied to rest there (its
first / last p coefficients equal: derivatives 1..p-1 vanish at the end), so that the end does
not carry the large variance of an unconstrained boundary; otherwise the end is free and its
larger variance is reported as it is (nothing beyond the log is extrapolated).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.interpolate import BSpline
from scipy.linalg import cho_solve_banded, cholesky_banded

from .._validate import InputError
from .spline_kernels import bspline_basis, bspline_sum, bspline_variance, inverse_band, normal_band
from ..trajectories.pieces import PolynomialPieces

__all__ = ["WINDOW_COEFFICIENTS", "WINDOW_MARGIN", "SplineFit", "WindowedFit", "design", "designs",
           "fit_spline", "fit_windowed", "knot_vector", "rests"]


def knot_vector(t0: float, t1: float, spacing: float, degree: int,
                breaks: tuple[tuple[float, int], ...] = ()) -> np.ndarray:
    """Clamped knots on [t0, t1] [s]: interior spacing <= ``spacing``, ends of multiplicity
    degree + 1; ``breaks`` (time, k) add a knot of multiplicity degree - k + 1 at that time (C^(k-1) there), so
    that the k-th derivative may jump there."""
    intervals = max(int(np.ceil((t1 - t0) / spacing - 1e-9)), 1)
    inner = np.linspace(t0, t1, intervals + 1)
    extra = [np.full(max(degree - k + 1, 0), tau) for tau, k in breaks if t0 < tau < t1]
    for tau, _ in breaks:  # a uniform knot next to a break would make the basis degenerate
        near = (np.abs(inner - tau) < 0.25 * spacing) & (inner > t0) & (inner < t1)
        inner = inner[~near]
    return np.sort(np.concatenate([np.full(degree, t0), inner, np.full(degree, t1), *extra]))


def design(x: np.ndarray, knots: np.ndarray, degree: int, order: int) -> sp.csr_matrix:
    """The matrix D (len(x), ncoef) with (D c)_i = s^(order)(x_i) for the spline of ``degree``
    on ``knots`` with coefficients c (sparse: the degree + 1 B-splines nonzero at x_i, from the
    compiled :func:`~planner.trajectories.spline_kernels.bspline_basis`; x clipped to the knots' span)."""
    return designs(x, knots, degree, order)[order]


def designs(x: np.ndarray, knots: np.ndarray, degree: int, order: int) -> list[sp.csr_matrix]:
    """The matrices of :func:`design` for the orders 0..``order``, from one basis evaluation."""
    n = len(knots) - degree - 1
    first, values = bspline_basis(x, knots, degree, order)
    width = degree + 1
    indices = (first[:, None] + np.arange(width)[None, :]).ravel()
    indptr = np.arange(len(first) + 1) * width
    return [sp.csr_matrix((values[:, k].ravel(), indices, indptr), shape=(len(first), n))
            for k in range(order + 1)]


def rests(t: np.ndarray, y: np.ndarray, unit: np.ndarray, end: str) -> bool:
    """Whether every joint of q samples ``y`` (T, N) rests at the ``end`` ("start" or
    "end") of the log: over the first/last max(50 samples, 50 ms) it moves by at most 4
    rounding units ``unit`` (N,)."""
    span = max(50, int(np.searchsorted(t, t[0] + 0.05)))
    part = y[:span] if end == "start" else y[-span:]
    return bool(np.all(np.ptp(part, axis=0) <= 4 * unit + 1e-15 * np.abs(part).max(axis=0)))


def _tie(n: int, degree: int, rest: tuple[bool, bool]) -> sp.csr_matrix:
    """P (n, m): c = P c_free, the first / last ``degree`` coefficients tied where at rest."""
    columns = np.arange(n)
    if rest[0]:
        columns = np.where(columns < degree, 0, columns)
    if rest[1]:
        columns = np.where(columns >= n - degree, n - degree, columns)
    _, free = np.unique(columns, return_inverse=True)
    return sp.csr_matrix((np.ones(n), (np.arange(n), free)), shape=(n, free.max() + 1))


def _tied_band(ab: np.ndarray, rhs: np.ndarray, tie: sp.csr_matrix) -> tuple[np.ndarray, np.ndarray]:
    """P^T A P and P^T b in lower banded storage, for the normal equations ``ab`` (lower band),
    ``rhs`` and the tie matrix P (c = P c_free; ties merge end coefficients, the band stays)."""
    width, n = ab.shape
    if tie.shape[1] == n:
        return ab, rhs
    offsets = list(range(width))
    a = sp.diags([ab[o, :n - o] for o in offsets] + [ab[o, :n - o] for o in offsets[1:]],
                 offsets + [-o for o in offsets[1:]], shape=(n, n), format="csr")
    reduced = (tie.T @ a @ tie).tocsr()
    m = reduced.shape[0]
    out = np.zeros((width, m))
    for o in range(min(width, m)):
        out[o, :m - o] = reduced.diagonal(-o)
    return out, tie.T @ rhs


@dataclass
class SplineFit:
    """The fitted B-spline: ``knots``, ``degree`` p, ``coeffs`` (ncoef, N), knot ``spacing``
    H [s], ``sigma`` (G+1, N) the noise of the fitted columns, ``tie`` the matrix P of the
    rest constraints (c = P c_free), ``covariance`` (groups, m, w+1): the band of A^-1 (entry
    [i, o] is (A^-1)[i, i+o]), and per joint ``group`` and ``scale``: Cov(c_free of joint j) =
    scale_j^2 A^-1 of group_j; ``residual``
    (G+1, N): the RMS of (fit - data) / sigma per column; ``rest`` (start, end) tied."""

    knots: np.ndarray
    degree: int
    coeffs: np.ndarray
    spacing: float
    sigma: np.ndarray
    tie: sp.csr_matrix
    covariance: np.ndarray
    group: np.ndarray
    scale: np.ndarray
    residual: np.ndarray
    rest: tuple[bool, bool]

    @property
    def span(self) -> tuple[float, float]:
        return float(self.knots[0]), float(self.knots[-1])

    def derivatives(self, t: Any, order: int) -> np.ndarray:
        """s^(k)(t) for k = 0..order: (len(t), order+1, N)."""
        first, values = bspline_basis(np.atleast_1d(np.asarray(t, dtype=float)), self.knots,
                                      self.degree, order)
        return bspline_sum(first, values, self.coeffs)

    def std(self, t: Any, order: int) -> np.ndarray:
        """Standard deviation of s^(k)(t), k = 0..order, from the noise: (len(t), order+1, N).
        Var = d^T Cov(c_free) d with d the tied basis (d_k(t)^T P) and the band of A^-1."""
        first, values = bspline_basis(np.atleast_1d(np.asarray(t, dtype=float)), self.knots,
                                      self.degree, order)
        free = np.asarray(self.tie.argmax(axis=1), dtype=np.int64).ravel()  # c_i = c_free[free_i]
        out = np.empty((len(first), order + 1, self.coeffs.shape[1]))
        for g in range(self.covariance.shape[0]):
            joints = np.flatnonzero(self.group == g)
            std = np.sqrt(bspline_variance(first, values, free, self.covariance[g]))
            out[:, :, joints] = std[:, :, None] * self.scale[joints]
        return out

    def pieces(self) -> PolynomialPieces:
        """The fit as exact local Taylor coefficients (one piece per knot interval)."""
        p = self.degree
        spline = BSpline(self.knots, self.coeffs, p, extrapolate=False)
        edges = np.unique(self.knots)
        fac = np.cumprod(np.r_[1.0, np.arange(1, p + 1)])
        coeffs = np.stack([spline(edges[:-1], nu=i) / fac[i] for i in range(p + 1)], axis=1)
        return PolynomialPieces(edges, coeffs)


def fit_spline(t: np.ndarray, y: np.ndarray, sigma: np.ndarray, spacing: float, degree: int,
               rest: tuple[bool, bool] = (False, False),
               breaks: tuple[tuple[float, int], ...] = (), knots: np.ndarray | None = None,
               covariance: bool = True) -> SplineFit:
    """Least-squares spline of ``degree`` with knot ``spacing`` [s] (and ``breaks``, see
    :func:`knot_vector`; or the given clamped ``knots``) through samples t (T,), y (T, G+1, N)
    (orders 0..G given), each column weighted by 1/``sigma`` (G+1, N). The normal equations
    are accumulated in banded form by a compiled kernel, factored by LAPACK's banded Cholesky;
    ``covariance``: also the band of their inverse (Takahashi, compiled)."""
    t = np.asarray(t, dtype=float)
    G, n_joints = y.shape[1] - 1, y.shape[2]
    if knots is None:
        knots = knot_vector(t[0], t[-1], spacing, degree, breaks)
    n = len(knots) - degree - 1
    tie = _tie(n, degree, rest)
    m = tie.shape[1]
    if m > len(t) * (G + 1):
        raise InputError(f"knot spacing {spacing:g} s is too fine for {len(t)} samples")
    first, values = bspline_basis(t, knots, degree, G)
    sigma = np.maximum(np.asarray(sigma, dtype=float), 1e-300)
    ratios = sigma / sigma[:1]                                   # weights relative to q's
    keys, group = np.unique(np.round(np.log(ratios.T), 9), axis=0, return_inverse=True)
    group = np.asarray(group).ravel()
    coeffs = np.empty((n, n_joints))
    cov = np.empty((len(keys), m, degree + 1)) if covariance else np.empty((len(keys), 0, degree + 1))
    residual = np.empty((G + 1, n_joints))
    for g_index in range(len(keys)):
        joints = np.flatnonzero(group == g_index)
        w = 1.0 / ratios[:, joints[0]] ** 2                      # unit weight for q
        ab, rhs = normal_band(first, values, y[:, :, joints] / sigma[0, joints], w, n)
        a, b = _tied_band(ab, rhs, tie)
        scale = np.sqrt(np.maximum(a[0], 1e-300))              # equilibrate: unit diagonal
        for o in range(min(degree + 1, m)):
            a[o, :m - o] /= scale[:m - o] * scale[o:]
        a[0] += 1e-13
        factor = cholesky_banded(a, lower=True)
        c = cho_solve_banded((factor, True), b / scale[:, None]) / scale[:, None] * sigma[0, joints]
        if covariance:
            band = inverse_band(factor)
            for o in range(min(degree + 1, m)):
                band[:m - o, o] /= scale[:m - o] * scale[o:]
            cov[g_index] = band
        coeffs[:, joints] = tie @ c
    fitted = bspline_sum(first, values, coeffs)                  # (T, G+1, N)
    residual = np.sqrt(np.mean(((fitted - y) / sigma[None]) ** 2, axis=0))
    return SplineFit(knots, degree, coeffs, float(spacing), sigma, tie, cov, group,
                     sigma[0].copy(), residual, rest)


#: coefficients kept from one window of a windowed fit, and the knot intervals fitted beyond
#: them on each side (the least-squares coefficients of a B-spline depend on data k knot
#: intervals away by a factor decaying geometrically in k: at this margin the kept coefficients
#: equal a single fit's to a small fraction of their standard deviation, tested)
WINDOW_COEFFICIENTS = 2000
WINDOW_MARGIN = 120


@dataclass
class WindowedFit:
    """A least-squares spline of a long log fitted in overlapping windows (:func:`fit_windowed`):
    one global clamped ``knots`` vector, ``coeffs`` (n, N) stitched from the central part of
    each window (one spline: C^(degree-1) everywhere), ``windows`` [(first, stop, SplineFit)]
    the global coefficient range each window gave and its fit (for the covariance)."""

    knots: np.ndarray
    degree: int
    coeffs: np.ndarray
    spacing: float
    sigma: np.ndarray
    windows: list

    @property
    def span(self) -> tuple[float, float]:
        return float(self.knots[0]), float(self.knots[-1])

    def derivatives(self, t: Any, order: int) -> np.ndarray:
        return SplineFit.derivatives(self, t, order)  # type: ignore[arg-type]

    def _window_of(self, t: np.ndarray) -> np.ndarray:
        inner = self.knots[self.degree:len(self.knots) - self.degree]
        interval = np.clip(np.searchsorted(inner, t, side="right") - 1, 0, len(inner) - 2)
        starts = np.array([w[0] for w in self.windows])
        return np.clip(np.searchsorted(starts, interval + self.degree // 2, side="right") - 1,
                       0, len(self.windows) - 1)

    def std(self, t: Any, order: int) -> np.ndarray:
        """Standard deviation of s^(k)(t), k = 0..order, from the window holding t."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.empty((len(t), order + 1, self.coeffs.shape[1]))
        which = self._window_of(t)
        for w in np.unique(which):
            mine = which == w
            out[mine] = self.windows[w][2].std(t[mine], order)
        return out

    def scale_noise(self, excess: np.ndarray) -> None:
        """Noise above the print precision: every window's covariance scaled by ``excess`` (N,)."""
        for _, _, fit in self.windows:
            fit.scale = fit.scale * excess


def fit_windowed(t: np.ndarray, y: np.ndarray, sigma: np.ndarray, spacing: float, degree: int,
                 rest: tuple[bool, bool] = (False, False), window: int = WINDOW_COEFFICIENTS,
                 margin: int = WINDOW_MARGIN) -> WindowedFit:
    """The least-squares spline of :func:`fit_spline` for a log of any length: the global knots
    are cut into windows of ``window`` coefficients; each is fitted (banded, as one fit) on
    the samples of its knot intervals plus ``margin`` more on each side, and its central
    ``window`` coefficients are kept."""
    t = np.asarray(t, dtype=float)
    knots = knot_vector(t[0], t[-1], spacing, degree)
    inner = knots[degree:len(knots) - degree]
    intervals, n = len(inner) - 1, len(knots) - degree - 1
    coeffs = np.empty((n, y.shape[2]))
    windows = []
    for first in range(0, n, window):
        stop = min(first + window, n)
        a, b = max(first - degree - margin, 0), min(stop + margin, intervals)
        lo, hi = np.searchsorted(t, inner[a], side="left"), np.searchsorted(t, inner[b], side="right")
        local = np.r_[np.full(degree, inner[a]), inner[a:b + 1], np.full(degree, inner[b])]
        fit = fit_spline(t[lo:hi], y[lo:hi], sigma, spacing, degree,
                         (rest[0] and a == 0, rest[1] and b == intervals), knots=local)
        coeffs[first:stop] = fit.coeffs[first - a:stop - a]
        windows.append((first, stop, fit))
    return WindowedFit(knots, degree, coeffs, float(spacing), np.asarray(sigma, float), windows)
