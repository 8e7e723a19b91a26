"""Exact piecewise polynomials (local Taylor coefficients) and the trajectory made of one.

:class:`PolynomialPieces` is this toolkit's own piecewise polynomial: each piece is stored as
its Taylor coefficients at the piece's start, so every derivative keeps full relative
precision (nothing is differenced). It is deliberately not called ``PiecewisePolynomial``:
pydrake has a class of that name with another interface.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from dynamics import taylor

from .._validate import InputError
from . import kernels
from .base import Trajectory

__all__ = ["PiecewiseTrajectory", "PolynomialPieces", "merge_breakpoints"]


def merge_breakpoints(points: Any, tolerance: float) -> np.ndarray:
    """Sorted unique breakpoints [s]; points closer than ``tolerance`` [s] count as one.

    The first and last point are kept exactly.
    """
    points = np.sort(np.asarray(points, dtype=float))
    keep = np.r_[True, np.diff(points) > tolerance]
    merged = points[keep]
    if merged.size > 1 and points[-1] - merged[-2] <= tolerance:
        merged = merged[:-1]
    merged[-1] = points[-1]
    return merged


class PolynomialPieces:
    """f(t) = sum_i coeffs[p, i] (t - b_p)^i for b_p <= t <= b_{p+1}.

    ``breakpoints`` (P+1,) increasing [s]; ``coeffs`` (P, D+1, N): the local
    Taylor coefficients f^(i)(b_p)/i! of each piece. Every derivative keeps
    full relative precision (no differencing). Evaluation outside the range
    extrapolates the first or last piece.
    """

    def __init__(self, breakpoints: Any, coeffs: Any) -> None:
        self.breakpoints = np.asarray(breakpoints, dtype=float)
        self.coeffs = np.asarray(coeffs, dtype=float)
        if self.coeffs.ndim != 3 or self.coeffs.shape[0] != self.breakpoints.size - 1:
            raise InputError("coeffs must have shape (pieces, degree+1, N) with pieces = "
                             "len(breakpoints) - 1")
        if np.any(np.diff(self.breakpoints) <= 0):
            raise InputError("breakpoints must be strictly increasing")

    @classmethod
    def piecewise_constant(cls, breakpoints: Any, values: Any) -> "PolynomialPieces":
        """Pieces with constant values (P, N)."""
        values = np.asarray(values, dtype=float)
        return cls(breakpoints, values[:, None, :])

    def __repr__(self) -> str:
        b = self.breakpoints
        return (f"PolynomialPieces({self.num_pieces} pieces on [{b[0]:.4g}, {b[-1]:.4g}] s, degree "
                f"{self.degree}, {self.coeffs.shape[2]} columns)")

    @property
    def degree(self) -> int:
        return self.coeffs.shape[1] - 1

    @property
    def num_pieces(self) -> int:
        return self.coeffs.shape[0]

    @property
    def widths(self) -> np.ndarray:
        return np.diff(self.breakpoints)

    def piece_index(self, t: np.ndarray, side: str = "right") -> np.ndarray:
        """Index of the piece holding t (the later one at a breakpoint for 'right')."""
        index = self.breakpoints.searchsorted(t, side=side) - 1
        return np.minimum(np.maximum(index, 0), self.num_pieces - 1)  # np.clip: 3x slower

    def taylor(self, t: Any, order: int, side: str = "right") -> np.ndarray:
        """Taylor coefficients f^(k)(t)/k!, shape (len(t), order+1, N) (compiled:
        :func:`planner.trajectories.kernels.taylor_shift`, tested equal to
        :meth:`taylor_reference`)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        index = self.piece_index(t, side)
        return kernels.taylor_shift(self.coeffs, index, t - self.breakpoints[index], order)

    def taylor_reference(self, t: Any, order: int, side: str = "right") -> np.ndarray:
        """:meth:`taylor` in numpy (``dynamics.taylor.shift``), the readable reference."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        index = self.piece_index(t, side)
        local = np.moveaxis(self.coeffs[index], 1, 0)  # (D+1, T, N)
        return np.moveaxis(taylor.shift(local, t - self.breakpoints[index], order), 0, 1)

    def derivatives(self, t: Any, order: int, side: str = "right") -> np.ndarray:
        """f^(k)(t) for k = 0..order, shape (len(t), order+1, N)."""
        out = self.taylor(t, order, side)
        out *= taylor.factorials(order + 1)[None, :, None]
        return out

    def piece_integrals(self) -> np.ndarray:
        """Integral of f over each piece, (P, N)."""
        powers = self.widths[:, None] ** np.arange(1, self.degree + 2)[None, :]
        return np.einsum("pi,pin->pn", powers / np.arange(1, self.degree + 2), self.coeffs)

    def local_antiderivatives(self) -> np.ndarray:
        """Coefficients (P, D+2, N) of integral_{b_p}^{t} f_p on each piece."""
        higher = self.coeffs / np.arange(1, self.degree + 2)[None, :, None]
        return np.concatenate([np.zeros_like(higher[:, :1]), higher], axis=1)

    def antiderivative(self, start_value: Any) -> "PolynomialPieces":
        """F with F' = f and F(b_0) = start_value (N,), continuous across pieces."""
        integrals = self.piece_integrals()
        coeffs = self.local_antiderivatives()
        coeffs[:, 0] = np.asarray(start_value, dtype=float) + np.vstack(
            [np.zeros((1, integrals.shape[1])), np.cumsum(integrals, axis=0)[:-1]])
        return PolynomialPieces(self.breakpoints, coeffs)


class PiecewiseTrajectory(Trajectory):
    """A trajectory given by one piecewise polynomial ``position`` q(t) on [0, duration] [s]."""

    position: PolynomialPieces

    def __init__(self, q_start: Any, q_goal: Any, position: PolynomialPieces, smoothness: int) -> None:
        if position.breakpoints[0] != 0.0:
            raise InputError("the position polynomial must start at t = 0")
        super().__init__(q_start, q_goal, position.breakpoints[-1], smoothness)
        self.position = position

    @property
    def breakpoints(self) -> np.ndarray:
        return self.position.breakpoints.copy()

    def _describe(self) -> list[str]:
        return [f"{self.position.num_pieces} pieces"]

    def exact_pieces(self) -> PolynomialPieces:
        return self.position

    def _evaluate(self, t: np.ndarray, order: int, side: str) -> np.ndarray:
        return self.position.derivatives(t, order, side)
