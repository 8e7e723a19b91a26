"""One-parameter trajectory families for the fastest-feasible search.

Each family maps a slowness x > 0 to a trajectory that gets longer as x grows:

* filtered steps: x is the settling time [s] itself (a closed form, built per x);
* Ruckig and TOPP-RA: x stretches time. The member at x solves the problem with the link-side
  limits v0 / x, a0 / x^2, j0 / x^3 (and, for Ruckig, the smoothing time x T_s); both problems
  are time-stretch invariant, so that member is the unit member (x = 1) played x times slower.
  The family builds the unit member once (one Ruckig or TOPP-RA solution) and returns
  ``TimeScaled(unit, x)`` for every x (see :mod:`planner.trajectories.scaling` for how exactly
  this equals rebuilding).

Ruckig and TOPP-RA members are smoothed to robot.required_order + 1 (filtered steps need an
order above it): the motor torque depends on q^(K), K = required_order, so q^(K) must be
continuous for continuous motor torques.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

from ..trajectories.base import Trajectory
from ..trajectories.filtered_step import filtered_step
from ..trajectories.scaling import TimeScaled

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

__all__ = ["PLAN_SMOOTHING", "Family", "filtered_step_family", "link_side_limits", "ruckig_family",
           "scaled_limits", "toppra_family"]

# Default smoothing of planned Ruckig motions, as a fraction of the Ruckig profile's duration.
# Short boxes make the high derivatives, and with them the elastic motor torques, spiky: on lbr2,
# planar2 and arm3 the default per-phase smoothing of ruckig_trajectory gave elastic-minus-rigid
# torque swings of 0.9-1.1 x the motor torque limit; 15 % of the profile gives 0.3-0.5 x and
# plans 2-7 % shorter (the spikes were what bound the motor torque).
PLAN_SMOOTHING = 0.15


@dataclass
class Family:
    """``build``: x -> (trajectory, the parameters that define it); ``x0`` a first guess of the
    slowness; ``method`` names the family ("filtered_step", "ruckig", "toppra"). A member's
    duration is proportional to x (a settling time, or a time stretch of one unit member)."""

    method: str
    build: Callable[[float], tuple[Trajectory, dict[str, Any]]]
    x0: float


def link_side_limits(robot: ElasticRobot, configurations: np.ndarray) -> dict[str, np.ndarray]:
    """Link-side velocity [rad/s], acceleration [rad/s^2], jerk [rad/s^3] bounds (N,).

    v0 = omega_max / N; a0 = (N tau_max - |g|) / (N^2 I + M_ii), the acceleration the
    motor torque left after gravity g gives the reflected inertia; j0 = a0 omega_0 with
    omega_0 = sqrt(K / (N^2 I + M_ii)) the joint's locked-base natural frequency.
    Worst case (smallest) over the given configurations (M, N) [rad].
    """
    q = np.atleast_2d(np.asarray(configurations, dtype=float))
    n = robot.num_joints
    ratio = np.abs(np.asarray(robot.reduction, dtype=float))
    gravity = robot.rigid_joint_torque(q, np.zeros_like(q), np.zeros_like(q))  # (M, N)
    # M_ii(q): rigid torque of a unit acceleration of joint i at rest, minus gravity
    q_rep = np.repeat(q, n, axis=0)
    unit = np.tile(np.eye(n), (len(q), 1))
    torque = robot.rigid_joint_torque(q_rep, np.zeros_like(q_rep), unit).reshape(len(q), n, n)
    inertia = np.diagonal(torque - gravity[:, None, :], axis1=1, axis2=2)  # (M, N)
    reflected = ratio**2 * np.asarray(robot.rotor_inertia, dtype=float) + inertia.max(axis=0)
    drive = ratio * np.asarray(robot.max_motor_torque, dtype=float)
    available = np.maximum(drive - np.abs(gravity).max(axis=0), 0.1 * drive)
    a0 = available / reflected
    omega0 = np.sqrt(np.asarray(robot.stiffness, dtype=float) / reflected)
    v0 = np.asarray(robot.max_motor_velocity, dtype=float) / ratio
    return {"max_velocity": v0, "max_acceleration": a0, "max_jerk": a0 * omega0}


def scaled_limits(base: dict[str, np.ndarray], x: float, keys: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Limits for slowness x: velocity / x, acceleration / x^2, jerk / x^3."""
    power = {"max_velocity": 1, "max_acceleration": 2, "max_jerk": 3}
    return {k: base[k] / x ** power[k] for k in keys}


def filtered_step_family(start: np.ndarray, goal: np.ndarray, order: int,
                         base: dict[str, np.ndarray]) -> Family:
    """Filtered steps of ``order`` from ``start`` to ``goal`` [rad]; x = settling time [s]."""
    def build(duration: float) -> tuple[Trajectory, dict[str, Any]]:
        return (filtered_step(start, goal, order=order, duration=duration),
                {"order": order, "duration": duration})

    # a first guess: the step at the link-side velocity bound, stretched for the filter
    x0 = max(3.0 * float(np.max(np.abs(goal - start) / base["max_velocity"])), 0.2)
    return Family("filtered_step", build, x0)


_RUCKIG_LIMITS = ("max_velocity", "max_acceleration", "max_jerk")


def ruckig_family(robot: ElasticRobot, start: np.ndarray, goal: np.ndarray,
                  base: dict[str, np.ndarray], smoothing_time: float | None) -> Family:
    """Ruckig motions under the stretched ``base`` limits, smoothed to required_order + 1 over
    ``smoothing_time`` x [s] (None: PLAN_SMOOTHING of the unit profile's duration)."""
    from ..trajectories.ruckig_profile import ruckig_trajectory  # Ruckig loads with its family

    limits = scaled_limits(base, 1.0, _RUCKIG_LIMITS)
    if smoothing_time is None:  # a fixed fraction of the unit profile: the family is a time stretch
        profile = ruckig_trajectory(start, goal, smoothing_time=0, **limits)
        smoothing_time = PLAN_SMOOTHING * profile.profile_duration
    unit = ruckig_trajectory(start, goal, smoothness=robot.required_order + 1,
                             smoothing_time=smoothing_time, **limits)

    def build(x: float) -> tuple[Trajectory, dict[str, Any]]:
        parameters = {"time_stretch": x, **scaled_limits(base, x, _RUCKIG_LIMITS),
                      "smoothing_time": smoothing_time * x}
        return TimeScaled(unit, x), parameters

    return Family("ruckig", build, 1.0)


def toppra_family(robot: ElasticRobot, path: np.ndarray, base: dict[str, np.ndarray]) -> Family:
    """TOPP-RA motions along ``path`` (M, N) [rad] under the stretched velocity and
    acceleration bounds, smoothed to required_order + 1."""
    from ..trajectories.toppra_path import toppra_trajectory  # toppra loads with its family

    keys = ("max_velocity", "max_acceleration")
    unit = toppra_trajectory(path, smoothness=robot.required_order + 1, **scaled_limits(base, 1.0, keys))

    def build(x: float) -> tuple[Trajectory, dict[str, Any]]:
        return TimeScaled(unit, x), {"time_stretch": x, **scaled_limits(base, x, keys)}

    return Family("toppra", build, 1.0)
