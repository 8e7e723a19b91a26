"""Geometric joint-space path through waypoints: a local blend of parabolas q(s).

s in [0, 1] by chord length (s_i proportional to the summed joint-space
distance up to waypoint i; h_i = s_{i+1} - s_i). Every waypoint p_i has a
local quadratic L_i(s) = p_i + g_i (s - s_i) + c_i (s - s_i)^2, and between
two waypoints the path blends the two neighbouring quadratics:

    q(s) = (1 - S(u)) L_i(s) + S(u) L_{i+1}(s),   u = (s - s_i) / h_i in [0, 1],

with the smoothstep S(u) = I_u(m+1, m+1) (regularized incomplete beta
function: degree 2m+1, S(0) = 0, S(1) = 1, S^(j) = 0 at both ends for
j = 1..m). S and 1 - S vanish to order m+1 at u = 0 and u = 1, so on both
sides of s_i the path agrees with L_i to order m: q(s_i) = p_i exactly,
q' = g_i, q'' = 2 c_i, q^(3..m) = 0 there, and q is C^m (pieces of degree
2m+3). Nothing is solved globally: a piece depends on p_{i-1}..p_{i+2} only.

Per joint, with the chord slopes d0 = (p_i - p_{i-1}) / h_{i-1} and
d1 = (p_{i+1} - p_i) / h_i, L_i is the Catmull-Rom parabola through
p_{i-1}, p_i, p_{i+1} (g_i the chord-weighted central difference), limited
so that it cannot overshoot:

    g_i = minmod(g_CR, 2 d0, 2 d1),
    c_i = minmod((g_i - d0) / h_{i-1}, (d1 - g_i) / h_i)

(minmod: 0 if the signs differ, else the argument of least magnitude; the
two curvatures are those of the parabolas with slope g_i through p_{i-1} and
through p_{i+1}). Unlimited, both equal the Catmull-Rom values; g_i = 0
where p_i is an extremum of the joint. The end quadratics L_0, L_{M-1} pass
through the two end waypoints with the curvature of their neighbour (for two
waypoints: the straight line). Keeping a curvature at the waypoints matters:
blending tangent lines instead (derivatives 2..m zero at the waypoints)
bends only mid-segment and made TOPP-RA 4-18 % slower on the test paths.

Why it cannot ring: the parabola with slope g_i through p_{i+1} is monotone
on [s_i, s_{i+1}] (its end slopes g_i and 2 d1 - g_i have the sign of d1, as
0 <= g_i / d1 <= 2); L_i lies between it and the line p_i + g_i (s - s_i),
which stays in range if g_i / d1 <= 1, and equals it if g_i / d1 > 1 (then
g_i < d0 and the other curvature is the larger). So each joint of L_i stays
between its values at p_i and p_{i+1} on [s_i, s_{i+1}] (and likewise on
[s_{i-1}, s_i]; L_0 as |c_1| h_0 <= |d0|); the same holds for L_{i+1}, and
q is their convex combination (0 <= S <= 1). Hence every segment stays in
the box spanned by its two waypoints: the path never leaves the waypoints'
bounding box, for any number or spacing of waypoints. The limiter is odd and
homogeneous in the data, so collinear waypoints give a path on their line (a
straight line at constant speed if they are in order).

S^(k) comes from Rodrigues' formula, S' = (u (1 - u))^m / B(m+1, m+1) with
d^j/du^j (u (1 - u))^m = (-1)^j j! (u (1 - u))^(m-j) P_j^(m-j, m-j)(2u - 1)
for j <= m and (-1)^m j! P_(2m-j)^(j-m, j-m)(2u - 1) for j >= m (Jacobi
polynomials by their stable recurrence); the binomial sums they replace
lose up to 8 digits at m = 27.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._special import betainc, eval_jacobi
from .. import _validate
from .._validate import InputError
from . import kernels
from .toppra_import import AbstractGeometricPath

__all__ = ["WaypointPath", "minmod", "smoothstep_taylor"]


def smoothstep_taylor(u: Any, m: int, order: int) -> np.ndarray:
    """Taylor coefficients S^(k)(u)/k!, k = 0..order, of S(u) = I_u(m+1, m+1); (order+1, len(u)).

    u in [0, 1]. Accurate to ~1e-14 of max |S^(k)| for m up to at least 30.
    """
    u = np.atleast_1d(np.asarray(u, dtype=float))
    out = np.zeros((order + 1, u.size))
    out[0] = betainc(m + 1, m + 1, u)
    x, w = 2.0 * u - 1.0, u * (1.0 - u)
    inverse_beta = (2 * m + 1) * math.comb(2 * m, m)            # 1 / B(m+1, m+1)
    for k in range(1, min(order, 2 * m + 1) + 1):               # S_k = b^(k-1) / (k! B)
        j = k - 1
        if j <= m:
            value = (-1) ** j * w ** (m - j) * eval_jacobi(j, m - j, m - j, x)
        else:
            value = (-1) ** m * eval_jacobi(2 * m - j, j - m, j - m, x)
        out[k] = value * (inverse_beta / k)
    return out


def minmod(*values: np.ndarray) -> np.ndarray:
    """Elementwise: 0 where the signs differ, else the value of least magnitude."""
    stacked = np.stack(np.broadcast_arrays(*values))
    same = np.all(stacked > 0, axis=0) | np.all(stacked < 0, axis=0)
    return np.where(same, np.sign(stacked[0]) * np.min(np.abs(stacked), axis=0), 0.0)


class WaypointPath(AbstractGeometricPath):
    """q(s), s in [0, 1], through ``waypoints`` (M, N) [rad], C^``smoothness`` (see module doc).

    Attributes: ``points`` (M, N), ``parameters`` s_i (M,), ``smoothness`` m,
    ``degree`` of the pieces (2m+3), ``local`` (3, M, N): the Taylor
    coefficients p_i, g_i, c_i of L_i at s_i (the path's own up to order 2;
    orders 3..m vanish there), ``overshoot`` (N,): how far [rad] a dense
    sample leaves the waypoints' bounding box (zero up to rounding).
    """

    points: np.ndarray
    parameters: np.ndarray
    smoothness: int
    degree: int
    local: np.ndarray
    overshoot: np.ndarray

    def __init__(self, waypoints: Any, smoothness: int) -> None:
        points = _validate.waypoints(waypoints)
        self.smoothness = m = _validate.integer("smoothness", smoothness, 1)
        chords = np.linalg.norm(np.diff(points, axis=0), axis=1)
        repeated = np.flatnonzero(chords == 0)
        if repeated.size:
            raise InputError(f"waypoints {repeated[0]} and {repeated[0] + 1} coincide")
        self.parameters = np.r_[0.0, np.cumsum(chords)] / chords.sum()
        self.parameters[-1] = 1.0
        self.points = points
        self.degree = 2 * m + 3
        h = np.diff(self.parameters)[:, None]
        d = np.diff(points, axis=0) / h                           # chord slopes (M-1, N)
        g = np.empty_like(points)
        c = np.zeros_like(points)
        if points.shape[0] > 2:
            h0, h1, d0, d1 = h[:-1], h[1:], d[:-1], d[1:]
            g[1:-1] = minmod((h1 * d0 + h0 * d1) / (h0 + h1), 2.0 * d0, 2.0 * d1)
            c[1:-1] = minmod((g[1:-1] - d0) / h0, (d1 - g[1:-1]) / h1)
            c[0], c[-1] = c[1], c[-2]
        g[0] = d[0] - c[0] * h[0]                                 # through p_0, p_1
        g[-1] = d[-1] + c[-1] * h[-1]                             # through p_{M-2}, p_{M-1}
        self.local = np.stack([points, g, c])
        # L_{i+1} - L_i about s_i, from the chords (rounding relative to the segment)
        g1, c1 = g[1:] - 2.0 * c[1:] * h, c[1:]
        self._difference = np.stack([np.diff(points, axis=0) - (g1 + c1 * h) * h,
                                     g1 - g[:-1], c1 - c[:-1]])
        low, high = points.min(axis=0), points.max(axis=0)
        dense = self(np.linspace(0.0, 1.0, 200 * points.shape[0]))
        self.overshoot = np.maximum(dense.max(axis=0) - high, low - dense.min(axis=0)).clip(0)

    def __repr__(self) -> str:
        return (f"WaypointPath({len(self.points)} waypoints, {self.dof} joints, C^{self.smoothness}, "
                f"s in [0, 1], pieces of degree {self.degree})")

    @property
    def dof(self) -> int:
        return self.points.shape[1]

    @property
    def path_interval(self) -> np.ndarray:
        return np.array([0.0, 1.0])

    @property
    def waypoints(self):
        return self.parameters, self.points

    def __call__(self, path_positions: Any, order: int = 0) -> np.ndarray:
        """q^(order)(s) [rad]; (N,) for scalar s, else (len(s), N)."""
        s = np.asarray(path_positions, dtype=float)
        value = self.taylor(s.ravel(), order)[:, order] * math.factorial(order)
        return value[0] if s.ndim == 0 else value

    def taylor(self, s: Any, order: int, side: str = "right") -> np.ndarray:
        """Taylor coefficients q^(k)(s)/k!, k = 0..order; (len(s), order+1, N).

        s is clipped to [0, 1]; at a waypoint, ``side`` picks the piece
        (the coefficients agree to order m). Compiled
        (:func:`planner.trajectories.kernels.path_series`, tested equal to
        :meth:`taylor_reference`).
        """
        s = np.atleast_1d(np.asarray(s, dtype=float))
        identity = np.zeros((s.size, order + 1))  # the series of s itself: s + h
        identity[:, 0] = s
        if order:
            identity[:, 1] = 1.0
        return self.series(identity, side)

    def series(self, inner: np.ndarray, side: str = "right") -> np.ndarray:
        """Taylor coefficients (T, K+1, N) of q(s(t)), from those of s(t) ``inner`` (T, K+1)
        (s clipped to [0, 1]; ``side`` as in :meth:`taylor`): the path composed with a path
        parameter in one compiled pass."""
        i = self.segment(inner[:, 0], side)
        return kernels.path_series(inner, i, self.parameters, self.local, self._difference,
                                   self.smoothness)

    def segment(self, s: np.ndarray, side: str = "right") -> np.ndarray:
        """Index i of the segment [s_i, s_{i+1}] holding each s (clipped to [0, 1])."""
        b = self.parameters
        s = np.minimum(np.maximum(s, 0.0), 1.0)  # np.clip and np.searchsorted: 2-3x slower
        return np.minimum(np.maximum(b.searchsorted(s, side=side) - 1, 0), b.size - 2)

    def taylor_reference(self, s: Any, order: int, side: str = "right") -> np.ndarray:
        """:meth:`taylor` in numpy, the readable reference."""
        s = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, 1.0)
        b = self.parameters
        i = self.segment(s, side)
        x, h = s - b[i], b[i + 1] - b[i]
        blend = smoothstep_taylor(np.clip(x / h, 0.0, 1.0), self.smoothness, order)
        blend /= h ** np.arange(order + 1)[:, None]
        q = np.zeros((order + 1, s.size, self.dof))
        x = x[:, None]                    # q = L_i + S (L_{i+1} - L_i), D quadratic
        base, change = _series(self.local[:, i], x), _series(self._difference[:, i], x)
        for j in range(min(order, 2) + 1):
            q[j] += base[j]
            q[j:] += blend[:order + 1 - j, :, None] * change[j]
        return np.moveaxis(q, 0, 1)


def _series(coefficients: np.ndarray, x: np.ndarray) -> tuple:
    """Taylor coefficients at x of the quadratics a + b x + c x^2, coefficients (3, ...)."""
    a, b, c = coefficients
    return a + (b + c * x) * x, b + 2.0 * c * x, c
