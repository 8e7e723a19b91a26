"""Truncated Taylor arithmetic on arrays.

A Taylor array ``x`` holds the normalized time derivatives of a quantity at many sample times:
``x[k] = x^(k)(t) / k!`` for ``k = 0 .. len(x) - 1``; the remaining axes are free (samples,
vector components, ...).  Arithmetic on such arrays is exact coefficient by coefficient: the
k-th coefficient of a product depends only on the coefficients ``0..k`` of its factors, so a
result is as long as its shortest operand.  Nothing here knows about robots.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "from_derivatives",
    "to_derivatives",
    "mul",
    "derivative",
    "sincos",
    "cross",
]


def factorials(n: int) -> np.ndarray:
    """``[0!, 1!, ..., (n-1)!]`` as floats."""
    return np.array([math.factorial(k) for k in range(n)], dtype=float)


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
    out = np.zeros((n,) + np.broadcast_shapes(a.shape[1:], b.shape[1:]))
    for k in range(n):
        out[k:] += a[k] * b[: n - k]
    return out


def derivative(x: np.ndarray) -> np.ndarray:
    """Taylor array of dx/dt: ``(k+1) x[k+1]``; one coefficient shorter."""
    k = np.arange(1, len(x), dtype=float).reshape((-1,) + (1,) * (x.ndim - 1))
    return k * x[1:]


def sincos(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Taylor arrays of ``sin x`` and ``cos x`` from ``s' = c x'``, ``c' = -s x'``."""
    s = np.zeros_like(x)
    c = np.zeros_like(x)
    s[0], c[0] = np.sin(x[0]), np.cos(x[0])
    kx = derivative(x)  # kx[k-1] = k x[k]
    for n in range(1, len(x)):
        s[n] = np.einsum("k...,k...->...", kx[:n], c[n - 1 :: -1]) / n
        c[n] = -np.einsum("k...,k...->...", kx[:n], s[n - 1 :: -1]) / n
    return s, c


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Taylor array of the 3-vector cross product ``a x b`` (last axis of length 3)."""
    i, j = [1, 2, 0], [2, 0, 1]
    return mul(a[..., i], b[..., j]) - mul(a[..., j], b[..., i])
