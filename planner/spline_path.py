"""Geometric joint-space path through waypoints: an interpolating B-spline q(s).

s in [0, 1] by chord length (s_i proportional to the summed joint-space
distance up to waypoint i). The spline has odd degree k and knots at the
waypoints; the (k-1)/2 conditions per end are q^(j) = 0 for
j = 2..(k+1)/2 (the natural spline for k = 3). For conditioning the spline
is built in u = c s with c = k * (segments), so that a knot interval has
length ~ k and the high derivative conditions are well scaled;
q^(j)(s) = c^j spline^(j)(c s) exactly.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.interpolate import make_interp_spline
from toppra.interpolator import AbstractGeometricPath

from . import _checks

#: Largest accepted waypoint interpolation residual, relative to the path's extent.
INTERPOLATION_TOLERANCE = 1e-9
#: Warn when the path leaves the waypoints' bounding box by this fraction of its largest side.
OVERSHOOT_WARNING = 0.25


def waypoint_array(waypoints) -> np.ndarray:
    """Waypoints as a finite (M, N) array with M >= 2, or a clear ValueError."""
    try:
        array = np.asarray(waypoints, dtype=float)
    except (TypeError, ValueError) as error:
        raise ValueError("waypoints must be a list of joint vectors of equal length "
                         f"(ragged or non-numeric input): {error}") from error
    if array.ndim != 2:
        raise ValueError("waypoints must be a list of joint vectors, i.e. a 2-D array "
                         f"(waypoints x joints), got shape {array.shape}")
    if array.shape[0] < 2 or array.shape[1] < 1:
        raise ValueError(f"need at least 2 waypoints with at least one joint, got shape {array.shape}")
    for i, point in enumerate(array):
        _checks.joint_vector(f"waypoints[{i}]", point)
    return array


class SplinePath(AbstractGeometricPath):
    """q(s), s in [0, 1], through ``waypoints`` (M, N) [rad] with odd ``degree`` k."""

    def __init__(self, waypoints, degree: int) -> None:
        points = waypoint_array(waypoints)
        if degree < 1 or degree % 2 == 0:
            raise ValueError(f"spline degree must be odd and positive, got {degree}")
        chords = np.linalg.norm(np.diff(points, axis=0), axis=1)
        repeated = np.flatnonzero(chords == 0)
        if repeated.size:
            raise ValueError(f"waypoints {repeated[0]} and {repeated[0] + 1} coincide")
        self.parameters = np.r_[0.0, np.cumsum(chords)] / chords.sum()
        self.parameters[-1] = 1.0
        self.points = points
        self.degree = degree
        self.scale = float(degree * (points.shape[0] - 1))
        zeros = np.zeros(points.shape[1])
        ends = [(j, zeros) for j in range(2, (degree + 1) // 2 + 1)]
        spline = make_interp_spline(self.scale * self.parameters, points, k=degree,
                                    bc_type=(ends, ends))
        self._splines = [spline] + [spline.derivative(j) for j in range(1, degree + 1)]
        residual = np.max(np.abs(spline(self.scale * self.parameters) - points))
        extent = 1.0 + np.max(np.abs(points))
        if not residual <= INTERPOLATION_TOLERANCE * extent:
            raise ValueError(
                f"degree-{degree} spline misses the waypoints by {residual:.1e} rad "
                f"(ill-conditioned); use fewer waypoints or a lower smoothness")
        low, high = points.min(axis=0), points.max(axis=0)
        dense = self(np.linspace(0.0, 1.0, 200 * points.shape[0]))
        #: How far [rad] the path leaves the waypoints' bounding box, per joint.
        self.overshoot = np.maximum(dense.max(axis=0) - high, low - dense.min(axis=0)).clip(0)
        if self.overshoot.max() > OVERSHOOT_WARNING * np.max(high - low):
            warnings.warn(f"degree-{degree} path overshoots its waypoints by up to "
                          f"{self.overshoot.max():.3g} rad; high-degree interpolation of many "
                          f"or unevenly spaced waypoints oscillates", RuntimeWarning, stacklevel=3)

    @property
    def dof(self) -> int:
        return self.points.shape[1]

    @property
    def path_interval(self) -> np.ndarray:
        return np.array([0.0, 1.0])

    @property
    def waypoints(self):
        return self.parameters, self.points

    def __call__(self, path_positions, order: int = 0) -> np.ndarray:
        """q^(order)(s) [rad]; (N,) for scalar s, else (len(s), N)."""
        s = np.asarray(path_positions, dtype=float)
        if order > self.degree:
            return np.zeros(s.shape + (self.dof,))
        return self.scale ** order * self._splines[order](self.scale * s)

    def taylor(self, s: np.ndarray, order: int) -> np.ndarray:
        """Taylor coefficients q^(k)(s)/k!, k = 0..order; (len(s), order+1, N)."""
        s = np.asarray(s, dtype=float)
        factorial = 1.0
        columns = []
        for k in range(order + 1):
            factorial *= max(k, 1)
            columns.append(self(s, k) / factorial)
        return np.stack(columns, axis=1)
