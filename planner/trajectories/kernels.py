"""Compiled evaluation of the trajectories' closed forms (numba), one loop per sample.

The numpy versions stay the readable reference and are tested equal to these
(``tests/trajectories/test_kernels.py``, to rounding):

* :func:`step_response` -- the filtered step's derivatives y^(m)(t)
  (``filtered_step.step_response_reference``: the Laguerre forms of its module doc), and
  :func:`step_motion`, q_start + (q_goal - q_start) y^(m) per joint;
* :func:`taylor_shift` -- the Taylor coefficients of polynomial pieces at given times
  (``dynamics.taylor.shift`` on gathered pieces: e_k = sum_i binom(i, k) c_i delta^(i-k), the
  same binomials and order of summation; the powers of delta by repeated products, where numpy
  calls pow: equal to rounding, and twice as fast);
* :func:`path_series` -- the waypoint path q(s) = L_i + S (L_{i+1} - L_i) (its smoothstep S by
  the Jacobi recurrence of ``waypoint_path.smoothstep_taylor``) composed with s(t) in one pass:
  Faa di Bruno in series form as ``dynamics.taylor.compose``, by the powers of
  s(t + h) - s(t), computed once per sample for every joint (``WaypointPath.taylor_reference``
  and ``PathMotion.derivatives_reference``).

A numpy evaluation of these costs ~30 array operations per coefficient over (T, K, N)
temporaries; the loops here make one pass per sample, and from 512 samples on the samples are
split over one thread per core (``dynamics.compiled.split_over_threads``: each sample is
computed alike wherever it runs). Compiled code is cached on disk (numba
``cache=True``), as the inverse-dynamics kernel is: only the first process on a machine compiles.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from dynamics import taylor
from dynamics.compiled import split_over_threads
from dynamics.native import njit

__all__ = ["path_series", "step_motion", "step_response", "taylor_shift"]

_JIT = dict(cache=True, nogil=True, error_model="numpy")


@njit(**_JIT)
def _laguerre(degree: int, alpha: float, x: float) -> float:
    """L_degree^(alpha)(x) by the three-term recurrence (as ``filtered_step.laguerre``)."""
    previous, current = 0.0, 1.0
    for k in range(degree):
        previous, current = current, ((2 * k + 1 + alpha - x) * current
                                      - (k + alpha) * previous) / (k + 1)
    return current


@njit(**_JIT)
def _step_response(x, n, max_derivative, bandwidth, out, start, stop):
    log_w = math.log(bandwidth)
    M = max_derivative
    log_gamma = np.empty(M + 1)  # lgamma(m) - lgamma(n), m <= n
    power = np.empty(M + 1)      # w^m (inf where it overflows: then in the exponent)
    for m in range(1, M + 1):
        log_gamma[m] = math.lgamma(m) - math.lgamma(n)
        power[m] = bandwidth ** m
    for i in range(start, stop):
        xi = x[i]
        log_x = math.log(xi) if xi > 0.0 else -np.inf
        decay = math.exp(-xi)
        for m in range(1, M + 1):
            if m <= n:  # L_{n-1}^(m-n) = (-x)^(n-m) (m-1)!/(n-1)! L_{m-1}^(n-m)
                log_scale = ((n - m) * log_x if m < n else 0.0) + log_gamma[m] - xi
                sign = 1.0
                poly = _laguerre(m - 1, float(n - m), xi)
            else:
                log_scale = -xi
                sign = 1.0 if (m - n) % 2 == 0 else -1.0
                poly = _laguerre(n - 1, float(m - n), xi)
            if np.isfinite(power[m]):
                scale = (decay if m > n else math.exp(log_scale)) * power[m]
            else:  # w^m taken into the exponent where it alone overflows
                scale = math.exp(log_scale + m * log_w)
            value = sign * poly * scale
            out[i, m] = 0.0 if np.isnan(value) else value  # far past settling: 0 * overflow


def step_response(x: np.ndarray, order: int, max_derivative: int, bandwidth: float,
                  out: np.ndarray) -> None:
    """y^(m) for m = 1..max_derivative of the filtered step of ``order`` at x = w t (T,) into
    ``out[:, 1:]`` (T, max_derivative+1) [1/s^m]; ``out[:, 0]`` is left to the caller."""
    x = np.ascontiguousarray(x, dtype=np.float64)
    order, max_derivative, bandwidth = int(order), int(max_derivative), float(bandwidth)
    split_over_threads(lambda start, stop: _step_response(x, order, max_derivative, bandwidth, out,
                                                          start, stop), x.shape[0])


@njit(**_JIT)
def _step_motion(y, q_start, step, out, start, stop):
    for i in range(start, stop):
        for j in range(step.shape[0]):
            out[i, 0, j] = step[j] * y[i, 0] + q_start[j]
        for m in range(1, y.shape[1]):
            for j in range(step.shape[0]):
                out[i, m, j] = step[j] * y[i, m]


def step_motion(y: np.ndarray, q_start: np.ndarray, step: np.ndarray) -> np.ndarray:
    """q^(m)(t) = q_start [m = 0] + step y^(m)(t): (T, M+1, N) from the filtered step's y (T, M+1)
    (the products of numpy's broadcast ``step * y[:, :, None]``, in one compiled pass)."""
    y = np.ascontiguousarray(y, dtype=np.float64)
    q_start, step = (np.ascontiguousarray(v, dtype=np.float64) for v in (q_start, step))
    out = np.empty((y.shape[0], y.shape[1], step.shape[0]))
    split_over_threads(lambda start, stop: _step_motion(y, q_start, step, out, start, stop), y.shape[0])
    return out


@njit(**_JIT)
def _taylor_shift(coeffs, index, delta, order, binomial, out, start, stop):
    degree = coeffs.shape[1] - 1
    columns = coeffs.shape[2]
    power = np.empty(degree + 1)
    for s in range(start, stop):
        p, d = index[s], delta[s]
        power[0] = 1.0
        for j in range(1, degree + 1):  # repeated products (numpy's reference: pow; to rounding)
            power[j] = power[j - 1] * d
        for c in range(columns):
            for k in range(order + 1):  # e_k = sum_{i >= k} binom(i, k) d^(i-k) c_i, i ascending
                v = 0.0
                for i in range(k, degree + 1):
                    v += binomial[k, i] * power[i - k] * coeffs[p, i, c]
                out[s, k, c] = v


def taylor_shift(coeffs: np.ndarray, index: np.ndarray, delta: np.ndarray, order: int) -> np.ndarray:
    """Taylor coefficients (T, order+1, N) at b_p + delta of the pieces ``coeffs[index]``
    (``coeffs`` (P, D+1, N): each piece's coefficients at its start b_p; zero above degree D)."""
    out = np.empty((len(index), order + 1, coeffs.shape[2]))
    coeffs = np.ascontiguousarray(coeffs, dtype=np.float64)
    index, delta = np.asarray(index, dtype=np.int64), np.ascontiguousarray(delta, dtype=np.float64)
    binomial = taylor.binomials(order, coeffs.shape[1] - 1)
    split_over_threads(lambda start, stop: _taylor_shift(coeffs, index, delta, int(order), binomial,
                                                         out, start, stop), len(index))
    return out


@njit(**_JIT)
def _powers(inner, s, power):
    """power[j, k]: coefficient k of (g(t + h) - g(t))^j at sample s (0 for k < j)."""
    K1 = power.shape[0]
    for j in range(1, K1):
        for k in range(j, K1):  # (step^j)[k] = sum_{l=1..k-j+1} step[l] (step^(j-1))[k-l]
            acc = 0.0
            for l in range(1, k - j + 2):
                acc += inner[s, l] * power[j - 1, k - l]
            power[j, k] = acc


@functools.lru_cache(maxsize=64)
def _smoothstep_tables(m: int, order: int) -> tuple:
    """The constants of :func:`_smoothstep`: for k = 1..order the degree n_k and the
    three-term recurrence of its Jacobi polynomial P_n^(a, a) (P_1 = (a + 1) x,
    P_n = A_n x P_{n-1} - B_n P_{n-2}), the factor of each coefficient, and the binomials of
    S(u) = sum_{j > m} binom(2m+1, j) u^j (1-u)^(2m+1-j)."""
    degree = np.zeros(order + 1, dtype=np.int64)
    weight_power = np.zeros(order + 1, dtype=np.int64)  # the power of u (1 - u) in front
    factor = np.zeros(order + 1)
    A, B = np.zeros((order + 1, m + 2)), np.zeros((order + 1, m + 2))
    first = np.zeros(order + 1)
    inverse_beta = (2 * m + 1) * math.comb(2 * m, m)  # 1 / B(m+1, m+1)
    for k in range(1, min(order, 2 * m + 1) + 1):
        j = k - 1
        n, a = (j, m - j) if j <= m else (2 * m - j, j - m)
        degree[k], weight_power[k] = n, (m - j if j <= m else 0)
        factor[k] = (-1.0) ** (j if j <= m else m) * inverse_beta / k
        first[k] = a + 1.0
        for i in range(2, n + 1):
            c = 2.0 * i + 2.0 * a
            d = 2.0 * i * (i + 2.0 * a) * (c - 2.0)
            A[k, i], B[k, i] = (c - 1.0) * c * (c - 2.0) / d, 2.0 * (i + a - 1.0) ** 2 * c / d
    binomial = np.array([float(math.comb(2 * m + 1, j)) for j in range(2 * m + 2)])
    return degree, weight_power, factor, first, A, B, binomial


@njit(**_JIT)
def _smoothstep(u, m, tables, upow, vpow, wpow, out):
    """out[k] = S^(k)(u)/k!, k = 0..order, S(u) = I_u(m+1, m+1) (``smoothstep_taylor``)."""
    degree, weight_power, factor, first, A, B, binomial = tables
    v = 1.0 - u
    upow[0] = vpow[0] = wpow[0] = 1.0
    for j in range(1, 2 * m + 2):
        upow[j] = upow[j - 1] * u
        vpow[j] = vpow[j - 1] * v
    total = 0.0
    for j in range(m + 1, 2 * m + 2):  # I_u(m+1, m+1): a sum of positive terms
        total += binomial[j] * upow[j] * vpow[2 * m + 1 - j]
    out[0] = total
    x, w = 2.0 * u - 1.0, u * v
    for j in range(1, m + 1):
        wpow[j] = wpow[j - 1] * w
    for k in range(1, out.shape[0]):
        if factor[k] == 0.0:  # k > 2m + 1
            out[k] = 0.0
            continue
        n = degree[k]
        previous, current = 1.0, 1.0
        if n >= 1:
            current = first[k] * x
        for i in range(2, n + 1):
            previous, current = current, A[k, i] * x * current - B[k, i] * previous
        out[k] = factor[k] * wpow[weight_power[k]] * current


@njit(**_JIT)
def _path_series(inner, index, parameters, local, difference, m, tables, out, start, stop):
    T, K1 = inner.shape
    N = local.shape[2]
    S = np.empty(K1)
    upow, vpow, wpow = np.empty(2 * m + 2), np.empty(2 * m + 2), np.empty(m + 1)
    q = np.empty((K1, N))  # the path's Taylor coefficients in s at s(t)
    power = np.zeros((K1, K1))
    power[0, 0] = 1.0
    for s in range(start, stop):
        i = index[s]
        value = min(max(inner[s, 0], 0.0), 1.0)
        h = parameters[i + 1] - parameters[i]
        x = value - parameters[i]
        _smoothstep(min(max(x / h, 0.0), 1.0), m, tables, upow, vpow, wpow, S)
        scale = 1.0
        for k in range(K1):  # per unit s
            S[k] /= scale
            scale *= h
        for c in range(N):  # q = L_i + S (L_{i+1} - L_i), both quadratic in s
            a, b, cc = local[0, i, c], local[1, i, c], local[2, i, c]
            da, db, dc = difference[0, i, c], difference[1, i, c], difference[2, i, c]
            base0, base1, base2 = a + (b + cc * x) * x, b + 2.0 * cc * x, cc
            d0, d1, d2 = da + (db + dc * x) * x, db + 2.0 * dc * x, dc
            for k in range(K1):
                v = S[k] * d0
                if k >= 1:
                    v += S[k - 1] * d1
                if k >= 2:
                    v += S[k - 2] * d2
                if k == 0:
                    v += base0
                elif k == 1:
                    v += base1
                elif k == 2:
                    v += base2
                q[k, c] = v
        _powers(inner, s, power)
        for c in range(N):  # q(s(t + h)) = sum_j q_j (s(t + h) - s(t))^j
            for k in range(K1):
                v = 0.0  # a scalar sum, j ascending
                for j in range(k + 1):
                    v += q[j, c] * power[j, k]
                out[s, k, c] = v


def path_series(inner: np.ndarray, index: np.ndarray, parameters: np.ndarray, local: np.ndarray,
                difference: np.ndarray, smoothness: int) -> np.ndarray:
    """Taylor coefficients (T, K+1, N) of q(s(t)) for the waypoint path (``WaypointPath``:
    waypoint ``parameters`` (M,), quadratics ``local`` and ``difference`` (3, M-1.., N), blend
    order m = ``smoothness``) and s(t) given by its Taylor coefficients ``inner`` (T, K+1);
    ``index`` (T,) the path segment of each s. ``inner`` = (s, 1, 0, ...) gives the path's own
    coefficients q^(k)(s)/k!."""
    m = int(smoothness)
    out = np.empty((inner.shape[0], inner.shape[1], local.shape[2]))
    args = (np.ascontiguousarray(inner, dtype=np.float64), np.asarray(index, dtype=np.int64),
            np.ascontiguousarray(parameters, dtype=np.float64),
            np.ascontiguousarray(local, dtype=np.float64),
            np.ascontiguousarray(difference, dtype=np.float64), m,
            _smoothstep_tables(m, inner.shape[1] - 1), out)
    split_over_threads(lambda start, stop: _path_series(*args, start, stop), len(inner))
    return out
