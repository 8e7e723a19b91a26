"""Exact smoothing of piecewise polynomials by cascades of moving averages.

A box (moving average) of width w maps f to
    y(t) = (1/w) * integral_{t-w}^{t} f = (F(t) - F(t - w)) / w,   F' = f.
Its kernel is nonnegative with unit area, so |y| <= max |f|, and y is one
order smoother than f. A cascade of m equal boxes is the convolution with the
uniform B-spline of degree m-1 supported on [0, m w].

Rest-to-rest profiles are smoothed at their highest, piecewise-constant
derivative (compact support), then integrated back up: convolution commutes
with differentiation, so every lower derivative is the smoothed one too, and
the peaks of every derivative can only shrink.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .. import _validate
from .._validate import InputError
from . import kernels
from .pieces import PolynomialPieces, merge_breakpoints

#: The smoothest Ruckig / TOPP-RA motion made: each box raises the degree by one and adds
#: breakpoints, so the cost grows about with r^3 (measured, 7 joints: Ruckig 0.02 s at r = 10,
#: 0.6 s at r = 40, 2.5 s at r = 60; TOPP-RA through 4 waypoints 0.9 s at r = 20, 12 s at
#: r = 40, 22 s at r = 50; r = 200 did not finish in 120 s). Elastic models need at most
#: r = 2N + 3 = 27 (N = 12 joints).
MAX_SMOOTHNESS = 40


class BoxSmoothed:
    """What every box-smoothed trajectory declares: its ``box_widths`` [s] and, from them, its
    ``feature_width``, the narrowest box (0 without boxes; see ``Trajectory.feature_width``)."""

    box_widths: np.ndarray

    @property
    def feature_width(self) -> float:
        return float(np.min(self.box_widths)) if len(self.box_widths) else 0.0


def require_smoothness(value: object) -> int:
    """The ``smoothness`` argument of the smoothed generators: an integer in [1, MAX_SMOOTHNESS]."""
    smoothness = _validate.integer("smoothness", value, 1)
    if smoothness > MAX_SMOOTHNESS:
        raise InputError(f"smoothness must be at most {MAX_SMOOTHNESS} (the cost of the exact "
                         f"smoothing grows with its cube; elastic models need at most 2N + 3 = 27 "
                         f"for 12 joints), got {smoothness}")
    return smoothness


def _local_integral(f: PolynomialPieces, piece: np.ndarray, valid: np.ndarray,
                    origins: np.ndarray, order: int) -> np.ndarray:
    """Coefficients in h of integral_{b_p}^{origin + h} f_p for piece p (0 where not valid)."""
    series = np.zeros((origins.size, order + 1, f.coeffs.shape[2]))
    p = piece[valid]
    series[valid] = kernels.taylor_shift(f.local_antiderivatives(), p, origins[valid] - f.breakpoints[p],
                                         order)
    return series


def box_convolve(f: PolynomialPieces, width: float) -> PolynomialPieces:
    """Exact moving average y(t) = (1/w) * integral_{t-w}^{t} f, f = 0 outside its range.

    The result lives on [b_0, b_P + w], on the union of the breakpoints b and
    b + w (points closer than 1e-12 of the span merged). On each output piece
    the window covers the tail of the piece j holding t - w, whole pieces
    j+1..i-1 and the head of the piece i holding t; only these local
    integrals are added, so nothing cancels beyond the window's own size.
    """
    b, pieces = f.breakpoints, f.num_pieces
    edges = merge_breakpoints(np.r_[b, b + width], 1e-12 * (b[-1] - b[0] + width))
    origins = edges[:-1]
    probes = 0.5 * (edges[:-1] + edges[1:])
    i = np.searchsorted(b, probes, side="right") - 1            # piece of t (P: after f)
    j = np.searchsorted(b, probes - width, side="right") - 1    # piece of t - w (-1: before)
    valid_i, valid_j = i < pieces, j >= 0
    order = f.degree + 1
    coeffs = (_local_integral(f, i, valid_i, origins, order)
              - _local_integral(f, j, valid_j, origins - width, order))
    integrals = f.piece_integrals()
    whole = valid_j & (j < i)                                   # tail of piece j is complete
    coeffs[whole, 0] += integrals[j[whole]]
    first, stop = j + 1, np.minimum(i, pieces)                  # whole pieces in between
    for offset in range(int(np.max(stop - first, initial=0))):
        inner = first + offset < stop
        coeffs[inner, 0] += integrals[first[inner] + offset]
    return PolynomialPieces(edges, coeffs / width)


def smooth_rest_to_rest(top: PolynomialPieces, widths: Sequence[float],
                        start_values: Sequence[np.ndarray]) -> PolynomialPieces:
    """Smooth the top derivative of a rest-to-rest motion and integrate back up.

    ``top``: the highest derivative (zero outside its range, starting at 0);
    ``widths``: box widths [s]; ``start_values``: the values of the lower
    derivatives at t = 0, from the next lower one down to the position.
    Returns the smoothed position on [0, T + sum(widths)].
    """
    smoothed = top
    for width in widths:
        smoothed = box_convolve(smoothed, width)
    for value in start_values:
        smoothed = smoothed.antiderivative(value)
    return smoothed
