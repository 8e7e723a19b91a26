"""A step passed through a critically damped low-pass filter (the paper's trajectory).

H(s) = (w / (s + w))^n. With x = w t, the step response and its derivatives are

    y(t)     = P(n, x) = 1 - e^{-x} sum_{k<n} x^k / k!     (regularized gamma)
    y^(m)(t) = w^m e^{-x} (-1)^(m-n) L_{n-1}^{(m-n)}(x),   m >= 1,

with the generalized Laguerre polynomial L_{n-1}^{(alpha)}: by Leibniz,
d^(m-1)/dx^(m-1) [x^(n-1) e^{-x} / (n-1)!] = e^{-x} sum_i (-1)^(m-1-i)
binom(m-1, i) x^(n-1-i) / (n-1-i)!, which is that Laguerre polynomial (any
integer alpha). For m < n (alpha < 0) it is rewritten with
L_k^(-p)(x) = (-x)^p (k-p)!/k! L_{k-p}^(p)(x), so that

    y^(m)(t) = w^m e^{-x} x^(n-m) (m-1)!/(n-1)! L_{m-1}^{(n-m)}(x),   1 <= m <= n.

Both forms are evaluated by the three-term recurrence in the degree with a
nonnegative parameter (stable; the alternating sum would cancel
catastrophically for m, n ~ 25). y^(m)(0) = 0 for m < n, y^(n)(0+) = w^n:
the smoothness is n.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.special import gammainc, gammainccinv, gammaln

from .. import _validate
from .._validate import InputError
from .base import Trajectory

__all__ = ["FilteredStep", "filtered_step", "laguerre", "step_response"]


def laguerre(degree: Any, alpha: Any, x: Any) -> np.ndarray:
    """Generalized Laguerre L_degree^(alpha)(x); degree, alpha, x broadcast together.

    L_0 = 1, L_1 = 1 + alpha - x,
    (k+1) L_{k+1} = (2k + 1 + alpha - x) L_k - (k + alpha) L_{k-1}
    (forward-stable for alpha >= 0, which is how it is used here).
    """
    degree, alpha, x = np.broadcast_arrays(np.asarray(degree), np.asarray(alpha, float),
                                           np.asarray(x, float))
    result = np.ones_like(x)
    previous, current = np.zeros_like(x), np.ones_like(x)
    for k in range(int(degree.max(initial=0))):
        previous, current = current, ((2 * k + 1 + alpha - x) * current
                                      - (k + alpha) * previous) / (k + 1)
        result = np.where(degree == k + 1, current, result)
    return result


def step_response(t: Any, order: int, max_derivative: int, bandwidth: float) -> np.ndarray:
    """y^(m)(t) for m = 0..max_derivative of (w/(s+w))^order; (len(t), max_derivative+1).

    t [s] (>= 0), bandwidth w [rad/s]; y^(m) in [1/s^m].
    """
    n = order
    x = bandwidth * np.asarray(t, dtype=float)[:, None]
    out = np.empty((x.shape[0], max_derivative + 1))
    out[:, 0] = gammainc(n, x[:, 0])
    m = np.arange(1, max_derivative + 1)[None, :]
    low = m <= n          # alpha <= 0: use L_{n-1}^(m-n) = (-x)^(n-m) (m-1)!/(n-1)! L_{m-1}^(n-m)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        log_x = np.where(low & (m < n), (n - m) * np.log(x), 0.0)
        log_scale = np.where(low, log_x + gammaln(m) - gammaln(n), 0.0) - x
        sign = np.where(low, 1.0, (-1.0) ** (m - n))
        poly = np.where(low, laguerre(m - 1, n - m, x), laguerre(n - 1, m - n, x))
        values = sign * poly * np.exp(log_scale)
    out[:, 1:] = np.where(np.isfinite(values), values, 0.0) * bandwidth ** m
    return out


class FilteredStep(Trajectory):
    """q(t) = q_start + (q_goal - q_start) y(t), y the filtered unit step.

    Attributes: ``order`` n (= ``smoothness``), ``bandwidth`` w [rad/s],
    ``tolerance``, ``duration`` [s]: every joint is within tolerance * |step|
    of its goal from then on. After ``duration`` the exact filter response is
    still evaluated (residual below the tolerance, derivatives tiny but not
    zero) so that every derivative stays continuous; before t = 0 it rests.
    """

    order: int
    bandwidth: float
    tolerance: float

    def __init__(self, q_start: Any, q_goal: Any, order: int, bandwidth: float, tolerance: float,
                 duration: float) -> None:
        self.order = order
        self.bandwidth = bandwidth
        self.tolerance = tolerance
        super().__init__(q_start, q_goal, duration, smoothness=order)

    def _describe(self) -> list[str]:
        return [f"bandwidth {self.bandwidth:.4g} rad/s"]

    def _rest_masks(self, t: np.ndarray, side: str) -> tuple[np.ndarray, np.ndarray]:
        before = t < 0.0 if side == "right" else t <= 0.0
        return before, np.zeros_like(before)

    def _evaluate(self, t: np.ndarray, order: int, side: str) -> np.ndarray:
        y = step_response(t, self.order, order, self.bandwidth)
        out = (self.q_goal - self.q_start)[None, None, :] * y[:, :, None]
        out[:, 0] += self.q_start
        return out


def filtered_step(q_start: Any, q_goal: Any, order: int = 16, duration: float | None = None,
                  bandwidth: float | None = None, tolerance: float = 1e-6) -> FilteredStep:
    """Step from q_start to q_goal (N,) [rad] through (w/(s+w))^order.

    Give exactly one of ``duration`` [s] (settling time to ``tolerance`` of
    the step: w = gammainccinv(order, tolerance) / duration) or
    ``bandwidth`` w [rad/s]. The smoothness is ``order``.
    """
    order = _validate.integer("order", order, 1)
    tolerance = _validate.positive_number("tolerance", tolerance)
    if tolerance >= 1:
        raise InputError(f"tolerance must be below 1 (a fraction of the step), got {tolerance}")
    if (duration is None) == (bandwidth is None):
        raise InputError("give exactly one of duration [s] or bandwidth [rad/s], "
                         f"got duration={duration!r}, bandwidth={bandwidth!r}")
    settle = float(gammainccinv(order, tolerance))   # w * duration
    if duration is not None:
        duration = _validate.positive_number("duration", duration)
        bandwidth = settle / duration
    else:
        bandwidth = _validate.positive_number("bandwidth", bandwidth)
        duration = settle / bandwidth
    return FilteredStep(q_start, q_goal, order, bandwidth, tolerance, duration)
