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
    "tanh",
    "cubic_inverse",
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


def tanh(x: np.ndarray) -> np.ndarray:
    """Taylor array of ``tanh x``, from ``y' = (1 - y^2) x'``: n y[n] = sum_{k<n} (k+1) x[k+1] w[n-1-k]
    with w = 1 - y^2 (w[0] = 1 / cosh^2 x[0], exact where tanh saturates)."""
    y, w = np.empty_like(x), np.empty_like(x)
    y[0], w[0] = np.tanh(x[0]), 1.0 / np.cosh(x[0]) ** 2
    kx = derivative(x)
    for n in range(1, len(x)):
        y[n] = np.einsum("k...,k...->...", kx[:n], w[n - 1 :: -1]) / n
        w[n] = -np.einsum("k...,k...->...", y[: n + 1], y[n::-1])
    return y


NEWTON_STEPS = 6  # Newton steps of cubic_root: from its start, 6 reach the root to rounding


def cubic_root(u: np.ndarray, a: float, b: float) -> np.ndarray:
    """The real root x of ``a x + b x^3 = u`` (a > 0, b > 0), elementwise, by Newton's method.

    |u| / a and (|u| / b)^(1/3) both bound |x| from above, and the smaller one is within a factor
    1.47 of it; a x + b x^3 is convex for x > 0, so Newton's method from there descends
    monotonically and quadratically: NEWTON_STEPS steps reach the root to rounding (tested)."""
    size = np.abs(u)
    x = np.minimum(size / a, np.cbrt(size / b))
    for _ in range(NEWTON_STEPS):
        x = x - (a * x + b * x**3 - size) / (a + 3.0 * b * x * x)
    return np.copysign(x, u)


def cubic_inverse(u: np.ndarray, a: float, b: float) -> np.ndarray:
    """Taylor array of x with ``a x + b x^3 = u`` (a > 0, b >= 0), u a Taylor array.

    x[0] = ``cubic_root(u[0])``; then coefficient n of the equation is linear in x[n]:
    u[n] = (a + 3 b x[0]^2) x[n] + b r[n], r[n] the part of (x^3)[n] without x[n]
    (with s = x^2: r[n] = sum_{0<k<n} s[k] x[n-k] + p[n] x[0], p[n] = sum_{0<k<n} x[k] x[n-k]),
    so x[n] needs u[0..n] only, like u / a."""
    if b == 0.0:
        return u / a
    x, s = np.empty_like(u), np.empty_like(u)  # s = x^2
    x[0] = cubic_root(u[0], a, b)
    s[0] = x[0] * x[0]
    slope = a + 3.0 * b * s[0]
    for n in range(1, len(u)):
        p = np.einsum("k...,k...->...", x[1:n], x[n - 1 : 0 : -1])
        r = np.einsum("k...,k...->...", s[1:n], x[n - 1 : 0 : -1]) + p * x[0]
        x[n] = (u[n] - b * r) / slope
        s[n] = p + 2.0 * x[0] * x[n]
    return x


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
