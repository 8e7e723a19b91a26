"""Trajectory base class and exact piecewise polynomials.

Conventions (all generators): time t [s], joint values [rad]. Before t = 0 a
trajectory rests at ``q_start``, after ``duration`` at ``q_goal`` (all
derivatives zero), unless a subclass documents otherwise. Values at a
breakpoint are right-continuous; ``side="left"`` gives the left limits.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from . import _checks
from ._checks import InputError
from dynamics import taylor


class Trajectory(ABC):
    """A rest-to-rest joint motion with exact derivatives.

    Attributes: ``q_start``, ``q_goal`` (N,) [rad]; ``duration`` [s];
    ``smoothness`` r: derivatives 0..r-1 are continuous, the r-th is bounded
    (and may jump at ``breakpoints``).
    """

    def __init__(self, q_start, q_goal, duration: float, smoothness: int) -> None:
        self.q_start = _checks.joint_vector("q_start", q_start)
        self.q_goal = _checks.joint_vector("q_goal", q_goal, self.q_start.size)
        self.duration = float(duration)
        self.smoothness = int(smoothness)

    @property
    def num_joints(self) -> int:
        return self.q_start.size

    @property
    def breakpoints(self) -> np.ndarray:
        """Times [s] where the ``smoothness``-th derivative may jump."""
        return np.array([0.0, self.duration])

    def derivatives(self, t, order: int, *, side: str = "right") -> np.ndarray:
        """Exact derivatives q^(k)(t), k = 0..order [rad/s^k].

        t: scalar or 1-D array [s]. Returns (len(t), order+1, num_joints), or
        (order+1, num_joints) for scalar t. ``side`` picks the right (default)
        or left limit where the ``smoothness``-th derivative jumps.
        """
        order = _checks.integer("order", order, 0)
        if order > self.smoothness:
            raise InputError(
                f"order {order} requested, but this trajectory is only smooth to order "
                f"{self.smoothness} (derivatives 0..{self.smoothness - 1} continuous, "
                f"derivative {self.smoothness} bounded)")
        if side not in ("right", "left"):
            raise InputError(f"side must be 'right' or 'left', got {side!r}")
        scalar = np.ndim(t) == 0
        times = np.atleast_1d(np.asarray(t, dtype=float))
        if times.ndim != 1:
            raise InputError(f"t must be a scalar or a 1-D array, got shape {times.shape}")
        if not np.all(np.isfinite(times)):
            raise InputError("t contains NaN or inf")
        out = np.zeros((times.size, order + 1, self.num_joints))
        before, after = self._rest_masks(times, side)
        out[before, 0] = self.q_start
        out[after, 0] = self.q_goal
        moving = ~(before | after)
        if moving.any():
            out[moving] = self._evaluate(times[moving], order, side)
        return out[0] if scalar else out

    def _rest_masks(self, t: np.ndarray, side: str) -> tuple[np.ndarray, np.ndarray]:
        """Samples resting at the start and at the goal."""
        if side == "right":
            return t < 0.0, t >= self.duration
        return t <= 0.0, t > self.duration

    @abstractmethod
    def _evaluate(self, t: np.ndarray, order: int, side: str) -> np.ndarray:
        """Derivatives (len(t), order+1, N) for samples that are moving."""

    def sample(self, rate_hz: float = 1000.0, order: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Uniform grid from 0 to ``duration`` (both included, step <= 1/rate_hz [s]).

        Returns (t, derivatives(t, order)).
        """
        rate_hz = _checks.positive_number("rate_hz", rate_hz)
        count = int(np.ceil(self.duration * rate_hz - 1e-9)) + 1
        t = np.linspace(0.0, self.duration, max(count, 2))
        return t, self.derivatives(t, order)


def merge_breakpoints(points, tolerance: float) -> np.ndarray:
    """Sorted unique breakpoints; points closer than ``tolerance`` count as one.

    The first and last point are kept exactly.
    """
    points = np.sort(np.asarray(points, dtype=float))
    keep = np.r_[True, np.diff(points) > tolerance]
    merged = points[keep]
    if merged.size > 1 and points[-1] - merged[-2] <= tolerance:
        merged = merged[:-1]
    merged[-1] = points[-1]
    return merged


class PiecewisePolynomial:
    """f(t) = sum_i coeffs[p, i] (t - b_p)^i for b_p <= t <= b_{p+1}.

    ``breakpoints`` (P+1,) increasing [s]; ``coeffs`` (P, D+1, N): the local
    Taylor coefficients f^(i)(b_p)/i! of each piece. Every derivative keeps
    full relative precision (no differencing). Evaluation outside the range
    extrapolates the first or last piece.
    """

    def __init__(self, breakpoints, coeffs) -> None:
        self.breakpoints = np.asarray(breakpoints, dtype=float)
        self.coeffs = np.asarray(coeffs, dtype=float)
        if self.coeffs.ndim != 3 or self.coeffs.shape[0] != self.breakpoints.size - 1:
            raise InputError("coeffs must have shape (pieces, degree+1, N) with pieces = "
                             "len(breakpoints) - 1")
        if np.any(np.diff(self.breakpoints) <= 0):
            raise InputError("breakpoints must be strictly increasing")

    @classmethod
    def piecewise_constant(cls, breakpoints, values) -> "PiecewisePolynomial":
        """Pieces with constant values (P, N)."""
        values = np.asarray(values, dtype=float)
        return cls(breakpoints, values[:, None, :])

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
        index = np.searchsorted(self.breakpoints, t, side=side) - 1
        return np.clip(index, 0, self.num_pieces - 1)

    def taylor(self, t, order: int, side: str = "right") -> np.ndarray:
        """Taylor coefficients f^(k)(t)/k!, shape (len(t), order+1, N)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        index = self.piece_index(t, side)
        local = np.moveaxis(self.coeffs[index], 1, 0)  # (D+1, T, N)
        return np.moveaxis(taylor.shift(local, t - self.breakpoints[index], order), 0, 1)

    def derivatives(self, t, order: int, side: str = "right") -> np.ndarray:
        """f^(k)(t) for k = 0..order, shape (len(t), order+1, N)."""
        return self.taylor(t, order, side) * taylor.factorials(order + 1)[None, :, None]

    def piece_integrals(self) -> np.ndarray:
        """Integral of f over each piece, (P, N)."""
        powers = self.widths[:, None] ** np.arange(1, self.degree + 2)[None, :]
        return np.einsum("pi,pin->pn", powers / np.arange(1, self.degree + 2), self.coeffs)

    def local_antiderivatives(self) -> np.ndarray:
        """Coefficients (P, D+2, N) of integral_{b_p}^{t} f_p on each piece."""
        higher = self.coeffs / np.arange(1, self.degree + 2)[None, :, None]
        return np.concatenate([np.zeros_like(higher[:, :1]), higher], axis=1)

    def antiderivative(self, start_value) -> "PiecewisePolynomial":
        """F with F' = f and F(b_0) = start_value (N,), continuous across pieces."""
        integrals = self.piece_integrals()
        coeffs = self.local_antiderivatives()
        coeffs[:, 0] = np.asarray(start_value, dtype=float) + np.vstack(
            [np.zeros((1, integrals.shape[1])), np.cumsum(integrals, axis=0)[:-1]])
        return PiecewisePolynomial(self.breakpoints, coeffs)


class PiecewiseTrajectory(Trajectory):
    """A trajectory given by one piecewise polynomial q(t) on [0, duration]."""

    def __init__(self, q_start, q_goal, position: PiecewisePolynomial, smoothness: int) -> None:
        if position.breakpoints[0] != 0.0:
            raise InputError("the position polynomial must start at t = 0")
        super().__init__(q_start, q_goal, position.breakpoints[-1], smoothness)
        self.position = position

    @property
    def breakpoints(self) -> np.ndarray:
        return self.position.breakpoints.copy()

    def _evaluate(self, t: np.ndarray, order: int, side: str) -> np.ndarray:
        return self.position.derivatives(t, order, side)
