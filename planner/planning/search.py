"""The fastest-feasible search over a one-parameter family (``planner.planning.families``).

With rho(x) the largest utilization of any limit relative to its allowed value, the search
finds the smallest slowness x with rho(x) <= 1: it brackets the boundary, then narrows the
bracket with safeguarded secant steps on log rho(log x) until the feasible end is within
``tolerance`` (1 %) of the infeasible one, i.e. of the shortest feasible duration. It stops
with :class:`SearchError` after MAX_EVALUATIONS members (or when the bracket cannot be
narrowed any more in floating point); it keeps only the fastest feasible member built so far
and a light history of (duration, utilization) per member.

Each member is checked with the elastic model only (``check_limits(..., rigid=False)``): the
rigid model, shown beside the elastic one, is computed once, for the plan's member (and for
the member an :class:`InfeasibleError` reports).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from dynamics.errors import InfeasibleError, SearchError

from .._validate import InputError, margin_fraction, number, positive_number
from ..limits.check import add_rigid_model, check_limits
from ..limits.ranges import QUANTITIES
from ..limits.report import LimitCheck, LimitReport
from ..trajectories.base import Trajectory
from .families import Family

if TYPE_CHECKING:
    from dynamics.inverse import InverseDynamicsResult
    from dynamics.robot import ElasticRobot

__all__ = ["MAX_EVALUATIONS", "Alternative", "Member", "InfeasibleError", "Plan", "SearchError", "explain",
           "search", "search_options"]

MAX_EVALUATIONS = 60  # members of a family checked at most by one search


@dataclass(frozen=True)
class Member:
    """One evaluated member of the family: slowness x, duration [s], utilization (worst
    rho / allowed; <= 1 feasible) and the worst limit ("joint quantity")."""

    slowness: float
    duration: float
    utilization: float
    worst: str

    @property
    def feasible(self) -> bool:
        return self.utilization <= 1.0

    def __repr__(self) -> str:
        return (f"Member(x={self.slowness:.4g}, {self.duration:.4g} s, {'feasible' if self.feasible else 'infeasible'}, "
                f"worst {self.worst} at {100 * self.utilization:.1f} % of allowed)")


@dataclass(frozen=True)
class Alternative:
    """Another family a plan was compared with (``Plan.alternatives``).

    ``duration`` [s]: its shortest feasible duration when ``exact``; else a duration none of
    its members beats: its member of that duration (the shortest plan found before it) exceeds
    a limit, so its own plan would be longer; None when it has no feasible plan at all.
    ``evaluations`` the members it checked, ``note`` why (its search's outcome or error).
    """

    method: str
    duration: float | None
    exact: bool
    evaluations: int
    note: str

    def __repr__(self) -> str:
        if self.duration is None:
            return f"{self.method}: none"
        return f"{self.method} {'' if self.exact else '> '}{self.duration:.4g} s"

    def to_dict(self) -> dict[str, Any]:
        return {"method": self.method, "duration": self.duration, "exact": self.exact,
                "evaluations": self.evaluations, "note": self.note}


@dataclass
class Plan:
    """The fastest feasible member of a family and the search that found it.

    ``trajectory`` the member, ``report`` its limit check (elastic and rigid model),
    ``parameters`` the family member's arguments, ``evaluations`` the members checked with
    the elastic inverse dynamics, ``samples`` the elastic samples over all of them,
    ``history`` one :class:`Member` per member; ``alternatives`` the other families it
    was compared with (:class:`Alternative`; empty where one family was asked for),
    ``request`` the validated request it answers (``planner.planning.PlanRequest``, with the
    pose goals solved, ``request.poses``; a retime's ``RetimeRequest``; None for a bare search).
    """

    method: str
    trajectory: Trajectory
    report: LimitReport
    parameters: dict[str, Any]
    evaluations: int
    samples: int
    history: list[Member] = field(default_factory=list)
    alternatives: tuple[Alternative, ...] = ()
    request: Any = None

    @property
    def duration(self) -> float:
        """The plan's duration [s]."""
        return float(self.trajectory.duration)

    @property
    def t(self) -> np.ndarray:
        """The report's time grid [s]."""
        return self.report.t

    @property
    def result(self) -> InverseDynamicsResult:
        """Elastic inverse-dynamics result on :attr:`t`."""
        return self.report.elastic

    @property
    def feasible(self) -> bool:
        return self.report.feasible

    def __repr__(self) -> str:
        worst = self.report.worst if self.report.checks else None
        binding = (f", binding {worst.joint} {QUANTITIES[worst.quantity][1]} ({worst.margin_percent:.1f} % "
                   f"headroom)" if worst else "")
        others = f"; {', '.join(map(repr, self.alternatives))}" if self.alternatives else ""
        return (f"Plan({self.method!r}, {self.duration:.4g} s, {self.evaluations} evaluations, "
                f"{'feasible' if self.feasible else 'INFEASIBLE'}{binding}{others})")

    def summary(self) -> list[str]:
        """What the plan is, one line each: the family and its search (a retime: how much slower
        or faster the motion plays), every alternative, every pose goal solved (the notes
        ``limit-check plan`` prints)."""
        if self.duration == 0:
            lines = [f"plan: the goal is the start: the robot holds still there (duration 0); checked "
                     f"at rest over the {self.report.tail:g} s tail (gravity), which an export writes"]
        elif self.method == "retime":  # how much slower or faster the motion plays
            x, tolerance = self.parameters["time_stretch"], getattr(self.request, "tolerance", None)
            source = getattr(self.request, "source", None)
            lines = [f"plan: retime{f' of {source}' if source else ''}, shortest feasible duration "
                     f"{self.duration:.4f} s" + (f" (to {100 * tolerance:g} %)" if tolerance else "")
                     + f": the motion played {x:.4g} times {'slower' if x >= 1 else 'as long'} ({1 / x:.4g} x "
                     f"its speed), {self.evaluations} inverse-dynamics evaluations"]
        else:
            tolerance = getattr(self.request, "tolerance", None)
            lines = [f"plan: {self.method}"
                     + (f" (the shortest of {1 + len(self.alternatives)} families)" if self.alternatives else "")
                     + f", shortest feasible duration {self.duration:.4f} s"
                     + (f" (to {100 * tolerance:g} %)" if tolerance else "")
                     + f", {self.evaluations} inverse-dynamics evaluations"]
        for other in self.alternatives:
            lines.append(f"compared: {other!r} ({other.evaluations} evaluation"
                         f"{'s' if other.evaluations != 1 else ''}): {other.note}")
        for solved in getattr(self.request, "poses", ()):
            lines.append(f"{solved.name}: frame {solved.frame} at {solved.pose!r}: q = "
                         f"[{', '.join(f'{x:.6g}' for x in solved.q)}] rad by Drake's InverseKinematics "
                         f"(error {solved.position_error:.2g} m, {solved.angle_error:.2g} rad)")
        return lines

    def to_dict(self) -> dict[str, Any]:
        return {
            "method": self.method,
            "duration": self.duration,
            "evaluations": self.evaluations,
            "parameters": {k: np.asarray(v).tolist() for k, v in self.parameters.items()},
            "history": [{"duration": c.duration, "utilization": c.utilization,
                         "feasible": c.feasible, "worst": c.worst} for c in self.history],
            "alternatives": [a.to_dict() for a in self.alternatives],
            "poses": [p.to_dict() for p in getattr(self.request, "poses", ())],
        }


# ---------------------------------------------------------------------------------------
# the search


def _log_interpolate(lo: Member, hi: Member) -> float:
    """x where log rho, linear in log x between lo (rho > 1) and hi (rho <= 1), is 0."""
    a, b = np.log(lo.utilization), np.log(max(hi.utilization, 1e-12))
    w = a / (a - b) if a > b else 0.5
    return float(np.exp(np.log(lo.slowness) + w * (np.log(hi.slowness) - np.log(lo.slowness))))


def _exponent(points: list[Member]) -> float:
    """-d log rho / d log x from the two given points, clipped to [0.5, 3] (default 1)."""
    if len(points) < 2 or points[0].slowness == points[1].slowness:
        return 1.0
    (x0, u0), (x1, u1) = ((c.slowness, c.utilization) for c in points)
    p = -(np.log(u1) - np.log(u0)) / (np.log(x1) - np.log(x0))
    return float(np.clip(p, 0.5, 3.0)) if np.isfinite(p) else 1.0


def _bracket(history: list[Member]) -> tuple[Member | None, Member | None]:
    """Slowest infeasible and fastest feasible candidate so far."""
    infeasible = [c for c in history if not c.feasible]
    feasible = [c for c in history if c.feasible]
    return (max(infeasible, key=lambda c: c.slowness) if infeasible else None,
            min(feasible, key=lambda c: c.slowness) if feasible else None)


_SECANT_BUDGET = 10  # evaluations after which plain bisection takes over


def _next_slowness(history: list[Member], tolerance: float,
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


def explain(report: LimitReport, check: LimitCheck) -> str:
    """Why no duration helps: a joint range left by the path, or gravity at rest."""
    if check.quantity == "position":
        return (f"the path leaves the range of joint {check.joint}: q = {check.peak:.6g} rad at "
                f"t = {check.time:.4g} s, limit {check.limit:.6g} rad")
    label = QUANTITIES[check.quantity][1]
    allowed = check.allowed_percent / 100 * check.limit
    where = ("at the start" if check.time == report.t[0] else "at the goal" if check.time == report.t[-1]
             else f"at the path point of t = {check.time:.4g} s")
    return (f"gravity alone (robot at rest {where}) needs {label} {abs(check.peak):.6g} {check.unit} "
            f"at joint {check.joint}, limit {check.limit:.6g} {check.unit}"
            + (f" ({allowed:.6g} allowed with the {100 * report.margin:.3g} % margin)"
               if report.margin else ""))


def search_options(margin: Any, rate: Any, tolerance: Any,
                   max_duration: Any) -> tuple[float, float, float, float]:
    """The search options, validated (InputError naming the argument): margin (fraction),
    rate [Hz], tolerance (relative duration in (0, 1)), max_duration [s]."""
    margin = margin_fraction(margin)
    rate = positive_number("rate", rate, "Hz")
    tolerance = number("tolerance", tolerance)
    if not 0.0 < tolerance < 1.0:  # also refuses nan
        raise InputError(f"tolerance must be a relative duration in (0, 1), e.g. 0.01 for 1 %, "
                         f"got {tolerance!r}")
    max_duration = positive_number("max_duration", max_duration, "s")
    return margin, rate, tolerance, max_duration


def search(robot: ElasticRobot, family: Family, *, margin: float = 0.0, rate: float = 1000.0,
           tolerance: float = 0.01, max_duration: float = 120.0,
           progress: bool = False, history: list[Member] | None = None,
           rigid: bool = True) -> Plan:
    """Shortest feasible member of ``family`` to within ``tolerance`` (relative duration),
    checked on a grid of ``rate`` [Hz] (at least 1 kHz) with ``margin``, at most
    ``max_duration`` [s]. ``history``: the list each member's :class:`Member` is appended
    to (default a new one), which keeps them also when the search raises. ``rigid``: the
    rigid model is added to the plan's report (and to an InfeasibleError's); without it a
    caller comparing families adds it to the one plan it keeps."""
    margin, rate, tolerance, max_duration = search_options(margin, rate, tolerance, max_duration)
    say = _Progress(progress, family.method)
    history = [] if history is None else history
    with_rigid = add_rigid_model if rigid else (lambda robot, trajectory, report: report)
    fastest = None  # (slowness, trajectory, parameters, report) of the fastest feasible member
    samples, misses, expected = 0, 0, None
    x = float(family.x0)
    while True:
        trajectory, parameters = family.build(x)
        report = check_limits(robot, trajectory, margin=margin, rate=rate, rigid=False)
        samples += report.samples
        for check in report.violated:  # the path is the same for every x
            if check.quantity == "position":
                raise InfeasibleError(f"no duration is feasible: {explain(report, check)}",
                                      with_rigid(robot, trajectory, report))
        # the joint range does not depend on x: rank by the time-scale dependent limits
        worst = max((c for c in report.checks if c.quantity != "position"),
                    key=lambda c: c.utilization)
        cand = Member(x, float(trajectory.duration), worst.utilization,
                         f"{worst.joint} {QUANTITIES[worst.quantity][1]}")
        history.append(cand)
        if cand.feasible and (fastest is None or x < fastest[0]):
            fastest = (x, trajectory, parameters, report)
        del parameters  # only the fastest feasible member stays alive
        misses = misses + 1 if expected is not None and cand.feasible != expected else 0
        say(f"#{len(history)}: {cand.duration:.4f} s {'feasible' if cand.feasible else 'infeasible'}"
            f" (worst: {cand.worst} at {100 * cand.utilization:.1f} % of allowed)")
        lo, hi = _bracket(history)
        if hi is None and cand.duration >= max_duration * (1 - 1e-9):
            raise InfeasibleError(
                f"no {family.method} motion up to {max_duration:g} s satisfies the limits: at "
                f"{cand.duration:.4g} s the {cand.worst} still reaches "
                f"{100 * cand.utilization:.1f} % of its allowed value",
                with_rigid(robot, trajectory, report))
        del trajectory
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
    report = with_rigid(robot, trajectory, report)  # the rigid model, once
    if hi.duration > max_duration * (1 + 1e-9):
        raise InfeasibleError(f"no {family.method} motion up to {max_duration:g} s satisfies the "
                              f"limits: the shortest feasible one takes {hi.duration:.4g} s", report)
    say(f"done: {hi.duration:.4f} s after {len(history)} evaluations")
    return Plan(family.method, trajectory, report, parameters, len(history), samples, history)
