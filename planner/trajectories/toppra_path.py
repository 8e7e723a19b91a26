"""Time-optimal motion along a waypoint path (TOPP-RA), smoothed exactly.

TOPP-RA returns squared path velocities x_i = sdot_i^2 on gridpoints s_i;
with constant sddot_i = (x_{i+1} - x_i) / (2 (s_{i+1} - s_i)) per interval
(dt_i = 2 (s_{i+1} - s_i) / (sdot_i + sdot_{i+1})) this is an exact piecewise
quadratic s(t): C1, smoothness 2. Smoothing sddot with r - 2 equal boxes
makes s(t) C^(r-1) with a bounded r-th derivative; sdot stays >= 0 (s is
monotone), the motion starts and ends at rest and q(t) = path(s(t)) stays
exactly on the geometric path. Derivatives of the composition come from
Taylor arithmetic (Faa di Bruno), vectorized over time.

Smoothing delays and averages sdot, so a limit that is active along a
varying path can be exceeded; the limits handed to TOPP-RA are then tightened
by the measured overshoot and the problem is solved again.
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING, Any

import numpy as np

from dynamics import taylor

from .. import _validate
from .._validate import InputError
from .base import Trajectory, link_velocity_limit
from .pieces import PolynomialPieces
from .smoothing import BoxSmoothed, require_smoothness, smooth_rest_to_rest
from .toppra_import import toppra
from .waypoint_path import WaypointPath

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

__all__ = ["PathMotion", "PathTrajectory", "path_parameter_profile", "toppra_trajectory"]

#: TOPP-RA's own smoothness (piecewise-constant sddot).
PROFILE_SMOOTHNESS = 2
#: Default width of one box as a fraction of the TOPP-RA duration (8 boxes, r = 10: 10 %).
DEFAULT_BOX_WIDTH = 0.0125
#: Samples of the smoothed motion on which its peak velocity/acceleration/torque are measured.
PEAK_SAMPLES = 4000


class PathMotion(Trajectory):
    """q(t) = path(s(t)): a geometric path and a piecewise-polynomial path parameter s(t).

    Attributes: ``path`` (:class:`WaypointPath`), ``path_parameter`` s(t)
    (:class:`PolynomialPieces`, one column, s from 0 to 1 over [0, duration] [s]).
    """

    path: WaypointPath
    path_parameter: PolynomialPieces

    def __init__(self, path: WaypointPath, path_parameter: PolynomialPieces,
                 smoothness: int) -> None:
        super().__init__(path.points[0], path.points[-1], path_parameter.breakpoints[-1],
                         smoothness)
        self.path = path
        self.path_parameter = path_parameter

    @property
    def breakpoints(self) -> np.ndarray:
        return self.path_parameter.breakpoints.copy()

    def _describe(self) -> list[str]:
        return [f"{len(self.path.points)} waypoints"]

    def _evaluate(self, t: np.ndarray, order: int, side: str) -> np.ndarray:
        inner = self.path_parameter.taylor(t, order, side)[:, :, 0]      # s^(k)/k!
        q = self.path.series(inner)                    # q(s(t)): Faa di Bruno, compiled
        q *= taylor.factorials(order + 1)[None, :, None]
        return q

    def derivatives_reference(self, t: Any, order: int) -> np.ndarray:
        """q^(k)(t), k = 0..order, in numpy (``dynamics.taylor.compose`` of the reference
        Taylor coefficients): the readable version of the compiled evaluation, for tests."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        inner = self.path_parameter.taylor_reference(t, order)[:, :, 0]
        outer = self.path.taylor_reference(inner[:, 0], order)
        q = taylor.compose(np.moveaxis(outer, 1, 0), inner.T)
        return taylor.to_derivatives(q)


class PathTrajectory(BoxSmoothed, PathMotion):
    """The smoothed TOPP-RA motion along a path, and the record of how it was made.

    Attributes (besides those of :class:`PathMotion`): ``toppra_duration`` [s] of the
    unsmoothed parametrization, ``smoothing_time`` [s] (the added duration) and
    ``box_widths`` [s], ``gridpoints`` (TOPP-RA's s grid) and ``path_velocity`` (sdot there
    [1/s]), ``limit_scale`` (the factors applied to the velocity / acceleration / torque
    limits handed to TOPP-RA), ``iterations``, ``peak_ratio`` (peak |value| / limit of this
    motion, per kind), and the limits ``max_velocity`` [rad/s], ``max_acceleration``
    [rad/s^2], ``max_joint_torque`` [Nm] (None: no torque limit).
    """

    toppra_duration: float
    smoothing_time: float
    box_widths: np.ndarray
    gridpoints: np.ndarray
    path_velocity: np.ndarray
    limit_scale: dict[str, float]
    iterations: int
    peak_ratio: dict[str, float]
    max_velocity: np.ndarray
    max_acceleration: np.ndarray
    max_joint_torque: np.ndarray | None

    def __init__(self, motion: PathMotion, *, toppra_duration: float, box_widths: np.ndarray,
                 gridpoints: np.ndarray, path_velocity: np.ndarray, limit_scale: dict[str, float],
                 iterations: int, peak_ratio: dict[str, float], max_velocity: np.ndarray,
                 max_acceleration: np.ndarray, max_joint_torque: np.ndarray | None) -> None:
        super().__init__(motion.path, motion.path_parameter, motion.smoothness)
        self.toppra_duration = float(toppra_duration)
        self.smoothing_time = float(np.sum(box_widths))
        self.box_widths = box_widths
        self.gridpoints, self.path_velocity = gridpoints, path_velocity
        self.limit_scale, self.iterations, self.peak_ratio = limit_scale, iterations, peak_ratio
        self.max_velocity, self.max_acceleration = max_velocity, max_acceleration
        self.max_joint_torque = max_joint_torque

    def _describe(self) -> list[str]:
        return [*super()._describe(), f"TOPP-RA {self.toppra_duration:.4g} s + {self.smoothing_time:.3g} s "
                f"smoothing"]


def path_parameter_profile(gridpoints: np.ndarray, path_velocity: np.ndarray) -> PolynomialPieces:
    """sddot(t) (piecewise constant) of the exact piecewise-quadratic s(t)."""
    sd = np.clip(np.asarray(path_velocity, dtype=float), 0.0, None)
    ds = np.diff(gridpoints)
    dt = 2.0 * ds / (sd[:-1] + sd[1:])
    sdd = (sd[1:] ** 2 - sd[:-1] ** 2) / (2.0 * ds)
    return PolynomialPieces.piecewise_constant(np.r_[0.0, np.cumsum(dt)], sdd[:, None])


def _parametrize(path: WaypointPath, v: np.ndarray, a: np.ndarray, torque: np.ndarray | None,
                 robot: ElasticRobot | None, gridpoints: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """TOPP-RA rest-to-rest: gridpoints and sdot there."""
    constraints = [toppra.constraint.JointVelocityConstraint(v),
                   toppra.constraint.JointAccelerationConstraint(a)]
    if torque is not None:
        def inverse_dynamics(q, qd, qdd):
            return robot.rigid_joint_torque(q, qd, qdd)
        constraints.append(toppra.constraint.JointTorqueConstraint(
            inverse_dynamics, np.c_[-torque, torque], np.zeros(path.dof)))
    instance = toppra.algorithm.TOPPRA(constraints, path, gridpoints=gridpoints,
                                       solver_wrapper="seidel")
    _, sd, _ = instance.compute_parameterization(0.0, 0.0)
    if sd is None or not np.all(np.isfinite(sd)):
        raise _failure(instance.problem_data.return_code, path, v, a, torque)
    return np.asarray(instance.problem_data.gridpoints, float), np.asarray(sd, float)


#: what TOPP-RA's return codes (toppra.algorithm.ParameterizationReturnCode) mean here
_CAUSES = {
    "ErrShortPath": "the path is too short for it",
    "FailUncontrollable": "no admissible path acceleration keeps the motion going at some point "
                          "of the path (a torque limit below what gravity needs there, or limits "
                          "out of scale with the path)",
    "ErrForwardPassFail": "numerical errors in its forward pass (limits or waypoints of extreme "
                          "size)",
}


def _failure(code: Any, path: WaypointPath, v: np.ndarray, a: np.ndarray,
             torque: np.ndarray | None) -> InputError:
    """A TOPP-RA failure as a message that says what to change."""
    name = getattr(code, "name", str(code))
    span = float(np.max(np.ptp(path.points, axis=0)))
    limits = (f"max_velocity {np.min(v):.3g}..{np.max(v):.3g} rad/s, max_acceleration "
              f"{np.min(a):.3g}..{np.max(a):.3g} rad/s^2"
              + (f", max_joint_torque {np.min(torque):.3g}..{np.max(torque):.3g} Nm" if torque is not None else ""))
    return InputError(f"TOPP-RA found no time parametrization ({name}: "
                      f"{_CAUSES.get(name, 'an unknown failure')}); the waypoints span {span:.3g} rad, "
                      f"{limits}: check the waypoints (and their unit) and give limits that fit them")


def _require_duration(duration: float, v: np.ndarray, a: np.ndarray) -> None:
    """TOPP-RA's duration [s] must be finite and at most MAX_TIME (limits too small)."""
    if not (np.isfinite(duration) and duration <= _validate.MAX_TIME):
        raise InputError(f"the TOPP-RA motion would take {duration:.3g} s (more than "
                         f"{_validate.MAX_TIME:.0e} s) with max_velocity {np.min(v):.3g} rad/s and "
                         f"max_acceleration {np.min(a):.3g} rad/s^2: give larger limits")


def _box_widths(duration: float, boxes: int, smoothing_time: float | None) -> np.ndarray:
    """Equal box widths [s]: the given total, or DEFAULT_BOX_WIDTH * duration each."""
    if smoothing_time is None:
        return np.full(boxes, DEFAULT_BOX_WIDTH * duration)
    return np.full(boxes, smoothing_time / max(boxes, 1))


def _peak_ratios(trajectory: PathMotion, v: np.ndarray, a: np.ndarray, torque: np.ndarray | None,
                 robot: ElasticRobot | None) -> dict[str, float]:
    """Peak |qdot|/v, |qddot|/a (and |tau|/torque) over a dense sample."""
    t = np.union1d(np.linspace(0.0, trajectory.duration, PEAK_SAMPLES), trajectory.breakpoints)
    d = trajectory.derivatives(t, 2)
    ratios = {"velocity": float(np.max(np.abs(d[:, 1]) / v)),
              "acceleration": float(np.max(np.abs(d[:, 2]) / a))}
    if torque is not None:
        tau = robot.rigid_joint_torque(d[:, 0], d[:, 1], d[:, 2])
        ratios["torque"] = float(np.max(np.abs(tau) / torque))
    return ratios


def toppra_trajectory(waypoints: Any, max_velocity: Any = None, max_acceleration: Any = None,
                      smoothness: int = 10, robot: ElasticRobot | None = None,
                      max_joint_torque: Any = None, smoothing_time: float | None = None,
                      num_gridpoints: int | None = None, max_iterations: int = 8,
                      limit_tolerance: float = 0.01) -> PathTrajectory:
    """Time-optimal rest-to-rest motion through ``waypoints`` (M, N) [rad], smoothed.

    Limits: scalar or (N,) [rad/s, rad/s^2]; if ``robot`` is given and
    ``max_velocity`` is None: robot.max_motor_velocity / robot.reduction.
    ``max_joint_torque`` (N,) [Nm] adds rigid-model torque limits
    (robot.rigid_joint_torque). ``smoothness`` r: C^(r-1), bounded r-th
    derivative, r at most ``MAX_SMOOTHNESS`` = 40 (path: C^r local blend of
    parabolas inside the waypoints' box, :mod:`planner.trajectories.waypoint_path`);
    a TOPP-RA failure raises an InputError saying what to change. ``smoothing_time`` [s]:
    total width of the r-2 equal boxes (the added duration); default: boxes
    of 1.25 % of the TOPP-RA duration each (10 % in all for r = 10). There is
    no phase structure to size them by; the width per box, not the total, is
    kept across orders because the r-th derivative grows like
    (1 / width)^(r-2). ``num_gridpoints``: TOPP-RA grid
    (default: toppra's proposal). If the smoothed motion exceeds a limit by
    more than ``limit_tolerance``, that limit is tightened by the overshoot
    and TOPP-RA rerun, at most ``max_iterations`` times (a warning reports
    failure to converge).
    """
    points = _validate.waypoints(waypoints)
    n = points.shape[1]
    v = _validate.positive_limit("max_velocity", link_velocity_limit(max_velocity, robot), n)
    a = _validate.positive_limit("max_acceleration", max_acceleration, n)
    torque = None
    if max_joint_torque is not None:
        if robot is None:
            raise InputError("max_joint_torque needs a robot (robot.rigid_joint_torque)")
        torque = _validate.positive_limit("max_joint_torque", max_joint_torque, n)
    smoothness = require_smoothness(smoothness)
    max_iterations = _validate.integer("max_iterations", max_iterations, 1)
    limit_tolerance = _validate.positive_number("limit_tolerance", limit_tolerance)
    if smoothing_time is not None and smoothing_time != 0:
        smoothing_time = _validate.positive_number("smoothing_time", smoothing_time)
    path = WaypointPath(points, max(smoothness, 2))        # C^r, local, no overshoot
    gridpoints = None
    if num_gridpoints is not None:
        gridpoints = np.linspace(0.0, 1.0, _validate.integer("num_gridpoints", num_gridpoints, 2))

    boxes = max(smoothness - PROFILE_SMOOTHNESS, 0) if smoothing_time != 0 else 0
    scale = {"velocity": 1.0, "acceleration": 1.0, "torque": 1.0}
    for iteration in range(1, max_iterations + 1):
        used = dict(scale)
        grid, sd = _parametrize(path, v * scale["velocity"], a * scale["acceleration"],
                                None if torque is None else torque * scale["torque"], robot,
                                gridpoints)
        sdd = path_parameter_profile(grid, sd)
        _require_duration(sdd.breakpoints[-1], v * scale["velocity"], a * scale["acceleration"])
        widths = _box_widths(sdd.breakpoints[-1], boxes, smoothing_time)
        s = smooth_rest_to_rest(sdd, widths, [np.zeros(1), np.zeros(1)])
        motion = PathMotion(path, s, PROFILE_SMOOTHNESS + boxes)
        ratios = _peak_ratios(motion, v, a, torque, robot)
        if max(ratios.values()) <= 1.0 + limit_tolerance:
            break
        for kind, ratio in ratios.items():      # tighten what the smoothing overshot
            if ratio > 1.0:
                scale[kind] /= ratio
    else:
        warnings.warn(f"smoothed TOPP-RA motion still exceeds its limits after {max_iterations} "
                      f"iterations: peak/limit = {ratios}", RuntimeWarning, stacklevel=2)

    return PathTrajectory(motion, toppra_duration=float(sdd.breakpoints[-1]), box_widths=widths,
                          gridpoints=grid, path_velocity=sd,
                          limit_scale={kind: used[kind] for kind in ratios}, iterations=iteration,
                          peak_ratio=ratios, max_velocity=v, max_acceleration=a,
                          max_joint_torque=torque)
