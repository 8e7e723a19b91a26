"""The trajectory protocol, and the one place of the time-grid rules.

Conventions (all trajectories): time t [s], joint values [rad], derivatives [rad/s^k]. Before
t = 0 a trajectory rests at ``q_start``, after ``duration`` at ``q_goal`` (all derivatives
zero), unless a subclass documents otherwise. Values at a breakpoint are right-continuous;
``side="left"`` gives the left limits.

Time grids (used by the limit check, the export and :meth:`Trajectory.sample`):

* :func:`uniform_grid` -- ``linspace(0, span, n)`` with the fewest n whose step is at most
  1/rate: both ends are samples (the check grid);
* :func:`rate_grid` -- ``t_k = k / rate`` exactly, k = 0, 1, ... while t_k <= span (to 1e-9 of
  a step): the grid a controller runs on (the feed-forward export).

Both refuse grids of more than ``MAX_SAMPLES`` samples.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import _validate
from .._validate import InputError

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

__all__ = ["DEFAULT_TAIL", "HOLD_TAIL", "Hold", "OwnSpan", "Trajectory", "default_tail", "link_velocity_limit",
           "rate_grid", "uniform_grid"]

#: Time evaluated after a trajectory's end by default, as a fraction of its duration.
DEFAULT_TAIL = 0.2
#: The default tail [s] of a trajectory of duration 0 (a :class:`Hold`): 0.1 s at rest, so that
#: its check sees the static torques on a grid (101 samples at 1 kHz) and its export holds them.
HOLD_TAIL = 0.1


class Trajectory(ABC):
    """A rest-to-rest joint motion with exact derivatives (the protocol every planner stage uses).

    Attributes: ``q_start``, ``q_goal`` (N,) [rad]; ``duration`` [s]; ``smoothness`` r:
    derivatives 0..r-1 are continuous, the r-th is bounded (and may jump at
    ``breakpoints`` [s]); ``num_joints`` N; ``default_tail`` [s], the time after
    ``duration`` that a limit check evaluates by default (20 % of the duration).
    """

    q_start: np.ndarray
    q_goal: np.ndarray
    duration: float
    smoothness: int

    def __init__(self, q_start: Any, q_goal: Any, duration: float, smoothness: int) -> None:
        self.q_start = _validate.joint_positions("q_start", q_start)
        self.q_goal = _validate.joint_positions("q_goal", q_goal, self.q_start.size)
        self.duration = float(duration)
        self.smoothness = int(smoothness)

    @property
    def num_joints(self) -> int:
        return self.q_start.size

    def __repr__(self) -> str:
        """One line: ``FilteredStep(7 joints, 0 -> 2 rad, 2.5 s, C^15, ...)``, the generator's
        own facts last (:meth:`_describe`)."""
        smooth = "C^inf" if self.smoothness >= 10**6 else f"C^{self.smoothness - 1}"
        parts = [f"{self.num_joints} joints", f"{_values(self.q_start)} -> {_values(self.q_goal)} rad",
                 f"{self.duration:.4g} s", smooth, *self._describe()]
        return f"{type(self).__name__}({', '.join(parts)})"

    def _describe(self) -> list[str]:
        """What a subclass adds to its repr (short phrases)."""
        return []

    @property
    def breakpoints(self) -> np.ndarray:
        """Times [s] where the ``smoothness``-th derivative may jump."""
        return np.array([0.0, self.duration])

    @property
    def feature_width(self) -> float:
        """The shortest time [s] over which this trajectory's derivatives can form a local
        feature (a peak of a signal that depends on them) between its breakpoints; 0: unknown,
        every piece may be one. A box-smoothed motion declares its narrowest box: between
        breakpoints its highest derivative is then linear in t and the lower ones vary over
        a box or more. The limit check samples a motion whose feature width spans six grid
        steps on its uniform grid alone: its breakpoints are kinks that the peak refinement
        finds (``planner.limits.check.check_grid``)."""
        return 0.0

    @property
    def default_tail(self) -> float:
        """Time [s] a limit check evaluates after ``duration`` by default (HOLD_TAIL for
        duration 0)."""
        return DEFAULT_TAIL * self.duration if self.duration > 0 else HOLD_TAIL

    def derivatives(self, t: Any, order: int, *, side: str = "right") -> np.ndarray:
        """Exact derivatives q^(k)(t), k = 0..order [rad/s^k].

        t: scalar or 1-D array [s]. Returns (len(t), order+1, num_joints), or
        (order+1, num_joints) for scalar t. ``side`` picks the right (default)
        or left limit where the ``smoothness``-th derivative jumps.
        """
        order = _validate.integer("order", order, 0)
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
        if not np.isfinite(times).all():  # the method: np.all's wrapper costs 4 us a call
            raise InputError("t contains NaN or inf")
        before, after = self._rest_masks(times, side)
        moving = ~(before | after)
        if times.size and moving.all():  # the usual case: no copy into a zero array
            out = np.asarray(self._evaluate(times, order, side), dtype=float)
            return out[0] if scalar else out
        out = np.zeros((times.size, order + 1, self.num_joints))
        out[before, 0] = self.q_start
        out[after, 0] = self.q_goal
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
        """Derivatives (len(t), order+1, N) for samples that are moving: a new array, which
        ``derivatives`` may hand to its caller as it is."""

    def exact_pieces(self) -> Any:
        """q(t) on [0, duration] as exact :class:`~planner.trajectories.pieces.PolynomialPieces`
        where this trajectory is piecewise polynomial, else None."""
        return None

    def as_pydrake(self) -> Any:
        """This trajectory as a pydrake ``Trajectory`` (N rows, 1 column, t in [0, duration]):
        a ``PiecewisePolynomial`` of the exact pieces where it is piecewise polynomial, else a
        Python subclass of ``pydrake.trajectories.Trajectory`` that evaluates these exact
        derivatives (:mod:`planner.trajectories.drake_out`)."""
        from .drake_out import as_pydrake

        return as_pydrake(self)

    def sample(self, rate_hz: float = 1000.0, order: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """The :func:`uniform_grid` from 0 to ``duration`` (both included, step <= 1/rate_hz
        [s]) and the derivatives there: (t, derivatives(t, order))."""
        t = uniform_grid(self.duration, rate_hz, name="rate_hz")
        return t, self.derivatives(t, order)


class OwnSpan(Trajectory):
    """A trajectory known on its own time span only (a log's reconstruction, another library's
    object): no breakpoints declared, no rest assumed outside it, ``default_tail`` 0 (a
    subclass clips the times it evaluates to [0, duration])."""

    @property
    def breakpoints(self) -> np.ndarray:
        return np.array([])

    @property
    def default_tail(self) -> float:
        return 0.0

    def _rest_masks(self, t: np.ndarray, side: str) -> tuple[np.ndarray, np.ndarray]:
        none = np.zeros(t.shape, dtype=bool)
        return none, none


def _values(q: np.ndarray) -> str:
    """A joint vector in a few characters: one value if all are equal, else the first ones."""
    if q.size and np.all(q == q[0]):
        return f"{q[0]:.4g}"
    shown = ", ".join(f"{x:.3g}" for x in q[:4])
    return f"[{shown}{', ...' if q.size > 4 else ''}]"


def default_tail(trajectory: Any) -> float:
    """The tail [s] a check evaluates after ``trajectory.duration``: its ``default_tail``, or
    DEFAULT_TAIL of the duration for objects that do not declare one."""
    tail = getattr(trajectory, "default_tail", None)
    if tail is None:
        duration = float(trajectory.duration)
        return DEFAULT_TAIL * duration if duration > 0 else HOLD_TAIL
    return float(tail)


class Hold(Trajectory):
    """Holding the joints still at ``q`` (N,) [rad]: the motion of duration 0 (``q_start`` =
    ``q_goal`` = q, every derivative 0, any order). What ``plan`` returns when the goal is
    the start; its check covers HOLD_TAIL at rest (the static torques of gravity)."""

    def __init__(self, q: Any) -> None:
        super().__init__(q, q, 0.0, np.iinfo(np.int32).max)

    def _evaluate(self, t: np.ndarray, order: int, side: str) -> np.ndarray:
        out = np.zeros((t.size, order + 1, self.num_joints))
        out[:, 0] = self.q_start  # only t = 0 from the left: the rest masks cover the others
        return out


def _grid_rate(span: float, rate: float, name: str) -> float:
    rate = _validate.positive_number(name, rate, "Hz")
    _validate.non_negative_number("duration", span, "s")
    return rate


def _budget(samples: float, span: float, rate: float, name: str) -> None:
    _validate.require_sample_budget(
        samples, f"{name}={rate:g} Hz over {span:g} s",
        f"use a lower {name} (at most {_validate.max_rate(span):.4g} Hz here) or a shorter trajectory")


def uniform_grid(span: float, rate: float, *, minimum: int = 2, name: str = "rate") -> np.ndarray:
    """``linspace(0, span, n)`` [s], n the fewest samples (at least ``minimum``) whose step is
    at most 1/``rate`` [Hz]; both ends included."""
    rate = _grid_rate(span, rate, name)
    _budget(span * rate + 1, span, rate, name)
    return np.linspace(0.0, span, max(int(np.ceil(span * rate - 1e-9)) + 1, minimum))


def rate_grid(span: float, rate: float, *, name: str = "rate") -> np.ndarray:
    """t_k = k / ``rate`` [s] for k = 0, 1, ... while t_k <= span (to 1e-9 of a step).

    The end of the span is a sample when it lies on this grid; otherwise the last sample is
    less than one step before it."""
    rate = _grid_rate(span, rate, name)
    count = int(np.floor(span * rate + 1e-9)) + 1
    _budget(count, span, rate, name)
    return np.arange(count) / rate


def link_velocity_limit(max_velocity: Any, robot: ElasticRobot | None) -> Any:
    """Link-side velocity limit [rad/s]: ``max_velocity`` if given, else the drivetrain's
    robot.max_motor_velocity / robot.reduction (None without a robot)."""
    if max_velocity is None and robot is not None:
        return np.asarray(robot.max_motor_velocity, float) / np.asarray(robot.reduction, float)
    return max_velocity
