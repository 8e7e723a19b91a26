"""Least-squares smoothing splines of logged samples, with their covariance.

A log gives q (and maybe q_dot, q_ddot) at times t_i, each value rounded (printed with d
significant digits) or noisy. The motion is reconstructed as the B-spline s(t) of degree p
(p >= K + 1 for a robot needing q^(K): q^(K) continuous) on a knot vector with spacing H far
coarser than the samples, minimising

    sum_g sum_i ((s^(g)(t_i) - y_g,i) / sigma_g)^2        (g = 0 .. G: the orders given)

per joint. The problem is banded (bandwidth p) and solved by Givens rotations of the samples'
rows into its triangular factor R (conditioned as the problem is, not squared as the normal
equations A = R^T R would be: logs printed to 17 digits are fitted to their own precision);
the band of A^-1 (the coefficient covariance, sigma-weighted, Cov(c) = A^-1) follows from the
factor by the Takahashi recursion in O(n p^2), and gives the
standard deviation of every derivative of the fit at any t: std(s^(k)(t)) =
sqrt(d_k(t)^T A^-1 d_k(t)), d_k(t) the k-th derivative of the basis at t, which has at most
p + 1 nonzeros (:meth:`SplineFit.std`). Memory and time are linear in the samples. Nothing here knows about dynamics; how
large H should be (the bias-variance balance of the limited signals) is decided by the limit
check (:mod:`planner.limits.logs`).

Ends: where the log rests at an end (:mod:`planner.samples.reconstruction` decides), the
spline is tied to rest there (its first / last p coefficients equal: derivatives 1..p-1
vanish at the end), so that the end does not carry the large variance of an unconstrained
boundary; otherwise the end is free and its larger variance is reported as it is (nothing
beyond the log is extrapolated).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from dynamics.taylor import factorials

from .._special import gammaincinv
from .._validate import InputError
from .spline_kernels import BandQR, bspline_basis, bspline_sum, bspline_variance, inverse_band
from ..trajectories.kernels import taylor_shift
from ..trajectories.pieces import PolynomialPieces

__all__ = ["TRIM", "SplineFit", "chi2_quantile", "fit_spline", "knot_vector"]

TRIM = 0.99  # the share of the samples whose residual ``SplineFit.trimmed`` counts
FIT_BLOCK = 100_000  # samples per block of a fit (an hour at 1 kHz is 36 of them)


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


def _tie(n: int, degree: int, rest: tuple[bool, bool]) -> np.ndarray:
    """free (n,): c_i = c_free[free_i], the first / last ``degree`` coefficients tied where at
    rest (P, c = P c_free, has a one in column free_i of row i)."""
    columns = np.arange(n)
    if rest[0]:
        columns = np.where(columns < degree, 0, columns)
    if rest[1]:
        columns = np.where(columns >= n - degree, n - degree, columns)
    _, free = np.unique(columns, return_inverse=True)
    return np.asarray(free, dtype=np.int64).ravel()


@dataclass
class SplineFit:
    """The fitted B-spline: ``knots``, ``degree`` p, ``coeffs`` (ncoef, N), knot ``spacing``
    H [s], ``sigma`` (G+1, N) the noise of the fitted columns, ``free`` (n,) the rest
    constraints (c_i = c_free[free_i]), ``covariance`` (groups, m, w+1): the band of A^-1 (entry
    [i, o] is (A^-1)[i, i+o]), and per joint ``group`` and ``scale``: Cov(c_free of joint j) =
    scale_j^2 A^-1 of group_j; ``residual``
    (G+1, N): the RMS of (fit - data) / sigma per column; ``rest`` (start, end) tied;
    ``trimmed`` (N,): the mean squared standardized residual of q over its lower TRIM share
    (a few samples a jump makes miss do not move it)."""

    knots: np.ndarray
    degree: int
    coeffs: np.ndarray
    spacing: float
    sigma: np.ndarray
    free: np.ndarray
    covariance: np.ndarray
    group: np.ndarray
    scale: np.ndarray
    residual: np.ndarray
    rest: tuple[bool, bool]
    trimmed: np.ndarray | None = None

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
        free = self.free
        out = np.empty((len(first), order + 1, self.coeffs.shape[1]))
        for g in range(self.covariance.shape[0]):
            joints = np.flatnonzero(self.group == g)
            std = np.sqrt(bspline_variance(first, values, free, self.covariance[g]))
            out[:, :, joints] = std[:, :, None] * self.scale[joints]
        return out

    def pieces(self) -> PolynomialPieces:
        """The fit as exact local Taylor coefficients (one piece per knot interval)."""
        edges = np.unique(self.knots)
        return PolynomialPieces(edges, self._taylor(edges[:-1]))

    def piecewise_derivatives(self, t: Any, order: int) -> np.ndarray:
        """s^(k)(t) for k = 0..order (len(t), order+1, N), as :meth:`derivatives` (to rounding),
        from the local Taylor coefficients of the knot intervals that hold t (the pieces of
        :meth:`pieces`, built for those intervals only): on a dense grid, a few Horner steps per
        sample instead of the basis' recursion (half the time)."""
        edges = np.unique(self.knots)
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), edges[0], edges[-1])  # as the basis clips
        index = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, len(edges) - 2)
        used, local = np.unique(index, return_inverse=True)
        out = taylor_shift(self._taylor(edges[used]), local.ravel(), t - edges[index], order)
        out *= factorials(order + 1)[None, :, None]
        return out

    def _taylor(self, starts: np.ndarray) -> np.ndarray:
        """(len(starts), p+1, N): s^(k)(b)/k! at knot-interval starts b (right-continuous)."""
        p = self.degree
        return self.derivatives(starts, p) / factorials(p + 1)[None, :, None]


def chi2_quantile(probability: float, dof: int) -> float:
    """The ``probability`` quantile of the chi-square distribution with ``dof`` degrees of
    freedom (``scipy.stats.chi2.ppf``, by the same formula: 2 P^-1(dof / 2, probability))."""
    return 2.0 * float(gammaincinv(0.5 * dof, probability))


def fit_spline(t: np.ndarray, y: np.ndarray, sigma: np.ndarray, spacing: float, degree: int,
               rest: tuple[bool, bool] = (False, False),
               breaks: tuple[tuple[float, int], ...] = (), knots: np.ndarray | None = None,
               covariance: bool = True, trimmed: bool = True) -> SplineFit:
    """Least-squares spline of ``degree`` with knot ``spacing`` [s] (and ``breaks``, see
    :func:`knot_vector`; or the given clamped ``knots``) through samples t (T,), y (T, G+1, N)
    (orders 0..G given), each column weighted by 1/``sigma`` (G+1, N). The samples' rows are
    rotated into the banded triangular factor by a compiled kernel, FIT_BLOCK samples at a
    time (:class:`~planner.samples.spline_kernels.BandQR`: memory beyond the basis is one
    block's); ``covariance``: also the band of the inverse normal matrix (Takahashi, compiled);
    ``trimmed``: also ``SplineFit.trimmed`` (it holds every sample's residual; else None)."""
    t = np.asarray(t, dtype=float)
    G, n_joints = y.shape[1] - 1, y.shape[2]
    if knots is None:
        knots = knot_vector(t[0], t[-1], spacing, degree, breaks)
    n = len(knots) - degree - 1
    free = _tie(n, degree, rest)
    m = int(free[-1]) + 1
    if m > len(t) * (G + 1):
        raise InputError(f"knot spacing {spacing:g} s is too fine for {len(t)} samples")
    first, values = bspline_basis(t, knots, degree, G)
    sigma = np.maximum(np.asarray(sigma, dtype=float), 1e-300)
    ratios = sigma / sigma[:1]                                   # weights relative to q's
    keys, group = np.unique(np.round(np.log(ratios.T), 9), axis=0, return_inverse=True)
    group = np.asarray(group).ravel()
    groups = [np.flatnonzero(group == g_index) for g_index in range(len(keys))]
    blocks = [slice(a, a + FIT_BLOCK) for a in range(0, len(t), FIT_BLOCK)]
    qrs = [BandQR(m, degree + 1, len(joints)) for joints in groups]
    for part in blocks:  # the samples' rows rotated in, a block at a time (memory: one block's)
        for qr, joints in zip(qrs, groups):
            qr.add(first[part], values[part], y[part][:, :, joints] / sigma[0, joints],
                   1.0 / ratios[:, joints[0]], free)              # unit weight for q
    coeffs = np.empty((n, n_joints))
    cov = np.empty((len(keys), m, degree + 1)) if covariance else np.empty((len(keys), 0, degree + 1))
    for g_index, (qr, joints) in enumerate(zip(qrs, groups)):
        c, factor, _ = qr.solve()
        c = c * sigma[0, joints]
        if covariance:
            cov[g_index] = inverse_band(factor)
        coeffs[:, joints] = c[free]
    total = np.zeros((G + 1, n_joints))
    squared_q = np.empty((len(t) if trimmed else 0, n_joints))
    for part in blocks:  # the standardized residual, summed in sample order (as one np.mean)
        squared = ((bspline_sum(first[part], values[part], coeffs) - y[part]) / sigma[None]) ** 2
        total = np.add.reduce(np.concatenate([total[None], squared]), axis=0)
        if trimmed:
            squared_q[part] = squared[:, 0]
    residual = np.sqrt(total / len(t))
    keep = max(int(TRIM * len(t)), 1)
    trim = np.mean(np.partition(squared_q, keep - 1, axis=0)[:keep], axis=0) if trimmed else None
    return SplineFit(knots, degree, coeffs, float(spacing), sigma, free, cov, group,
                     sigma[0].copy(), residual, rest, trim)
