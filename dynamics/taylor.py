"""Truncated Taylor arithmetic on arrays.

A Taylor array ``x`` holds the normalized time derivatives of a quantity at many sample times:
``x[k] = x^(k)(t) / k!`` for ``k = 0 .. len(x) - 1``; the remaining axes are free (samples,
vector components, ...).  Arithmetic on such arrays is exact coefficient by coefficient: the
k-th coefficient of a product depends only on the coefficients ``0..k`` of its factors, so a
result is as long as its shortest operand.  Nothing here knows about robots.
"""

from __future__ import annotations

import functools
import math

import numpy as np

__all__ = [
    "from_derivatives",
    "to_derivatives",
    "mul",
    "derivative",
    "expi",
    "cross",
    "binomials",
    "shift",
    "compose",
]


@functools.lru_cache(maxsize=None)
def factorials(n: int) -> np.ndarray:
    """``[0!, 1!, ..., (n-1)!]`` as floats (cached and read-only: one array per n)."""
    return _read_only(np.array([math.factorial(k) for k in range(n)], dtype=float))


def from_derivatives(qd: np.ndarray) -> np.ndarray:
    """Derivatives ``(T, K+1, ...)`` -> Taylor array ``(K+1, T, ...)``."""
    x = np.moveaxis(np.asarray(qd, dtype=float), 1, 0)
    return x / factorials(x.shape[0]).reshape((-1,) + (1,) * (x.ndim - 1))


def to_derivatives(x: np.ndarray) -> np.ndarray:
    """Taylor array ``(K+1, T, ...)`` -> derivatives ``(T, K+1, ...)``."""
    scaled = x * factorials(x.shape[0]).reshape((-1,) + (1,) * (x.ndim - 1))
    return np.moveaxis(scaled, 0, 1)


def mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cauchy product ``(a b)[n] = sum_k a[k] b[n-k]``; free axes broadcast elementwise."""
    n = min(len(a), len(b))
    out = np.empty((n,) + np.broadcast_shapes(a.shape[1:], b.shape[1:]), np.result_type(a, b))
    for j in range(n):
        out[j] = np.einsum("k...,k...->...", a[: j + 1], b[j::-1])
    return out


def derivative(x: np.ndarray) -> np.ndarray:
    """Taylor array of dx/dt: ``(k+1) x[k+1]``; one coefficient shorter."""
    k = np.arange(1, len(x), dtype=float).reshape((-1,) + (1,) * (x.ndim - 1))
    return k * x[1:]


def expi(x: np.ndarray) -> np.ndarray:
    """Taylor array of ``exp(i x)`` = cos x + i sin x, from ``z' = i x' z``."""
    z = np.zeros(x.shape, dtype=complex)
    z[0] = np.exp(1j * x[0])
    kx = derivative(x)  # kx[k-1] = k x[k]
    for n in range(1, len(x)):
        z[n] = 1j * np.einsum("k...,k...->...", kx[:n], z[n - 1 :: -1]) / n
    return z


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Taylor array of the 3-vector cross product ``a x b`` (last axis of length 3)."""
    i, j = [1, 2, 0], [2, 0, 1]
    return mul(a[..., i], b[..., j]) - mul(a[..., j], b[..., i])


@functools.lru_cache(maxsize=None)
def binomials(order: int, degree: int) -> np.ndarray:
    """``binom(i, k)`` as floats, (order+1, degree+1), zero where i < k: the weights of a Taylor
    shift (:func:`shift`); cached and read-only."""
    return _read_only(np.array([[math.comb(i, k) if i >= k else 0 for i in range(degree + 1)]
                                for k in range(order + 1)], dtype=float))


def _read_only(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


def shift(coeffs: np.ndarray, delta: np.ndarray, order: int) -> np.ndarray:
    """Taylor array at ``t0 + delta`` of polynomials given by their coefficients at ``t0``.

    ``coeffs`` (D+1, T, ...) holds p(t0 + h) = sum_i coeffs[i] h^i per sample; ``delta`` (T,).
    Returns (order+1, T, ...): e_k = sum_{i>=k} binom(i, k) c_i delta^(i-k); zero above degree D.
    """
    degree = len(coeffs) - 1
    k, i = np.arange(order + 1)[:, None], np.arange(degree + 1)[None, :]
    binom = binomials(order, degree)
    powers = np.asarray(delta, float)[None, :] ** np.arange(degree + 1)[:, None]  # (D+1, T)
    weights = binom[:, :, None] * powers[np.clip(i - k, 0, None)]  # (order+1, D+1, T)
    return np.einsum("kit,it...->kt...", weights, coeffs)


def compose(outer: np.ndarray, inner: np.ndarray) -> np.ndarray:
    """Taylor array of f(g(t)) (Faa di Bruno in series form, by Horner's rule).

    ``inner`` (K+1, T) is the Taylor array of g at t; ``outer`` (K+1, T, ...) holds
    f^(k)(g(t)) / k!, the Taylor coefficients of f about g(t)."""
    step = inner.copy()
    step[0] = 0.0  # g(t + h) - g(t)
    step = step.reshape(step.shape + (1,) * (outer.ndim - inner.ndim))
    result = np.zeros(np.broadcast_shapes(outer.shape, step.shape))
    result[0] = outer[-1]
    for k in range(len(outer) - 2, -1, -1):
        result = mul(result, step)
        result[0] += outer[k]
    return result
