"""``smooth(motion, order)``: a motion made smooth to ``order`` by the toolkit's exact smoothing.

The smoothed motion is y = B * q, q extended at rest before its start and after its end, B the
cascade of m equal moving averages of width w (:mod:`planner.trajectories.smoothing`: the
uniform B-spline kernel of degree m - 1 on [0, m w], nonnegative, unit area). Each box makes q
one order smoother, so a motion of smoothness s (derivatives 0..s-1 continuous) needs
m = order - s boxes. It is computed exactly on q's velocity (zero outside the motion), then
integrated from the start position: y is again exact pieces.

* **What is smoothed.** A piecewise-polynomial trajectory (the toolkit's own, pydrake,
  Ruckig and TOPP-RA objects through :func:`planner.trajectories.adapters.as_trajectory`,
  time stretches of these) exactly as it is. A **log** (samples with fewer derivatives than
  the robot needs) by its samples' linear interpolant (smoothness 1, so m = order - 1 boxes;
  velocity columns are not used): the data themselves, not a reconstruction, so that a jump in
  the samples is averaged, not fitted. Its deviation from the same smoothing of the unknown continuous motion is the
  interpolant's, about h^2/12 y'' (h the sample step: 1e-7 of y'' at 1 kHz), plus the
  rounding of the samples, amplified by the k-th derivative of B: at most 2^k sigma / w^k in
  y^(k). The check reports that (:mod:`planner.limits.smoothed_logs`).
* **Time.** The smoothed motion starts when the motion starts (t = 0), lags it by half the
  total width m w / 2 and ends m w later: it is ``smoothing_time`` = m w longer. Where the
  motion does not rest at an end (a log cut mid-motion), the smoothing adds a stop there.
* **Default order**: 2 N + 3 for N joints -- the smoothness the elastic model of any robot of
  N joints can need (a generic chain needs 2 N + 2 derivatives; trees and robots with
  orthogonal axes need fewer); the command line and ``retime`` use robot.required_order + 1.
* **Default width** of one box: DEFAULT_BOX_WIDTH = 10 ms, and at most MAX_SHARE (25 %) of the
  motion's duration in all. The elastic modes of arms lie at 5-50 Hz: boxes of 10 ms average
  over less than their period, so the motor torques keep their shape, while the m-th derivative
  of a jump of size J of the k-th grows only like J (2 / w)^m (shorter boxes make it, and
  with it the elastic motor torques, spiky). Give ``width`` [s] to choose another.

A motion already smooth to ``order`` is returned as it is (nothing added).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import _validate
from .._validate import InputError
from .adapters import as_trajectory, polynomial_pieces
from .pieces import PiecewiseTrajectory, PolynomialPieces
from .smoothing import MAX_SMOOTHNESS, BoxSmoothed, smooth_rest_to_rest

__all__ = ["DEFAULT_BOX_WIDTH", "MAX_SHARE", "MAX_SMOOTHED_SAMPLES", "Smoothed", "smooth",
           "smooth_samples"]

DEFAULT_BOX_WIDTH = 0.01  # [s] per box
MAX_SHARE = 0.25  # the default boxes take at most this share of the duration in all
MAX_SMOOTHED_SAMPLES = 200_000  # a log smoothed exactly has about this many pieces at most


class Smoothed(BoxSmoothed, PiecewiseTrajectory):
    """A motion smoothed by ``smooth`` (module docstring).

    Attributes (besides those of :class:`PiecewiseTrajectory`): ``original`` (the motion
    smoothed), ``box_widths`` [s], ``smoothing_time`` = their sum [s] (the added duration),
    ``of_samples`` (True: a log's samples were smoothed, through their linear interpolant),
    ``base_smoothness`` (the smoothness of what was smoothed)."""

    def __init__(self, position: PolynomialPieces, smoothness: int, original: Any,
                 box_widths: np.ndarray, of_samples: bool, base_smoothness: int) -> None:
        start = position.derivatives(position.breakpoints[:1], 0)[0, 0]
        end = position.derivatives(position.breakpoints[-1:], 0, side="left")[0, 0]
        super().__init__(start, end, position, smoothness)
        self.original, self.box_widths = original, np.asarray(box_widths, float)
        self.smoothing_time = float(np.sum(self.box_widths))
        self.of_samples, self.base_smoothness = bool(of_samples), int(base_smoothness)
        self._tail = 0.0 if of_samples else float(getattr(original, "default_tail", 0.0))

    def _describe(self) -> list[str]:
        what = "samples" if self.of_samples else type(self.original).__name__
        return [f"{what} + {self.smoothing_time:.3g} s smoothing ({len(self.box_widths)} boxes of "
                f"{1e3 * self.box_widths[0]:.3g} ms)" if len(self.box_widths) else what]

    @property
    def breakpoints(self) -> np.ndarray:
        """Its start and end only: q^(smoothness) jumps at every piece, but a motion smoothed for
        a robot (order K + 1) has continuous motor torques; the check's peak refinement handles
        their kinks (as for logs)."""
        return np.array([0.0, self.duration])

    @property
    def default_tail(self) -> float:
        return self._tail

    def describe_smoothing(self) -> str:
        """One sentence for reports: what was smoothed, the boxes, the time added."""
        m, w = len(self.box_widths), (self.box_widths[0] if len(self.box_widths) else 0.0)
        what = ("the log's samples (their linear interpolant)" if self.of_samples
                else f"the {type(self.original).__name__} (C^{self.base_smoothness - 1})")
        return (f"smoothed {what} by {m} moving averages of {1e3 * w:.4g} ms to C^{self.smoothness - 1}: "
                f"{self.smoothing_time:.4g} s added (the smoothed motion starts with the original, "
                f"lags it by {self.smoothing_time / 2:.4g} s and ends {self.smoothing_time:.4g} s later)")


def _velocity(pieces: PolynomialPieces) -> PolynomialPieces:
    """q' of pieces q (degree D -> D - 1)."""
    if pieces.degree == 0:
        return PolynomialPieces(pieces.breakpoints, np.zeros_like(pieces.coeffs))
    powers = np.arange(1, pieces.degree + 1)[None, :, None]
    return PolynomialPieces(pieces.breakpoints, pieces.coeffs[:, 1:] * powers)


def _linear_interpolant(t: np.ndarray, q: np.ndarray) -> PolynomialPieces:
    """The samples' velocity, piecewise constant: the derivative of their linear interpolant."""
    return PolynomialPieces.piecewise_constant(t, np.diff(q, axis=0) / np.diff(t)[:, None])


def smooth_samples(t: np.ndarray, q: np.ndarray, widths: np.ndarray) -> PolynomialPieces:
    """The linear interpolant of samples t (T,) [s] from 0, q (T, N) [rad], smoothed by boxes of
    ``widths`` [s]: exact pieces on [0, t_end + sum(widths)]."""
    return smooth_rest_to_rest(_linear_interpolant(t, q), widths, [q[0]])


def smooth(motion: Any, order: int | None = None, *, width: float | None = None) -> Any:
    """``motion`` smoothed to ``order`` (derivatives 0..order-1 continuous, the order-th
    bounded) by m equal boxes of ``width`` [s] each (module docstring). ``motion``: a toolkit
    trajectory, a log (a :class:`planner.samples.SampledTrajectory` whose ``is_log``) or a pydrake / Ruckig / TOPP-RA object.
    Returns a :class:`Smoothed` (or ``motion`` itself, converted, if it is smooth enough)."""
    is_log = bool(getattr(motion, "is_log", False))  # samples with fewer derivatives than needed
    trajectory = motion if is_log else as_trajectory(motion)
    n = trajectory.num_joints
    order = 2 * n + 3 if order is None else _validate.integer("order", order, 1)
    if order > MAX_SMOOTHNESS:
        raise InputError(f"order must be at most {MAX_SMOOTHNESS} (each box raises the polynomial "
                         f"degree by one; elastic models need at most 2N + 3 = 27 for 12 joints), "
                         f"got {order}")
    if is_log:
        if len(trajectory.times) > MAX_SMOOTHED_SAMPLES:
            raise InputError(f"{trajectory.source or 'the log'}: {len(trajectory.times):,} samples; "
                             f"smoothing logs of more than {MAX_SMOOTHED_SAMPLES:,} samples is not "
                             f"supported (its exact pieces would not fit in memory): check it "
                             f"unsmoothed, or smooth a part of it")
        velocity, base = _linear_interpolant(trajectory.times, trajectory.samples[:, 0]), 1
    else:
        pieces = polynomial_pieces(trajectory)
        base = int(trajectory.smoothness)
        if base >= order:
            return trajectory
        if pieces is None:
            raise InputError(
                f"smooth() needs a piecewise-polynomial motion (the toolkit's pieces, a pydrake "
                f"PiecewisePolynomial or BsplineTrajectory, a ruckig.Trajectory, a TOPP-RA output, "
                f"or a log), got {trajectory!r}")
        velocity = _velocity(pieces)
    boxes = max(order - base, 0)
    duration = float(trajectory.duration)
    if width is None:
        width = min(DEFAULT_BOX_WIDTH, MAX_SHARE * duration / max(boxes, 1)) if duration > 0 else DEFAULT_BOX_WIDTH
    else:
        width = _validate.positive_number("width", width, "s")
    widths = np.full(boxes, float(width))
    position = smooth_rest_to_rest(velocity, widths, [np.asarray(trajectory.q_start, float)])
    return Smoothed(position, base + boxes, motion, widths, is_log, base)
