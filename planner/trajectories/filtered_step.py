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
the smoothness is n. The factor w^m is taken into the exponent where it
alone would overflow, so y^(m)(0) stays exactly 0 for m < n at any order.

Orders up to MAX_ORDER (200) are supported: measured against exact rational
Leibniz sums at x = w t from 0 to 1.3 times the settling point, every
derivative m <= n is within 4e-13 of its peak for n <= 200 (3e-12 up to n =
500; the limit is the cost, one recurrence step per degree, not the
accuracy). Since |y^(m)| <= w^m (the dimensionless derivatives peak at 1,
m = n, t = 0), asking for a derivative m whose peak w^m |q_goal - q_start|
exceeds MAX_VALUE (1e300) is refused (a duration too short for that order
in double precision), naming the highest derivative that works.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._special import gammainc, gammainccinv, gammaln
from .. import _validate
from .._validate import InputError
from . import kernels
from .base import Trajectory

__all__ = ["MAX_ORDER", "MAX_VALUE", "FilteredStep", "filtered_step", "laguerre", "step_response",
           "step_response_reference"]

#: the highest filter order (the closed forms are verified to it against exact rationals)
MAX_ORDER = 200
#: the largest derivative value a filtered step may reach [rad/s^n] (double precision: 1.8e308)
MAX_VALUE = 1e300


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

    t [s] (>= 0), bandwidth w [rad/s]; y^(m) in [1/s^m]. The compiled loop of
    :func:`planner.trajectories.kernels.step_response` (the same forms, tested equal to
    :func:`step_response_reference`).
    """
    x = bandwidth * np.asarray(t, dtype=float)
    out = np.empty((x.shape[0], max_derivative + 1))
    out[:, 0] = gammainc(order, x)
    kernels.step_response(x, order, max_derivative, bandwidth, out)
    return out


def step_response_reference(t: Any, order: int, max_derivative: int, bandwidth: float) -> np.ndarray:
    """:func:`step_response` in numpy, the readable reference (whole-array Laguerre recurrences)."""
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
        power = np.power(float(bandwidth), m)  # w^m, or in the exponent where it overflows
        scale = np.where(np.isfinite(power), np.exp(log_scale) * power,
                         np.exp(log_scale + m * np.log(bandwidth)))
        values = sign * poly * scale
    out[:, 1:] = np.where(np.isnan(values), 0.0, values)  # far past settling: 0 * overflow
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
        self._step = self.q_goal - self.q_start
        self._log_size = math.log(max(float(np.max(np.abs(self._step))), 1e-300))  # of |step|

    def _describe(self) -> list[str]:
        return [f"bandwidth {self.bandwidth:.4g} rad/s"]

    def derivatives(self, t: Any, order: int, *, side: str = "right") -> np.ndarray:
        """As :meth:`Trajectory.derivatives`; a derivative whose peak w^order |q_goal - q_start|
        exceeds MAX_VALUE (beyond double precision) is refused, naming what works."""
        order = _validate.integer("order", order, 0)
        log_peak = order * math.log(self.bandwidth) + self._log_size  # of w^order |step|
        if order <= self.smoothness and log_peak > math.log(MAX_VALUE):
            highest = int((math.log(MAX_VALUE) - self._log_size) / math.log(self.bandwidth))
            shortest = self.duration * math.exp((log_peak - math.log(MAX_VALUE)) / order)
            raise InputError(
                f"derivative {order} of this filtered step (order {self.order} over "
                f"{self.duration:.3g} s, bandwidth {self.bandwidth:.3g} rad/s) reaches "
                f"1e{log_peak / np.log(10):.0f} rad/s^{order}, beyond double precision: ask for "
                f"derivatives up to {highest}, or use a duration of at least {shortest:.3g} s")
        return super().derivatives(t, order, side=side)

    def _rest_masks(self, t: np.ndarray, side: str) -> tuple[np.ndarray, np.ndarray]:
        before = t < 0.0 if side == "right" else t <= 0.0
        return before, np.zeros_like(before)

    def _evaluate(self, t: np.ndarray, order: int, side: str) -> np.ndarray:
        return kernels.step_motion(step_response(t, self.order, order, self.bandwidth), self.q_start,
                                   self._step)


def filtered_step(q_start: Any, q_goal: Any, order: int = 16, duration: float | None = None,
                  bandwidth: float | None = None, tolerance: float = 1e-6) -> FilteredStep:
    """Step from q_start to q_goal (N,) [rad] through (w/(s+w))^order.

    Give exactly one of ``duration`` [s] (settling time to ``tolerance`` of
    the step: w = gammainccinv(order, tolerance) / duration) or
    ``bandwidth`` w [rad/s]. The smoothness is ``order`` (1..MAX_ORDER = 200);
    derivatives that would overflow double precision are refused when asked for.
    """
    order = _validate.integer("order", order, 1)
    if order > MAX_ORDER:
        raise InputError(f"order must be at most {MAX_ORDER} (the closed forms are verified to "
                         f"that order; elastic models need at most 2N + 3 = 27 for 12 joints), "
                         f"got {order}")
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
