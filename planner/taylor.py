"""Truncated Taylor series, vectorized over a leading batch axis.

A series is an array ``c`` of shape ``(M, K+1, ...)``: for batch entry m,
``f(x0 + h) = sum_k c[m, k] h^k`` (so ``c[m, k] = f^(k)(x0) / k!``).
Trailing axes (e.g. joints) are carried along.
"""

from __future__ import annotations

import numpy as np
from scipy.special import binom, factorial


def factorials(order: int) -> np.ndarray:
    """k! for k = 0..order (float)."""
    return factorial(np.arange(order + 1), exact=False)


def shift(coeffs: np.ndarray, delta: np.ndarray, order: int) -> np.ndarray:
    """Re-expand polynomials about a shifted origin.

    ``coeffs`` (M, D+1, ...) are the coefficients of p_m(h) = sum_i c_i h^i;
    returns (M, order+1, ...) coefficients e_k of p_m(delta_m + h), i.e.
    e_k = sum_{i>=k} binom(i, k) c_i delta^(i-k)  (the Taylor coefficients of
    p_m at delta_m). Orders above the degree are zero.
    """
    coeffs = np.asarray(coeffs, dtype=float)
    delta = np.asarray(delta, dtype=float)
    degree = coeffs.shape[1] - 1
    k = np.arange(order + 1)[:, None]
    i = np.arange(degree + 1)[None, :]
    weights = np.where(i >= k, binom(i, k), 0.0)                  # (K+1, D+1)
    powers = delta[:, None] ** np.arange(degree + 1)[None, :]     # (M, D+1)
    w = weights[None] * powers[:, np.clip(i - k, 0, None)]        # (M, K+1, D+1)
    return np.einsum("mki,mi...->mk...", w, coeffs)


def multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Truncated product of two batches of scalar series (M, K+1)."""
    order = a.shape[1] - 1
    n = np.arange(order + 1)
    lag = n[:, None] - n[None, :]                                  # n - i
    toeplitz = np.where(lag >= 0, b[:, np.clip(lag, 0, None)], 0.0)  # (M, K+1, K+1)
    return np.einsum("mni,mi->mn", toeplitz, a)


def compose(outer: np.ndarray, inner: np.ndarray) -> np.ndarray:
    """Series of f(g(x0 + h)) from the series of g at x0 and of f at g(x0).

    ``outer`` (M, K+1, ...) holds f^(k)(g(x0))/k!, ``inner`` (M, K+1) holds
    g^(k)(x0)/k!; returns (M, K+1, ...) = sum_k outer_k (g(x0+h) - g(x0))^k,
    truncated at order K (Faa di Bruno in series form).
    """
    order = inner.shape[1] - 1
    step = inner.copy()
    step[:, 0] = 0.0                       # g(x0 + h) - g(x0), no constant term
    power = np.zeros_like(step)
    power[:, 0] = 1.0
    extra = (1,) * (outer.ndim - 2)
    result = outer[:, :1] * power.reshape(power.shape + extra)
    for k in range(1, order + 1):
        power = multiply(power, step)      # (g - g0)^k starts at h^k
        result = result + outer[:, k:k + 1] * power.reshape(power.shape + extra)
    return result
