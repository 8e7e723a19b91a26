"""Time-optimal jerk-limited point-to-point motion (Ruckig), smoothed exactly.

Ruckig's profile is, per joint, a sequence of phases with constant jerk:
position is piecewise cubic and C2, so its smoothness is 3. A cascade of
r - 3 equal boxes applied to the jerk (hence to every derivative) makes it
C^(r-1) with a bounded r-th derivative, without raising the peak velocity,
acceleration or jerk, and keeps the exact start and goal at rest.
"""

from __future__ import annotations

import re
from typing import TYPE_CHECKING, Any

import numpy as np
import ruckig

from .. import _validate
from .._validate import InputError
from .base import link_velocity_limit
from .pieces import PiecewiseTrajectory, PolynomialPieces, merge_breakpoints
from .smoothing import BoxSmoothed, require_smoothness, smooth_rest_to_rest

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

__all__ = ["RuckigTrajectory", "default_box_width", "jerk_profile", "ruckig_trajectory"]

#: Ruckig's own smoothness: piecewise-constant jerk.
PROFILE_SMOOTHNESS = 3
#: Jerk phases shorter than this fraction of the duration are not "significant".
SIGNIFICANT_PHASE = 0.02
#: Cap of that phase, as a fraction of the duration.
MAX_PHASE = 0.1
#: Default boxes per shortest significant jerk phase (lbr2's r - 3).
BOXES_PER_PHASE = 7


class RuckigTrajectory(BoxSmoothed, PiecewiseTrajectory):
    """Smoothed Ruckig motion.

    Attributes (besides those of :class:`Trajectory`):
    ``profile`` the unsmoothed Ruckig profile (a :class:`PiecewiseTrajectory`
    with smoothness 3), ``profile_duration`` its duration [s],
    ``smoothing_time`` the added duration = sum of the box widths [s],
    ``box_widths`` [s], ``ruckig`` the ``ruckig.Trajectory``, and the
    limits ``max_velocity`` [rad/s], ``max_acceleration`` [rad/s^2], ``max_jerk``
    [rad/s^3] (N,).
    """

    profile: PiecewiseTrajectory
    profile_duration: float
    smoothing_time: float
    box_widths: np.ndarray
    ruckig: ruckig.Trajectory
    max_velocity: np.ndarray
    max_acceleration: np.ndarray
    max_jerk: np.ndarray

    def __init__(self, position: PolynomialPieces, smoothness: int, *, profile: PiecewiseTrajectory,
                 solution: ruckig.Trajectory, box_widths: np.ndarray, max_velocity: np.ndarray,
                 max_acceleration: np.ndarray, max_jerk: np.ndarray) -> None:
        super().__init__(profile.q_start, profile.q_goal, position, smoothness)
        self.profile = profile
        self.profile_duration = float(solution.duration)
        self.smoothing_time = float(np.sum(box_widths))
        self.box_widths = box_widths
        self.ruckig = solution
        self.max_velocity, self.max_acceleration, self.max_jerk = max_velocity, max_acceleration, max_jerk

    def _describe(self) -> list[str]:
        return [f"Ruckig {self.profile_duration:.4g} s + {self.smoothing_time:.3g} s smoothing "
                f"({len(self.box_widths)} boxes)"]


def _phase_table(profile) -> tuple[np.ndarray, np.ndarray]:
    """Phase start times (7+3,) and jerks (7+2,) of one joint (brake phases first)."""
    durations = np.r_[np.asarray(profile.brake.t, float), np.asarray(profile.t, float)]
    jerks = np.r_[np.asarray(profile.brake.j, float), np.asarray(profile.j, float)]
    return np.r_[0.0, np.cumsum(durations)], jerks


def jerk_profile(trajectory: ruckig.Trajectory) -> PolynomialPieces:
    """The jerk of a one-section Ruckig trajectory as piecewise constants [rad/s^3]."""
    tables = [_phase_table(p) for p in trajectory.profiles[0]]
    duration = trajectory.duration
    tolerance = 1e-12 * duration
    edges = merge_breakpoints(np.concatenate([e for e, _ in tables] + [[0.0]]), tolerance)
    edges = np.r_[edges[edges < duration - tolerance], duration]   # phases may end 1 ulp late
    middles = 0.5 * (edges[:-1] + edges[1:])
    values = np.zeros((middles.size, len(tables)))
    for joint, (starts, jerks) in enumerate(tables):
        phase = np.searchsorted(starts, middles, side="right") - 1
        valid = (phase >= 0) & (phase < jerks.size)
        values[valid, joint] = jerks[phase[valid]]
    return PolynomialPieces.piecewise_constant(edges, values)


def default_box_width(trajectory: ruckig.Trajectory) -> float:
    """Default width of one box [s]: 1/7 of the shortest significant jerk phase.

    The phase is the shortest constant-jerk (j != 0) phase of any joint that
    lasts at least 2 % of the duration (shorter ones are Ruckig slivers),
    capped at 10 % of the duration. For lbr2 (r = 10, 7 boxes) the kernel
    then just spans that phase: every smoothed jerk pulse still reaches its
    Ruckig value, so the profile keeps its shape and peaks, at a cost of at
    most one such phase. The width per box is kept for other orders rather
    than the total: the r-th derivative grows like (1 / width)^(r-3), and
    with it the elastic motor torques, so the boxes must not get tiny when
    r is large; the added time grows with the number of boxes instead.
    """
    duration = trajectory.duration
    candidates = [MAX_PHASE * duration]
    for profile in trajectory.profiles[0]:
        starts, jerks = _phase_table(profile)
        lengths = np.diff(starts)
        significant = (jerks != 0) & (lengths >= SIGNIFICANT_PHASE * duration)
        candidates.extend(lengths[significant])
    return float(min(candidates)) / BOXES_PER_PHASE


#: Ruckig's numerical limit on a profile's duration [s] (its ErrorTrajectoryDuration, -101; not
#: checked by Ruckig for a single joint, so checked here for every profile)
MAX_PROFILE_DURATION = 7.6e3
#: what each ruckig.Result error code means (ruckig/result.hpp); the Python binding cannot name
#: -101 and -104 and raises ValueError "... is not a valid Result" for them
RESULT_ERRORS = {
    -1: ("Error", "an unclassified error"),
    -100: ("ErrorInvalidInput", "the input is invalid"),
    -101: ("ErrorTrajectoryDuration", "the profile would exceed its numerical duration limit"),
    -102: ("ErrorPositionalLimits", "the positional limits are exceeded"),
    -104: ("ErrorZeroLimits", "a zero limit conflicts with the motion"),
    -110: ("ErrorExecutionTimeCalculation", "the time-optimal profile of a joint cannot be computed"),
    -111: ("ErrorSynchronizationCalculation", "the joints cannot be synchronized"),
}


def _failure(code: int, q_start: np.ndarray, q_goal: np.ndarray, v: np.ndarray, a: np.ndarray,
             j: np.ndarray) -> InputError:
    """What a Ruckig error code means for this request, and what to change."""
    move = np.abs(q_goal - q_start)
    k = int(np.argmax(move / v))
    joint = f"joint {k} moves by {move[k]:.3g} rad"
    name, meaning = RESULT_ERRORS.get(code, ("an unknown code", "an unknown failure"))
    what = f"Ruckig cannot plan this motion: {meaning} ({name}, code {code})"
    if code == -101:
        return InputError(
            f"{what}: {joint} at max_velocity {v[k]:.3g} rad/s, which takes at least "
            f"{move[k] / v[k]:.3g} s, beyond Ruckig's {MAX_PROFILE_DURATION:g} s; is the goal in "
            f"degrees or encoder counts, or is a limit too small?")
    limits = (f"max_velocity {np.min(v):.3g}..{np.max(v):.3g} rad/s, max_acceleration "
              f"{np.min(a):.3g}..{np.max(a):.3g} rad/s^2, max_jerk {np.min(j):.3g}..{np.max(j):.3g} rad/s^3")
    return InputError(f"{what}: {joint}; {limits}. The limits must fit the size of the move in "
                      f"double precision: give limits of a sensible size (in rad/s, rad/s^2, rad/s^3)")


def _solve(q_start: np.ndarray, q_goal: np.ndarray, v: np.ndarray, a: np.ndarray,
           j: np.ndarray) -> ruckig.Trajectory:
    dofs = q_start.size
    request = ruckig.InputParameter(dofs)
    request.current_position = q_start.tolist()
    request.current_velocity = [0.0] * dofs
    request.current_acceleration = [0.0] * dofs
    request.target_position = q_goal.tolist()
    request.target_velocity = [0.0] * dofs
    request.target_acceleration = [0.0] * dofs
    request.max_velocity = v.tolist()
    request.max_acceleration = a.tolist()
    request.max_jerk = j.tolist()
    trajectory = ruckig.Trajectory(dofs)
    try:
        code = int(ruckig.Ruckig(dofs).calculate(request, trajectory))
    except ValueError as err:  # a code the binding's enum lacks
        match = re.search(r"(-?[0-9]+) is not a valid Result", str(err))
        if match is None:
            raise
        code = int(match.group(1))
    except ruckig.RuckigError as err:  # thrown with the input for the codes -110 and -111
        code = -111 if "step 2" in str(err) else -110
    if code not in (int(ruckig.Result.Working), int(ruckig.Result.Finished)):
        raise _failure(code, q_start, q_goal, v, a, j)
    if trajectory.duration > MAX_PROFILE_DURATION:
        raise _failure(-101, q_start, q_goal, v, a, j)
    return trajectory


def ruckig_trajectory(q_start: Any, q_goal: Any, max_velocity: Any = None,
                      max_acceleration: Any = None, max_jerk: Any = None, smoothness: int = 10,
                      smoothing_time: float | None = None,
                      robot: ElasticRobot | None = None) -> RuckigTrajectory:
    """Time-optimal synchronized rest-to-rest motion, smoothed to ``smoothness``.

    q_start, q_goal: (N,) [rad]. Limits: scalar or (N,) [rad/s, rad/s^2,
    rad/s^3]; if ``robot`` is given and ``max_velocity`` is None the velocity
    limit is robot.max_motor_velocity / robot.reduction. ``smoothness`` r
    (at most ``MAX_SMOOTHNESS``, 40): the result is C^(r-1) with bounded r-th
    derivative (r <= 3 returns the Ruckig profile itself, smoothness 3). A
    Ruckig error becomes an InputError that says what its code means and what
    to change (``RESULT_ERRORS``). ``smoothing_time`` [s]: total width
    of the r-3 equal boxes (the added duration); None -> r-3 boxes of
    default_box_width each, 0 -> no smoothing (smoothness 3).
    """
    q_start = _validate.joint_positions("q_start", q_start)
    q_goal = _validate.joint_positions("q_goal", q_goal, q_start.size)
    n = q_start.size
    v = _validate.positive_limit("max_velocity", link_velocity_limit(max_velocity, robot), n)
    a = _validate.positive_limit("max_acceleration", max_acceleration, n)
    j = _validate.positive_limit("max_jerk", max_jerk, n)
    smoothness = require_smoothness(smoothness)
    if smoothing_time is not None and smoothing_time != 0:
        smoothing_time = _validate.positive_number("smoothing_time", smoothing_time)

    if np.array_equal(q_start, q_goal):
        raise InputError("q_goal equals q_start: there is no motion to plan")
    solution = _solve(q_start, q_goal, v, a, j)
    jerk = jerk_profile(solution)
    zero = np.zeros(n)
    profile = smooth_rest_to_rest(jerk, [], [zero, zero, q_start])
    end = profile.taylor([profile.breakpoints[-1]], 0, side="left")[0, 0]
    if np.max(np.abs(end - q_goal)) > 1e-9 * (1.0 + np.max(np.abs(q_goal - q_start))):
        raise RuntimeError(f"Ruckig profile read back inconsistently: ends at {end}, goal {q_goal}")

    boxes = max(smoothness - PROFILE_SMOOTHNESS, 0)
    if smoothing_time is None:
        width = default_box_width(solution)
    elif smoothing_time == 0:
        boxes, width = 0, 0.0
    else:
        width = smoothing_time / max(boxes, 1)
    widths = np.full(boxes, width)
    position = smooth_rest_to_rest(jerk, widths, [zero, zero, q_start])

    return RuckigTrajectory(position, PROFILE_SMOOTHNESS + boxes,
                            profile=PiecewiseTrajectory(q_start, q_goal, profile, PROFILE_SMOOTHNESS),
                            solution=solution, box_widths=widths, max_velocity=v,
                            max_acceleration=a, max_jerk=j)
