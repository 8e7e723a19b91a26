"""Fastest feasible motion of a one-parameter trajectory family.

Each family is parametrised by a slowness x > 0 whose trajectories get longer as x grows:
the duration itself for filtered steps, and for Ruckig / TOPP-RA a time stretch of the
link-side limits, v0 / x, a0 / x^2, j0 / x^3 (the same motion played x times slower).
With rho(x) the largest utilisation of any limit relative to its allowed value, the
search finds the smallest x with rho(x) <= 1: it brackets the boundary, then narrows
the bracket with safeguarded secant steps on log rho(log x) until the feasible end is
within ``tolerance`` (1 %) of the infeasible one, i.e. of the shortest feasible duration.
The search stops with :class:`SearchError` after MAX_EVALUATIONS members (or when the
bracket cannot be narrowed any more in floating point); it keeps only the fastest feasible
member built so far and a light history of (duration, utilisation) per member.
Ruckig and TOPP-RA members are smoothed to robot.required_order + 1 (filtered steps need
an order above it): the motor torque depends on q^(K), K = required_order, so q^(K) must
be continuous for continuous motor torques.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from . import _checks, limits
from ._checks import InputError
from .limits import LimitReport, check_limits

METHODS = ("filtered_step", "ruckig", "toppra")
MAX_EVALUATIONS = 60  # members of a family checked at most by one search


class InfeasibleError(ValueError):
    """No trajectory of the family satisfies the limits; ``report`` shows why (or None)."""

    def __init__(self, message: str, report: LimitReport | None = None):
        super().__init__(message)
        self.report = report


class SearchError(RuntimeError):
    """The search did not narrow the bracket to within the tolerance (evaluation cap)."""


@dataclass(frozen=True)
class Candidate:
    """One evaluated member of the family."""

    slowness: float
    duration: float
    utilization: float  # worst rho / allowed; <= 1 feasible
    worst: str  # "joint quantity" of the worst check

    @property
    def feasible(self) -> bool:
        return self.utilization <= 1.0


@dataclass
class Plan:
    """The fastest feasible member of a family and the search that found it."""

    method: str
    trajectory: Any
    report: LimitReport
    parameters: dict[str, Any]
    evaluations: int  # trajectories checked with the elastic inverse dynamics
    samples: int  # elastic inverse-dynamics samples over all of them
    history: list[Candidate] = field(default_factory=list)

    @property
    def duration(self) -> float:
        return float(self.trajectory.duration)

    @property
    def t(self) -> np.ndarray:
        """The report's time grid [s]."""
        return self.report.t

    @property
    def result(self) -> Any:
        """Elastic inverse-dynamics result on :attr:`t`."""
        return self.report.elastic

    @property
    def feasible(self) -> bool:
        return self.report.feasible

    def to_dict(self) -> dict[str, Any]:
        return {
            "method": self.method,
            "duration": self.duration,
            "evaluations": self.evaluations,
            "parameters": {k: np.asarray(v).tolist() for k, v in self.parameters.items()},
            "history": [{"duration": c.duration, "utilization": c.utilization,
                         "feasible": c.feasible, "worst": c.worst} for c in self.history],
        }


# ---------------------------------------------------------------------------------------
# trajectory families


@dataclass
class Family:
    """x -> (trajectory, parameters used); x0 a first guess of the slowness."""

    method: str
    build: Callable[[float], tuple[Any, dict[str, Any]]]
    x0: float


def link_side_limits(robot: Any, configurations: np.ndarray) -> dict[str, np.ndarray]:
    """Link-side velocity [rad/s], acceleration [rad/s^2], jerk [rad/s^3] bounds (N,).

    v0 = omega_max / N; a0 = (N tau_max - |g|) / (N^2 I + M_ii), the acceleration the
    motor torque left after gravity g gives the reflected inertia; j0 = a0 omega_0 with
    omega_0 = sqrt(K / (N^2 I + M_ii)) the joint's locked-base natural frequency.
    Worst case (smallest) over the given configurations (M, N).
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


def _filtered_step_family(robot, start, goal, order: int, base: dict) -> Family:
    import planner

    def build(duration: float):
        return (planner.filtered_step(start, goal, order=order, duration=duration),
                {"order": order, "duration": duration})

    # a first guess: the step at the link-side velocity bound, stretched for the filter
    x0 = max(3.0 * float(np.max(np.abs(goal - start) / base["max_velocity"])), 0.2)
    return Family("filtered_step", build, x0)


def _scaled(base: dict, x: float, keys: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Limits for slowness x: velocity / x, acceleration / x^2, jerk / x^3."""
    power = {"max_velocity": 1, "max_acceleration": 2, "max_jerk": 3}
    return {k: base[k] / x ** power[k] for k in keys}


# Default smoothing of planned Ruckig motions, as a fraction of the Ruckig profile's duration.
# Short boxes make the high derivatives, and with them the elastic motor torques, spiky: on lbr2,
# planar2 and arm3 the default per-phase smoothing of ruckig_trajectory gave elastic-minus-rigid
# torque swings of 0.9-1.1 x the motor torque limit; 15 % of the profile gives 0.3-0.5 x and
# plans 2-7 % shorter (the spikes were what bound the motor torque).
PLAN_SMOOTHING = 0.15


def _ruckig_family(robot, start, goal, base: dict, smoothing_time: float | None) -> Family:
    import planner

    if smoothing_time is None:  # a fixed fraction of the unit member: the family is a time stretch
        unit = planner.ruckig_trajectory(start, goal, smoothness=robot.required_order + 1,
                                         **_scaled(base, 1.0, ("max_velocity", "max_acceleration", "max_jerk")))
        smoothing_time = PLAN_SMOOTHING * unit.profile_duration

    def build(x: float):
        parameters = {"time_stretch": x, **_scaled(base, x, ("max_velocity", "max_acceleration", "max_jerk"))}
        parameters["smoothing_time"] = smoothing_time * x
        traj = planner.ruckig_trajectory(start, goal, smoothness=robot.required_order + 1,
                                         **{k: v for k, v in parameters.items() if k != "time_stretch"})
        return traj, parameters

    return Family("ruckig", build, 1.0)


def _toppra_family(robot, path: np.ndarray, base: dict) -> Family:
    import planner

    def build(x: float):
        limits = _scaled(base, x, ("max_velocity", "max_acceleration"))
        traj = planner.toppra_trajectory(path, smoothness=robot.required_order + 1, **limits)
        return traj, {"time_stretch": x, **limits}

    return Family("toppra", build, 1.0)


# ---------------------------------------------------------------------------------------
# static feasibility


class AtRest:
    """The path of ``trajectory`` traversed infinitely slowly: q(t), all derivatives 0."""

    def __init__(self, trajectory: Any):
        self._trajectory = trajectory
        self.duration = float(trajectory.duration)
        self.num_joints = trajectory.num_joints
        self.default_tail = limits.default_tail(trajectory)

    def derivatives(self, t: np.ndarray, order: int) -> np.ndarray:
        q = self._trajectory.derivatives(np.asarray(t, dtype=float), 0)[:, 0, :]
        qd = np.zeros((len(q), order + 1, q.shape[1]))
        qd[:, 0] = q
        return qd


def _check_in_range(robot: Any, label: str, q: np.ndarray) -> None:
    lower, upper = np.asarray(robot.joint_lower), np.asarray(robot.joint_upper)
    for j in np.flatnonzero((q < lower) | (q > upper)):
        raise InfeasibleError(
            f"{label}: joint {robot.joint_names[j]} = {q[j]:.6g} rad is outside its range "
            f"[{lower[j]:.6g}, {upper[j]:.6g}] rad")


def _explain(report: LimitReport, check: limits.LimitCheck) -> str:
    """Why no duration helps: a joint range left by the path, or gravity at rest."""
    if check.quantity == "position":
        return (f"the path leaves the range of joint {check.joint}: q = {check.peak:.6g} rad at "
                f"t = {check.time:.4g} s, limit {check.limit:.6g} rad")
    label = limits.QUANTITIES[check.quantity][1]
    allowed = check.allowed_percent / 100 * check.limit
    where = ("at the start" if check.time == report.t[0] else "at the goal" if check.time == report.t[-1]
             else f"at the path point of t = {check.time:.4g} s")
    return (f"gravity alone (robot at rest {where}) needs {label} {abs(check.peak):.6g} {check.unit} "
            f"at joint {check.joint}, limit {check.limit:.6g} {check.unit}"
            + (f" ({allowed:.6g} allowed with the {100 * report.margin:.3g} % margin)"
               if report.margin else ""))


def static_report(robot: Any, trajectory: Any, margin: float, samples: int = 400) -> LimitReport:
    """Limits of holding the robot at rest anywhere on the trajectory's path."""
    rest = AtRest(trajectory)
    span = rest.duration + rest.default_tail
    # at rest the signals are gravity along the path: a coarse grid suffices (below 1 kHz)
    return limits._check(robot, rest, margin, samples / max(span, 1e-9), None, refine=False)


# ---------------------------------------------------------------------------------------
# the search


def _log_interpolate(lo: Candidate, hi: Candidate) -> float:
    """x where log rho, linear in log x between lo (rho > 1) and hi (rho <= 1), is 0."""
    a, b = np.log(lo.utilization), np.log(max(hi.utilization, 1e-12))
    w = a / (a - b) if a > b else 0.5
    return float(np.exp(np.log(lo.slowness) + w * (np.log(hi.slowness) - np.log(lo.slowness))))


def _exponent(points: list[Candidate]) -> float:
    """-d log rho / d log x from the two given points, clipped to [0.5, 3] (default 1)."""
    if len(points) < 2 or points[0].slowness == points[1].slowness:
        return 1.0
    (x0, u0), (x1, u1) = ((c.slowness, c.utilization) for c in points)
    p = -(np.log(u1) - np.log(u0)) / (np.log(x1) - np.log(x0))
    return float(np.clip(p, 0.5, 3.0)) if np.isfinite(p) else 1.0


def _bracket(history: list[Candidate]) -> tuple[Candidate | None, Candidate | None]:
    """Slowest infeasible and fastest feasible candidate so far."""
    infeasible = [c for c in history if not c.feasible]
    feasible = [c for c in history if c.feasible]
    return (max(infeasible, key=lambda c: c.slowness) if infeasible else None,
            min(feasible, key=lambda c: c.slowness) if feasible else None)


_SECANT_BUDGET = 10  # evaluations after which plain bisection takes over


def _next_slowness(history: list[Candidate], tolerance: float,
                   misses: int) -> tuple[float, bool | None]:
    """Next slowness to try and whether it is expected to be feasible (None: unknown)."""
    lo, hi = _bracket(history)
    if hi is None:  # slow down: rho ~ x^-p, aim 10 % past the boundary, at most x10
        p = _exponent(sorted(history, key=lambda c: -c.slowness)[:2])
        return lo.slowness * float(np.clip(lo.utilization ** (1 / p) * 1.1, 1.2, 10.0)), None
    if lo is None:  # speed up; p = 1 underestimates the torque growth, so this overshoots
        return hi.slowness * float(np.clip(max(hi.utilization, 1e-3) / 1.05, 0.1, 0.9)), None
    if misses >= 2 or len(history) >= _SECANT_BUDGET:  # the secant is not converging: bisect
        return float(np.sqrt(lo.slowness * hi.slowness)), None
    ratio = hi.slowness / lo.slowness
    x = _log_interpolate(lo, hi)
    # land just on the side of the farther bracket end, so that end moves in
    aim_feasible = hi.slowness / x > x / lo.slowness
    x *= (1 + tolerance / 3) if aim_feasible else (1 - tolerance / 3)
    return float(np.clip(x, lo.slowness * ratio**0.05, hi.slowness * ratio**-0.05)), aim_feasible


class _Progress:
    def __init__(self, enabled: bool, method: str):
        self.enabled, self.method = enabled, method

    def __call__(self, message: str) -> None:
        if self.enabled:
            print(f"limit-check plan [{self.method}] {message}", file=sys.stderr, flush=True)


def _options(margin, rate, tolerance, max_duration) -> tuple[float, float, float, float]:
    """The search options, validated (ValueError naming the argument)."""
    margin = limits.margin_fraction(margin)
    rate = limits.positive_number("rate", rate, "Hz")
    tolerance = limits.number("tolerance", tolerance)
    if not 0.0 < tolerance < 1.0:  # also refuses nan
        raise InputError(f"tolerance must be a relative duration in (0, 1), e.g. 0.01 for 1 %, "
                         f"got {tolerance!r}")
    max_duration = limits.positive_number("max_duration", max_duration, "s")
    return margin, rate, tolerance, max_duration


def search(robot: Any, family: Family, *, margin: float = 0.0, rate: float = 1000.0,
           tolerance: float = 0.01, max_duration: float = 120.0,
           progress: bool = False) -> Plan:
    """Shortest feasible member of ``family`` to within ``tolerance`` (relative duration)."""
    margin, rate, tolerance, max_duration = _options(margin, rate, tolerance, max_duration)
    say = _Progress(progress, family.method)
    history: list[Candidate] = []
    fastest = None  # (slowness, trajectory, parameters, report) of the fastest feasible member
    samples, misses, expected = 0, 0, None
    x = float(family.x0)
    while True:
        trajectory, parameters = family.build(x)
        report = check_limits(robot, trajectory, margin=margin, rate=rate)
        samples += report.samples
        for check in report.violated:  # the path is the same for every x
            if check.quantity == "position":
                raise InfeasibleError(f"no duration is feasible: {_explain(report, check)}", report)
        # the joint range does not depend on x: rank by the time-scale dependent limits
        worst = max((c for c in report.checks if c.quantity != "position"),
                    key=lambda c: c.utilization)
        cand = Candidate(x, float(trajectory.duration), worst.utilization,
                         f"{worst.joint} {limits.QUANTITIES[worst.quantity][1]}")
        history.append(cand)
        if cand.feasible and (fastest is None or x < fastest[0]):
            fastest = (x, trajectory, parameters, report)
        del trajectory, parameters  # only the fastest feasible member stays alive
        misses = misses + 1 if expected is not None and cand.feasible != expected else 0
        say(f"#{len(history)}: {cand.duration:.4f} s {'feasible' if cand.feasible else 'infeasible'}"
            f" (worst: {cand.worst} at {100 * cand.utilization:.1f} % of allowed)")
        lo, hi = _bracket(history)
        if hi is None and cand.duration >= max_duration * (1 - 1e-9):
            raise InfeasibleError(
                f"no {family.method} motion up to {max_duration:g} s satisfies the limits: at "
                f"{cand.duration:.4g} s the {cand.worst} still reaches "
                f"{100 * cand.utilization:.1f} % of its allowed value", report)
        if lo is not None and hi is not None and hi.duration <= (1 + tolerance) * lo.duration:
            break
        x, expected = _next_slowness(history, tolerance, misses)
        if hi is None:  # do not go past max_duration (duration ~ slowness)
            x = min(x, cand.slowness * max_duration / cand.duration)
        stalled = any(c.slowness == x for c in history)
        if stalled or len(history) >= MAX_EVALUATIONS:
            state = (f"fastest feasible so far {hi.duration:.6g} s" if hi else "no feasible member yet")
            state += f", slowest infeasible {lo.duration:.6g} s" if lo else ", no infeasible member yet"
            why = ("the bracket cannot be narrowed further in floating point" if stalled
                   else f"the cap of {MAX_EVALUATIONS} evaluations is reached")
            raise SearchError(f"the {family.method} search did not reach tolerance={tolerance:g} "
                              f"after {len(history)} evaluations: {why} ({state}); "
                              f"use a larger tolerance (e.g. 0.01)")
    _, trajectory, parameters, report = fastest
    if hi.duration > max_duration * (1 + 1e-9):
        raise InfeasibleError(f"no {family.method} motion up to {max_duration:g} s satisfies the "
                              f"limits: the shortest feasible one takes {hi.duration:.4g} s", report)
    say(f"done: {hi.duration:.4f} s after {len(history)} evaluations")
    return Plan(family.method, trajectory, report, parameters, len(history), samples, history)


def plan(robot: Any, goal: np.ndarray | None = None, start: np.ndarray | None = None,
         method: str = "filtered_step", waypoints: np.ndarray | None = None,
         margin: float = 0.0, *, order: int = 16, rate: float = 1000.0,
         tolerance: float = 0.01, max_duration: float = 120.0,
         smoothing_time: float | None = None, progress: bool = False) -> Plan:
    """Fastest motion of the ``method`` family from ``start`` (default zeros) to ``goal``
    [rad] that keeps every limit with ``margin`` (fraction in [0, 1)), to within
    ``tolerance`` (relative duration in (0, 1)), at most ``max_duration`` [s].

    ``waypoints`` (M, N) [rad] are passed through in between (TOPP-RA only); with
    waypoints the goal defaults to the last one. ``order`` is the filter order of
    filtered steps (an integer > robot.required_order). ``smoothing_time`` (Ruckig only,
    > 0 [s]) is the smoothing added to the unit-slowness member; None: ``PLAN_SMOOTHING`` (15 %)
    of its Ruckig profile's duration.
    ``rate`` [Hz] is the check grid (never below 1 kHz, see :func:`check_limits`).
    Raises :class:`InfeasibleError` when no duration is feasible, ValueError on bad input
    and :class:`SearchError` if the search cannot reach the tolerance.
    """
    limits.require_robot(robot)
    if not isinstance(method, str) or method not in METHODS:
        raise InputError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    margin, rate, tolerance, max_duration = _options(margin, rate, tolerance, max_duration)
    need = robot.required_order + 1
    try:
        order = _checks.integer("order", order, need)
    except ValueError:
        raise InputError(f"order must be an integer >= {need} (robot {robot.name} needs "
                         f"derivatives up to order {robot.required_order}, so the filter order "
                         f"must be at least {need} for continuous motor torques), got {order!r}") from None
    if smoothing_time is not None:
        if method != "ruckig":
            raise InputError(f"smoothing_time applies to method 'ruckig' only, not {method!r}")
        if limits.number("smoothing_time", smoothing_time) == 0:
            raise InputError(
                f"smoothing_time=0 leaves the Ruckig profile unsmoothed, only C2 (piecewise "
                f"constant jerk), but robot {robot.name} needs derivatives up to order "
                f"{robot.required_order} (C^{robot.required_order} for continuous motor torques): "
                f"give smoothing_time > 0 [s] or None (the default smoothing)")
        smoothing_time = limits.positive_number("smoothing_time", smoothing_time, "s")
    n = robot.num_joints
    path = _path(n, goal, start, waypoints, method)
    for label, q in (("start", path[0]), ("goal", path[-1])):
        _check_in_range(robot, label, q)
    for m, q in enumerate(path[1:-1]):
        _check_in_range(robot, f"waypoint {m + 1}", q)
    base = link_side_limits(robot, path)
    if method == "filtered_step":
        family = _filtered_step_family(robot, path[0], path[-1], order, base)
    elif method == "ruckig":
        family = _ruckig_family(robot, path[0], path[-1], base, smoothing_time)
    else:
        family = _toppra_family(robot, path, base)
    rest = static_report(robot, family.build(family.x0)[0], margin)
    if not rest.feasible:
        raise InfeasibleError(f"no duration is feasible: {_explain(rest, rest.worst)}", rest)
    return search(robot, family, margin=margin, rate=rate, tolerance=tolerance,
                  max_duration=max_duration, progress=progress)


def _path(n: int, goal, start, waypoints, method: str) -> np.ndarray:
    """Start, waypoints and goal as one (M, N) array, validated, repeats removed."""
    start = np.zeros(n) if start is None else _checks.joint_vector("start", start, n)
    rows = [start]
    if waypoints is not None:
        if method != "toppra":
            raise InputError(f"waypoints need method 'toppra', not {method!r}")
        try:
            w = np.asarray(waypoints, dtype=float)
        except (TypeError, ValueError) as error:
            raise InputError(f"waypoints must be an (M, {n}) array of joint positions [rad], "
                             f"one row per waypoint; got {waypoints!r:.200}") from error
        if w.ndim != 2 or w.shape[0] == 0 or w.shape[1] != n:
            raise InputError(f"waypoints must be an (M, {n}) array of joint positions [rad] with "
                             f"M >= 1, one row per waypoint; got shape {w.shape}")
        bad = np.argwhere(~np.isfinite(w))
        if bad.size:
            raise InputError(f"waypoints[{bad[0][0]}][{bad[0][1]}] = {w[tuple(bad[0])]} is not finite")
        rows += list(w)
    if goal is not None:
        rows.append(_checks.joint_vector("goal", goal, n))
    elif waypoints is None:
        raise InputError("a goal is required (or waypoints, whose last row is the goal)")
    path = [rows[0]] + [r for prev, r in zip(rows, rows[1:]) if not np.allclose(r, prev, atol=1e-12)]
    if len(path) < 2:
        raise InputError("the goal equals the start: there is nothing to plan")
    return np.array(path)
