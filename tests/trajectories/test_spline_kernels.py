"""The compiled B-spline kernels (planner/samples/spline_kernels.py) against scipy's
BSpline and numpy's least squares, which share no code with them."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import BSpline

from planner.samples.lsq_spline import knot_vector
from planner.samples.spline_kernels import bspline_basis, bspline_sum, bspline_variance, lsq_residual

CASES = [  # degree, breaks (time, k): knots of multiplicity p - k + 1
    (1, ()), (3, ()), (5, ((0.41, 2),)), (7, ((0.37, 0),)), (11, ((0.3, 4), (0.62, 9))), (12, ((0.5, 12),)),
]


def _points(knots, rng, count=400):
    """Random points, every distinct knot (right-continuity), and points outside the span."""
    return np.r_[rng.uniform(knots[0], knots[-1], count), np.unique(knots), knots[0] - 0.3, knots[-1] + 0.2]


@pytest.mark.parametrize("degree, breaks", CASES)
def test_basis_and_derivatives_equal_scipy(degree, breaks):
    rng = np.random.default_rng(degree)
    knots = knot_vector(0.0, 1.0, 0.093, degree, breaks)
    n = len(knots) - degree - 1
    x = _points(knots, rng)
    order = degree + 2  # derivatives above the degree are zero
    first, values = bspline_basis(x, knots, degree, order)
    assert first.min() >= 0 and first.max() + degree < n
    clipped = np.clip(x, knots[degree], knots[n])
    for i in range(n):
        unit = BSpline(knots, np.eye(n)[i], degree, extrapolate=False)
        for k in range(order + 1):
            reference = unit(clipped, nu=k) if k <= degree else np.zeros_like(x)
            j = i - first
            mine = np.where((j >= 0) & (j <= degree), values[np.arange(len(x)), k, np.clip(j, 0, degree)], 0.0)
            scale = max(np.abs(reference).max(), 1.0)
            np.testing.assert_allclose(mine, np.nan_to_num(reference), rtol=0, atol=1e-11 * scale,
                                       err_msg=f"B_{i}^({k}), degree {degree}")


@pytest.mark.parametrize("degree, breaks", CASES)
def test_sum_equals_scipy_spline(degree, breaks):
    rng = np.random.default_rng(10 + degree)
    knots = knot_vector(-1.0, 2.0, 0.21, degree, tuple((3 * t - 1, k) for t, k in breaks))
    n = len(knots) - degree - 1
    coeffs = rng.standard_normal((n, 3))
    x = rng.uniform(-1.0, 2.0, 1500)  # above 1024: split over threads
    first, values = bspline_basis(x, knots, degree, degree)
    out = bspline_sum(first, values, coeffs)
    for k in range(degree + 1):
        reference = BSpline(knots, coeffs, degree)(x, nu=k)
        np.testing.assert_allclose(out[:, k], reference, rtol=0, atol=1e-10 * np.abs(reference).max())


def test_variance_equals_the_dense_quadratic_form():
    rng = np.random.default_rng(5)
    degree = 7
    knots = knot_vector(0.0, 1.0, 0.05, degree)
    n = len(knots) - degree - 1
    free = np.r_[np.zeros(degree, int), np.arange(1, n - degree + 1)]  # first `degree` tied
    m = free.max() + 1
    lower = np.tril(rng.standard_normal((m, m))) * (np.subtract.outer(np.arange(m), np.arange(m)) <= degree)
    sigma = lower @ lower.T  # symmetric positive definite, bandwidth `degree`
    band = np.zeros((m, degree + 1))
    for o in range(degree + 1):
        band[:m - o, o] = np.diagonal(sigma, o)
    tie = np.zeros((n, m))
    tie[np.arange(n), free] = 1.0
    x = _points(knots, rng, 300)
    first, values = bspline_basis(x, knots, degree, 3)
    var = bspline_variance(first, values, free, band)
    for k in range(4):
        d = np.zeros((len(x), n))
        for i in range(len(x)):
            d[i, first[i]:first[i] + degree + 1] = values[i, k]
        reference = np.einsum("tm,mn,tn->t", d @ tie, sigma, d @ tie)
        np.testing.assert_allclose(var[:, k], np.maximum(reference, 0), rtol=1e-11,
                                   atol=1e-13 * np.abs(reference).max())


@pytest.mark.parametrize("seed", range(40))
def test_residual_equals_numpy_least_squares(seed):
    """Random windows with a break of random order, sparse samples near it (columns barely
    determined), noise at 1e-9: the residual (a tiny fraction of |y|^2) and the parameters."""
    rng = np.random.default_rng(seed)
    degree = int(rng.integers(1, 13))
    k = int(rng.integers(0, degree + 1))
    x = np.sort(np.r_[rng.uniform(0, 1, int(rng.integers(60, 500))), rng.uniform(0.45, 0.55, 3)])
    knots = knot_vector(x[0], x[-1], rng.uniform(0.05, 0.3), degree, ((rng.uniform(0.3, 0.7), k),))
    y = np.sin(5 * x) + 0.3 * (x > 0.5) + 1e-9 * rng.standard_normal(len(x))
    design = BSpline.design_matrix(np.clip(x, knots[degree], knots[-degree - 1]), knots, degree).toarray()
    keep = np.abs(design).sum(axis=0) > 0
    c, *_ = np.linalg.lstsq(design[:, keep], y, rcond=None)
    r = design[:, keep] @ c - y
    chi2, params = lsq_residual(x, y, knots, degree)
    assert params == keep.sum()
    assert chi2 == pytest.approx(r @ r, rel=1e-8)
