"""``plan``: a plan request -- validated, its family built, held at rest, then searched.

The fastest motion of a family that keeps every limit (the module is not called ``plan``: that
name is the function, ``planner.plan`` and ``planner.planning.plan``)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from dynamics.errors import InfeasibleError

from .. import _validate
from .._validate import InputError
from ..limits.check import check_at_rest, check_limits
from ..limits.ranges import QUANTITIES
from ..trajectories.base import Hold
from .families import (filtered_step_family, link_side_limits, ruckig_family, toppra_family)
from .search import Candidate, Plan, explain, search, search_options

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

__all__ = ["METHODS", "plan"]

METHODS = ("filtered_step", "ruckig", "toppra")


def plan(robot: ElasticRobot, goal: Any = None, start: Any = None, method: str = "filtered_step",
         waypoints: Any = None, margin: float = 0.0, *, order: int = 16, rate: float = 1000.0,
         tolerance: float = 0.01, max_duration: float = 120.0,
         smoothing_time: float | None = None, progress: bool = False) -> Plan:
    """Fastest motion of the ``method`` family from ``start`` (default zeros) to ``goal``
    [rad] that keeps every limit with ``margin`` (fraction in [0, 1)), to within
    ``tolerance`` (relative duration in (0, 1)), at most ``max_duration`` [s].

    ``waypoints`` (M, N) [rad] are passed through in between (TOPP-RA only); with
    waypoints the goal defaults to the last one. ``order`` is the filter order of
    filtered steps (an integer > robot.required_order). ``smoothing_time`` (Ruckig only,
    > 0 [s]) is the smoothing added to the unit-slowness member; None: ``PLAN_SMOOTHING`` (15 %)
    of its Ruckig profile's duration. Ruckig and TOPP-RA members are time stretches of that
    unit member (``planner.planning.families``).
    ``rate`` [Hz] is the check grid (never below 1 kHz, see ``check_limits``).
    Raises :class:`InfeasibleError` when no duration is feasible, :class:`InputError` on bad
    input and :class:`SearchError` if the search cannot reach the tolerance.

    A goal equal to the start (within 1e-12 rad, no waypoint between) is the zero-length
    plan, for every method: ``plan.trajectory`` is a :class:`Hold` of duration 0, its report
    the static torques at rest over HOLD_TAIL (0.1 s), ``plan.parameters`` {"duration": 0.0},
    one evaluation; InfeasibleError if holding the robot there exceeds a limit.
    """
    _validate.require_robot(robot)
    if not isinstance(method, str) or method not in METHODS:
        raise _validate.unknown_name("method", method, METHODS, "choose one of")
    margin, rate, tolerance, max_duration = search_options(margin, rate, tolerance, max_duration)
    need = robot.required_order + 1
    try:
        order = _validate.integer("order", order, need)
    except InputError:
        raise InputError(f"order must be an integer >= {need} (robot {robot.name} needs "
                         f"derivatives up to order {robot.required_order}, so the filter order "
                         f"must be at least {need} for continuous motor torques), got {order!r}") from None
    if smoothing_time is not None:
        if method != "ruckig":
            raise InputError(f"smoothing_time applies to method 'ruckig' only, not {method!r}")
        if _validate.number("smoothing_time", smoothing_time) == 0:
            raise InputError(
                f"smoothing_time=0 leaves the Ruckig profile unsmoothed, only C2 (piecewise "
                f"constant jerk), but robot {robot.name} needs derivatives up to order "
                f"{robot.required_order} (C^{robot.required_order} for continuous motor torques): "
                f"give smoothing_time > 0 [s] or None (the default smoothing)")
        smoothing_time = _validate.positive_number("smoothing_time", smoothing_time, "s")
    path = _path(robot.num_joints, goal, start, waypoints, method)
    for label, q in (("start", path[0]), ("goal", path[-1])):
        _require_in_range(robot, label, q)
    if len(path) == 1:  # the goal is the start
        return _hold(robot, method, path[0], margin, rate)
    for m, q in enumerate(path[1:-1]):
        _require_in_range(robot, f"waypoint {m + 1}", q)
    base = link_side_limits(robot, path)
    if method == "filtered_step":
        family = filtered_step_family(path[0], path[-1], order, base)
    elif method == "ruckig":
        family = ruckig_family(robot, path[0], path[-1], base, smoothing_time)
    else:
        family = toppra_family(robot, path, base)
    rest = check_at_rest(robot, family.build(family.x0)[0], margin=margin)
    if not rest.feasible:
        raise InfeasibleError(f"no duration is feasible: {explain(rest, rest.worst)}", rest)
    return search(robot, family, margin=margin, rate=rate, tolerance=tolerance,
                  max_duration=max_duration, progress=progress)


def _require_in_range(robot: ElasticRobot, label: str, q: np.ndarray) -> None:
    """A point of the path must lie in the joint ranges: else no duration helps."""
    message = _validate.range_violation(robot, label, q)
    if message:
        raise InfeasibleError(message)


def _path(n: int, goal: Any, start: Any, waypoints: Any, method: str) -> np.ndarray:
    """Start, waypoints and goal as one (M, N) array [rad], validated, repeats removed."""
    start = np.zeros(n) if start is None else _validate.joint_positions("start", start, n)
    rows = [start]
    if waypoints is not None:
        if method != "toppra":
            raise InputError(f"waypoints need method 'toppra', not {method!r}")
        rows += list(_validate.waypoints(waypoints, n, minimum=1))
    if goal is not None:
        rows.append(_validate.joint_positions("goal", goal, n))
    elif waypoints is None:
        raise InputError("a goal is required (or waypoints, whose last row is the goal)")
    path = [rows[0]] + [r for prev, r in zip(rows, rows[1:]) if not np.allclose(r, prev, atol=1e-12)]
    return np.array(path)  # one row: the goal is the start (within 1e-12 rad)


def _hold(robot: ElasticRobot, method: str, q: np.ndarray, margin: float, rate: float) -> Plan:
    """The zero-length plan: hold q (duration 0), checked at rest over HOLD_TAIL (gravity);
    InfeasibleError if holding it exceeds a limit."""
    hold = Hold(q)
    report = check_limits(robot, hold, margin=margin, rate=rate)
    if not report.feasible:
        check = report.worst
        raise InfeasibleError(
            f"no motion is feasible: the goal is the start, and holding the robot there needs "
            f"{QUANTITIES[check.quantity][1]} {abs(check.peak):.6g} {check.unit} at joint "
            f"{check.joint} (gravity), limit {check.limit:.6g} {check.unit}"
            + (f", {check.allowed_percent:.3g} % of it allowed" if report.margin else ""), report)
    worst = max((c for c in report.checks if c.quantity != "position"), key=lambda c: c.utilization)
    cand = Candidate(0.0, 0.0, worst.utilization, f"{worst.joint} {QUANTITIES[worst.quantity][1]}")
    return Plan(method, hold, report, {"duration": 0.0}, 1, report.samples, [cand])
