"""``retime``: the fastest feasible uniform time scaling of a motion the user already has.

The motion (a log, a toolkit trajectory, a pydrake / Ruckig / TOPP-RA object) is first made
smooth to robot.required_order + 1 where it is less smooth (``smooth=True``:
:func:`planner.trajectories.smoothed.smooth`; a log through its samples), then the family
member at slowness x is that motion played x times slower, ``TimeScaled(smoothed, x)``.

Smoothing once and stretching is the same as stretching and smoothing with boxes x times
wider: a box of width w maps q(t / x) to (1/w) int_{t-w}^t q(s / x) ds = (x/w) int q(u) du
over [(t - w)/x, t/x], the box of width w / x applied to q, evaluated at t / x. So the family
is an exact time stretch of one smoothed motion, and the smoothing time scales with x
(``plan.parameters["smoothing_time"]``). The search (:func:`planner.planning.search.search`)
starts at the motion as given (x = 1): its own utilization sets the first step.

``smooth=False`` retimes the motion as it is: a log is then its reconstruction
(:mod:`planner.limits.logs`; refused if its samples show a jump), any other motion must be smooth
enough already (else the smoothness error).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from dynamics.errors import InfeasibleError

from .. import _validate
from .._validate import InputError
from ..limits.check import check_at_rest, require_trajectory
from ..limits.logs import Reconstruction, jump_message
from ..trajectories.adapters import as_trajectory
from ..samples.sampled import SampledTrajectory
from ..trajectories.scaling import TimeScaled
from ..trajectories.smoothed import Smoothed, smooth as smooth_motion
from .families import Family
from .search import Plan, explain, search, search_options

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

__all__ = ["MIN_MAX_DURATION", "RetimeRequest", "retime", "retime_family"]

MIN_MAX_DURATION = 120.0  # [s] the default max_duration is at least this (else 10 x the motion)


@dataclass(frozen=True)
class RetimeRequest:
    """A retime request, validated (``Plan.request`` of a retime): ``source`` the file the
    motion was read from (None for an object), ``margin`` (fraction), ``rate`` [Hz],
    ``tolerance`` (relative duration), ``max_duration`` [s], ``smooth`` and ``width`` [s]
    (None: the default smoothing)."""

    source: str | None
    margin: float
    rate: float
    tolerance: float
    max_duration: float
    smooth: bool
    width: float | None

    def __repr__(self) -> str:
        return f"RetimeRequest({self.source or 'a motion'}, up to {self.max_duration:g} s)"


def _prepared(robot: ElasticRobot, motion: Any, smooth: bool, width: float | None) -> Any:
    """The motion the family stretches: smoothed to K + 1 where needed (module docstring)."""
    K = robot.required_order
    if isinstance(motion, SampledTrajectory) and motion.given_order < K:  # a log
        if smooth:
            return smooth_motion(motion, K + 1, width=width)
        recon = Reconstruction(robot, motion)
        if recon.jumps:
            raise InputError(jump_message(robot, recon.jumps[0]).replace(
                "use --smooth, or planner.smooth, to check it smoothed",
                "retime it with smooth=True (limit-check plan --from FILE --smooth)"))
        return recon.trajectory
    trajectory = as_trajectory(motion, robot.num_joints, robot_name=f"robot {robot.name}")
    if smooth and getattr(trajectory, "smoothness", K + 1) < K + 1:
        return smooth_motion(trajectory, K + 1, width=width)
    require_trajectory(robot, trajectory)
    return trajectory


def retime_family(smoothed: Any) -> Family:
    """x -> TimeScaled(smoothed, x) (module docstring); x0 = 1 (the motion as given)."""
    boxes = getattr(smoothed, "box_widths", ())

    def build(x: float) -> tuple[Any, dict[str, Any]]:
        parameters = {"time_stretch": x, "duration": x * float(smoothed.duration)}
        if isinstance(smoothed, Smoothed):
            parameters.update(smoothing_time=x * smoothed.smoothing_time, boxes=len(boxes),
                              box_width=x * float(boxes[0]) if len(boxes) else 0.0)
        return TimeScaled(smoothed, x), parameters

    return Family("retime", build, 1.0)


def retime(robot: ElasticRobot, motion: Any, *, margin: float = 0.0, rate: float = 1000.0,
           tolerance: float = 0.01, max_duration: float | None = None, smooth: bool = True,
           width: float | None = None, progress: bool = False) -> Plan:
    """The fastest feasible uniform time scaling of ``motion`` for ``robot`` (module
    docstring): a :class:`Plan` with method "retime" whose ``trajectory`` is
    ``TimeScaled(smoothed, x)`` (``.unit`` the smoothed motion, ``parameters["time_stretch"]``
    x; x < 1 speeds the motion up). ``margin``, ``rate``, ``tolerance``, ``progress`` as for
    ``plan``; ``max_duration`` [s] default 10 x the motion's duration, at least 120 s;
    ``smooth``/``width``: smoothing to robot.required_order + 1 where the motion is less smooth,
    boxes of ``width`` [s] at x = 1 (default: ``smooth``'s). Raises :class:`InfeasibleError` when
    no scaling is feasible (a joint range left by the path, or holding still on it exceeds a
    limit), :class:`InputError` on bad input."""
    _validate.require_robot(robot)
    margin, rate, tolerance, _ = search_options(margin, rate, tolerance,
                                                MIN_MAX_DURATION if max_duration is None else max_duration)
    smoothed = _prepared(robot, motion, bool(smooth), width)
    if not float(smoothed.duration) > 0:
        raise InputError("the motion has duration 0: there is nothing to retime")
    if max_duration is None:
        max_duration = max(MIN_MAX_DURATION, 10.0 * float(smoothed.duration))
    rest = check_at_rest(robot, smoothed, margin=margin)
    if not rest.feasible:
        raise InfeasibleError(f"no time scaling is feasible: {explain(rest, rest.worst)}", rest)
    plan = search(robot, retime_family(smoothed), margin=margin, rate=rate, tolerance=tolerance,
                  max_duration=max_duration, progress=progress)
    request = RetimeRequest(getattr(motion, "source", None), margin, rate, tolerance, max_duration, bool(smooth), width)
    return dataclasses.replace(plan, request=request)
