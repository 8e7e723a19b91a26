"""``plan``: a plan request -- validated once, its families built, held at rest, searched, the
shortest plan kept.

:class:`PlanRequest` is the request validated once (as Ruckig's ``InputParameter``): the path
start, waypoints, goal [rad] (pose goals solved by Drake's inverse kinematics,
:mod:`planner.planning.poses`), the families to search and the search options. Built by
:meth:`PlanRequest.create` (what ``planner.plan`` and ``limit-check plan`` both call), it raises
:class:`InputError` naming the argument.

:func:`solve` searches its families (``planner.planning.families``, ``search``) and returns the
shortest feasible plan. Without a method every family that applies is compared (filtered step,
Ruckig, TOPP-RA; TOPP-RA alone through waypoints): they share the path's link-side bounds, are
searched in the order of their first members' durations (the x0 members, e.g. TOPP-RA and Ruckig
at the drivetrain's bounds), and each later family starts at the shortest duration found so far
with that duration as its ``max_duration``: one evaluation shows that it cannot beat it, or its
search goes on below it. So ``plan.alternatives`` give the other families' shortest durations, or
the duration each of them cannot beat.

The module is not called ``plan``: that name is the function, ``planner.plan`` and
``planner.planning.plan``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from dynamics.errors import InfeasibleError, SearchError

from .. import _validate
from .._validate import InputError
from ..limits.check import MIN_RATE, add_rigid_model, check_at_rest, check_limits
from ..limits.ranges import QUANTITIES, range_violation
from ..trajectories.base import DEFAULT_TAIL, Hold
from .families import Family, filtered_step_family, link_side_limits, ruckig_family, toppra_family
from .search import Alternative, Member, Plan, explain, search, search_options

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

    from .poses import PoseSolution

__all__ = ["METHODS", "OutsideRangeError", "PlanRequest", "plan", "solve"]

METHODS = ("filtered_step", "ruckig", "toppra")


class OutsideRangeError(InfeasibleError, InputError):
    """A point of the request's path (start, waypoint, goal) lies outside a joint range: no
    duration helps (an :class:`InfeasibleError`), and the request has to change (an
    :class:`InputError`: ``limit-check`` exits 2)."""


@dataclass(frozen=True)
class PlanRequest:
    """A plan request, validated (:meth:`create`).

    ``robot``; ``path`` (M, N) [rad]: start, waypoints, goal, repeats removed (one row: the goal
    is the start); ``methods`` the families to search (the one asked for, or every one that
    applies); ``margin`` (fraction), ``rate`` [Hz], ``tolerance`` (relative duration),
    ``max_duration`` [s], ``order`` (of filtered steps), ``smoothing_time`` [s] (Ruckig; None:
    the default), ``progress``; ``poses`` the pose goals solved, in path order
    (:class:`~planner.planning.poses.PoseSolution`).
    """

    robot: ElasticRobot
    path: np.ndarray
    methods: tuple[str, ...]
    margin: float = 0.0
    rate: float = 1000.0
    tolerance: float = 0.01
    max_duration: float = 120.0
    order: int = 16
    smoothing_time: float | None = None
    progress: bool = False
    poses: tuple[PoseSolution, ...] = ()

    @property
    def start(self) -> np.ndarray:
        return self.path[0]

    @property
    def goal(self) -> np.ndarray:
        return self.path[-1]

    def __repr__(self) -> str:
        via = f" via {len(self.path) - 2} waypoints" if len(self.path) > 2 else ""
        return (f"PlanRequest({self.robot.name!r}, {' | '.join(self.methods)}, "
                f"[{', '.join(f'{x:.4g}' for x in self.start)}] -> "
                f"[{', '.join(f'{x:.4g}' for x in self.goal)}] rad{via}, margin {self.margin:g})")

    @classmethod
    def create(cls, robot: ElasticRobot, goal: Any = None, start: Any = None, method: str | None = None,
               waypoints: Any = None, margin: float = 0.0, *, order: int = 16, rate: float = 1000.0,
               tolerance: float = 0.01, max_duration: float = 120.0, smoothing_time: float | None = None,
               progress: bool = False, pose: Any = None, frame: str | None = None,
               waypoint_poses: Any = None) -> PlanRequest:
        """The validated request (arguments as :func:`plan`'s). Raises :class:`InputError`
        naming the argument, and :class:`OutsideRangeError` for a path point outside a joint
        range."""
        _validate.require_robot(robot)
        if method is not None and (not isinstance(method, str) or method not in METHODS):
            raise _validate.unknown_name("method", method, METHODS, "choose one of")
        margin, rate, tolerance, max_duration = search_options(margin, rate, tolerance, max_duration)
        _require_grid_budget(rate, max_duration)
        order = _filter_order(robot, order)
        smoothing_time = _smoothing_time(robot, method, smoothing_time)
        if (waypoints is not None or waypoint_poses is not None) and method not in (None, "toppra"):
            raise InputError(f"waypoints need method 'toppra', not {method!r}")
        path, poses = _path(robot, goal, start, waypoints, pose, frame, waypoint_poses)
        for m, q in enumerate(path[1:-1]):
            _require_in_range(robot, f"waypoint {m + 1}", q)
        through = waypoints is not None or waypoint_poses is not None
        methods = (method,) if method else ("toppra",) if through else METHODS
        return cls(robot, path, methods, margin, rate, tolerance, max_duration, order, smoothing_time,
                   bool(progress), poses)


def plan(robot: ElasticRobot, goal: Any = None, start: Any = None, method: str | None = None,
         waypoints: Any = None, margin: float = 0.0, *, order: int = 16, rate: float = 1000.0,
         tolerance: float = 0.01, max_duration: float = 120.0,
         smoothing_time: float | None = None, progress: bool = False, pose: Any = None,
         frame: str | None = None, waypoint_poses: Any = None) -> Plan:
    """Fastest motion from ``start`` (default zeros) to ``goal`` [rad] that keeps every limit
    with ``margin`` (fraction in [0, 1)), to within ``tolerance`` (relative duration in (0, 1)),
    at most ``max_duration`` [s]: of the ``method`` family ("filtered_step", "ruckig",
    "toppra"), or, with ``method`` None (the default), the shortest of every family that
    applies (module docstring; ``plan.alternatives`` the others).

    ``pose`` instead of ``goal``: the goal is where ``frame`` (default: the tip link) reaches
    the pose -- a pydrake ``RigidTransform``, or x, y, z [m] (any orientation) or x, y, z,
    roll, pitch, yaw [m, rad] in the world frame -- nearest the start within the joint limits
    (Drake's InverseKinematics, :mod:`planner.planning.poses`); an :class:`InputError` gives
    the residual [mm, deg] of a pose out of reach. ``waypoints`` (M, N) [rad] or
    ``waypoint_poses`` (M poses, solved in sequence from the start, each from the previous one)
    are passed through in between (TOPP-RA only); with waypoints the goal defaults to the last
    one. ``order`` is the filter order of filtered steps (an integer > robot.required_order).
    ``smoothing_time`` (Ruckig only, > 0 [s]) is the smoothing added to the unit-slowness member;
    None: ``PLAN_SMOOTHING`` (15 %) of its Ruckig profile's duration. Ruckig and TOPP-RA members
    are time stretches of that unit member (``planner.planning.families``). ``rate`` [Hz] is the
    check grid (never below 1 kHz, see ``check_limits``). Raises :class:`InfeasibleError` when no
    duration is feasible (:class:`OutsideRangeError`, also an InputError, for a path point
    outside a joint range), :class:`InputError` on bad input and :class:`SearchError` if the
    search cannot reach the tolerance.

    A goal equal to the start (within 1e-12 rad, no waypoint between) is the zero-length
    plan: ``plan.trajectory`` is a :class:`Hold` of duration 0 (``plan.method`` the method, or
    "hold"), its report the static torques at rest over HOLD_TAIL (0.1 s), ``plan.parameters``
    {"duration": 0.0}, one evaluation; InfeasibleError if holding the robot there exceeds a limit.
    """
    return solve(PlanRequest.create(
        robot, goal, start, method, waypoints, margin, order=order, rate=rate, tolerance=tolerance,
        max_duration=max_duration, smoothing_time=smoothing_time, progress=progress, pose=pose,
        frame=frame, waypoint_poses=waypoint_poses))


def solve(request: PlanRequest) -> Plan:
    """The shortest feasible plan of ``request``'s families (module docstring)."""
    robot, path = request.robot, request.path
    if len(path) == 1:  # the goal is the start
        return dataclasses.replace(_hold(request), request=request)
    base = link_side_limits(robot, path)  # shared by the families
    families = sorted((_family(request, method, base) for method in request.methods),
                      key=lambda f: float(f.build(f.x0)[0].duration))
    best, outcomes = None, []
    for family in families:
        history: list[Member] = []
        bound = best.duration if best is not None else None
        try:
            result = _search(request, family, bound, history)
        except (InfeasibleError, SearchError) as err:
            if len(request.methods) == 1:
                raise
            outcomes.append(_Outcome(family.method, None, bound, history, err))
            continue
        outcomes.append(_Outcome(family.method, result, bound, history, None))
        if best is None or result.duration < best.duration:
            best = result
    if best is None:
        raise _no_plan(outcomes)
    alternatives = tuple(_alternative(o) for o in outcomes if o.plan is not best)
    report = best.report if best.report.rigid is not None else add_rigid_model(robot, best.trajectory, best.report)
    return dataclasses.replace(best, report=report, alternatives=alternatives, request=request)


def _family(request: PlanRequest, method: str, base: dict[str, np.ndarray]) -> Family:
    path = request.path
    if method == "filtered_step":
        return filtered_step_family(path[0], path[-1], request.order, base)
    if method == "ruckig":
        return ruckig_family(request.robot, path[0], path[-1], base, request.smoothing_time)
    return toppra_family(request.robot, path, base)


def _search(request: PlanRequest, family: Family, bound: float | None,
            history: list[Member]) -> Plan:
    """The family's plan, held at rest first; below ``bound`` [s] only (module docstring)."""
    robot, first = request.robot, family.build(family.x0)[0]
    max_duration = request.max_duration
    if bound is not None and bound < max_duration:  # its member of the duration to beat first
        family = dataclasses.replace(family, x0=family.x0 * bound / float(first.duration))
        max_duration = bound
    else:  # (where it starts at a bound, holding still does not matter: it only speeds up)
        rest = check_at_rest(robot, first, margin=request.margin)
        if not rest.feasible:
            raise InfeasibleError(f"no duration is feasible: {explain(rest, rest.worst)}", rest)
    return search(robot, family, margin=request.margin, rate=request.rate, tolerance=request.tolerance,
                  max_duration=max_duration, progress=request.progress, history=history,
                  rigid=bound is None)  # below a bound: the rigid model only if it is kept


class _Outcome(NamedTuple):
    """One family's search in a comparison: its plan or its error, the bound it started at
    (None: the first), the candidates it checked."""

    method: str
    plan: Plan | None
    bound: float | None
    history: list[Member]
    error: Exception | None


def _alternative(outcome: _Outcome) -> Alternative:
    method, result, history, error = outcome.method, outcome.plan, outcome.history, outcome.error
    if result is not None:
        worst = result.report.worst
        return Alternative(method, result.duration, True, result.evaluations,
                           f"its shortest feasible duration, binding {worst.joint} "
                           f"{QUANTITIES[worst.quantity][1]} ({worst.margin_percent:.1f} % headroom)")
    if (outcome.bound is not None and isinstance(error, InfeasibleError) and history
            and not any(c.feasible for c in history)):  # its member at the bound exceeds a limit
        worst = history[-1]
        return Alternative(method, outcome.bound, False, len(history),
                           f"at {worst.duration:.4g} s its {worst.worst} reaches "
                           f"{100 * worst.utilization:.1f} % of the allowed value")
    return Alternative(method, None, False, len(history), str(error).splitlines()[0])


def _no_plan(outcomes: list[_Outcome]) -> Exception:
    """No family has a feasible plan: the error that says each one's reason (with the report of
    the first infeasible one)."""
    errors = [(o.method, o.error) for o in outcomes]
    message = "; ".join(f"{method}: {err}" for method, err in errors)
    first = next((err for _, err in errors if isinstance(err, InfeasibleError)), None)
    if first is None:
        return SearchError(f"no family reached a plan: {message}")
    return InfeasibleError(f"no family has a feasible plan: {message}", first.report)


def _require_grid_budget(rate: float, max_duration: float) -> None:
    """The search checks members up to ``max_duration`` [s] plus their tail on a grid of
    ``rate`` [Hz] (at least MIN_RATE): refused at once when the longest one would exceed the
    sample budget, not after the members before it."""
    span = (1.0 + DEFAULT_TAIL) * max_duration
    _validate.require_sample_budget(span * max(rate, MIN_RATE),
                                    f"rate={rate:g} Hz over {span:g} s (max_duration plus the "
                                    f"{100 * DEFAULT_TAIL:g} % tail)",
                                    f"use rate <= {_validate.max_rate(span):.4g} or a smaller max_duration")


def _filter_order(robot: ElasticRobot, order: Any) -> int:
    need = robot.required_order + 1
    try:
        return _validate.integer("order", order, need)
    except InputError:
        raise InputError(f"order must be an integer >= {need} (robot {robot.name} needs "
                         f"derivatives up to order {robot.required_order}, so the filter order "
                         f"must be at least {need} for continuous motor torques), got {order!r}") from None


def _smoothing_time(robot: ElasticRobot, method: str | None, smoothing_time: Any) -> float | None:
    if smoothing_time is None:
        return None
    if method not in (None, "ruckig"):
        raise InputError(f"smoothing_time applies to method 'ruckig' only, not {method!r}")
    if _validate.number("smoothing_time", smoothing_time) == 0:
        raise InputError(
            f"smoothing_time=0 leaves the Ruckig profile unsmoothed, only C2 (piecewise "
            f"constant jerk), but robot {robot.name} needs derivatives up to order "
            f"{robot.required_order} (C^{robot.required_order} for continuous motor torques): "
            f"give smoothing_time > 0 [s] or None (the default smoothing)")
    return _validate.positive_number("smoothing_time", smoothing_time, "s")


def _require_in_range(robot: ElasticRobot, label: str, q: np.ndarray) -> None:
    """A point of the path must lie in the joint ranges: else no duration helps."""
    message = range_violation(robot, label, q)
    if message:
        raise OutsideRangeError(message)


def _path(robot: ElasticRobot, goal: Any, start: Any, waypoints: Any, pose: Any, frame: Any,
          waypoint_poses: Any) -> tuple[np.ndarray, tuple[PoseSolution, ...]]:
    """Start, waypoints and goal as one (M, N) array [rad], validated, pose goals solved (from
    the start, in order), repeats removed; and the pose solutions."""
    n = robot.num_joints
    start = np.zeros(n) if start is None else _validate.joint_positions("start", start, n)
    _require_in_range(robot, "start", start)
    if goal is not None and pose is not None:
        raise InputError("give a goal or a pose, not both")
    if waypoints is not None and waypoint_poses is not None:
        raise InputError("give waypoints or waypoint_poses, not both")
    if frame is not None and pose is None and waypoint_poses is None:
        raise InputError("a frame applies to a pose or waypoint_poses only")
    rows = [start]
    if waypoints is not None:
        rows += list(_validate.waypoints(waypoints, n, minimum=1))
    posed = _pose_list(waypoint_poses) + ([pose] if pose is not None else [])
    if goal is not None:
        rows.append(_validate.joint_positions("goal", goal, n))
    elif not posed and waypoints is None:
        raise InputError("a goal is required (or a pose, or waypoints whose last row is the goal)")
    solved: tuple[PoseSolution, ...] = ()
    if posed:
        from .poses import solve_poses  # Drake's inverse kinematics, only for pose goals

        names = [f"waypoint pose {m + 1}" for m in range(len(posed) - (pose is not None))]
        solved = tuple(solve_poses(robot, posed, frame, rows[-1],
                                   names=names + (["goal pose"] if pose is not None else [])))
        rows += [s.q for s in solved]
    _require_in_range(robot, "goal", rows[-1])
    path = [rows[0]] + [r for prev, r in zip(rows, rows[1:]) if not np.allclose(r, prev, atol=1e-12)]
    return np.array(path), solved  # one row: the goal is the start (within 1e-12 rad)


def _pose_list(waypoint_poses: Any) -> list[Any]:
    """The waypoint poses as a list: RigidTransforms, or rows of 3 or 6 numbers."""
    if waypoint_poses is None:
        return []
    if isinstance(waypoint_poses, np.ndarray) and waypoint_poses.ndim == 2:
        items = list(waypoint_poses)
    else:
        try:
            items = list(waypoint_poses)
        except TypeError:
            raise InputError(f"waypoint_poses must be a list of poses, got {waypoint_poses!r}") from None
    if not items:
        raise InputError("waypoint_poses is empty: give at least one pose")
    return items


def _hold(request: PlanRequest) -> Plan:
    """The zero-length plan: hold q (duration 0), checked at rest over HOLD_TAIL (gravity);
    InfeasibleError if holding it exceeds a limit."""
    robot, hold = request.robot, Hold(request.start)
    report = check_limits(robot, hold, margin=request.margin, rate=request.rate)
    if not report.feasible:
        check = report.worst
        raise InfeasibleError(
            f"no motion is feasible: the goal is the start, and holding the robot there needs "
            f"{QUANTITIES[check.quantity][1]} {abs(check.peak):.6g} {check.unit} at joint "
            f"{check.joint} (gravity), limit {check.limit:.6g} {check.unit}"
            + (f", {check.allowed_percent:.3g} % of it allowed" if report.margin else ""), report)
    worst = max((c for c in report.checks if c.quantity != "position"), key=lambda c: c.utilization)
    cand = Member(0.0, 0.0, worst.utilization, f"{worst.joint} {QUANTITIES[worst.quantity][1]}")
    method = request.methods[0] if len(request.methods) == 1 else "hold"
    return Plan(method, hold, report, {"duration": 0.0}, 1, report.samples, [cand])
