"""The limit check of a trajectory with the elastic inverse dynamics (``check_limits``).

The check grid is uniform over [0, duration + tail] at a rate of at least MIN_RATE (1 kHz),
joined by the trajectory's breakpoints and, in pieces narrower than six grid steps, by equally
spaced interior points -- except for a motion smooth enough for the robot whose features are
known to span six grid steps or more (a box-smoothed one, ``Trajectory.feature_width``): its
motor torques are continuous, with at most kinks at breakpoints, which the peak refinement
finds, so its grid is the uniform one and its ends (``ranges`` says what is compared, ``peaks``
how maxima are refined).
On the grid the trajectory is evaluated once (``evaluation``): its derivatives to the order K
the elastic model needs feed the elastic model and, from the same array, the rigid model
(theta = N q, rotor terms kept) that the report shows beside it. ``rigid=False`` leaves the
rigid model out (the search does that for every member it discards); :func:`add_rigid_model`
adds it to a report afterwards, from the report's own q, q_dot, q_ddot.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from .._validate import (MAX_LOG_SAMPLES, MAX_SAMPLES, InputError, margin_fraction, non_negative_number,
                         positive_number, require_robot, require_sample_budget)
from ..trajectories.adapters import as_trajectory
from ..trajectories.base import Trajectory, default_tail, uniform_grid
from ..trajectories.smoothed import Smoothed
from .evaluation import Evaluation, evaluate, rigid_model
from .peaks import JUMP, refined_peaks, sampled_peak, violation_intervals
from .ranges import QUANTITIES, AdmissibleRange, admissible_ranges
from .report import LimitCheck, LimitReport
from .uncertainty import uncertainty_of

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

__all__ = ["MIN_RATE", "AtRest", "add_rigid_model", "check_at_rest", "check_limits",
           "check_grid", "require_trajectory", "smoothness_message"]

MIN_RATE = 1000.0  # [Hz] the check grid is never coarser than this
_PIECE_INTERVALS = 6  # a trajectory piece narrower than this many grid steps is sampled
                      # at this many equal intervals (features are about a piece wide)
REST_SAMPLES = 400  # grid of the at-rest check (gravity along the path: smooth, no refinement)
STREAMED = 200_000  # a grid of more samples is checked in one streamed pass


def require_trajectory(robot: ElasticRobot, trajectory: Any) -> float:
    """``trajectory`` must fit ``robot`` and be smooth enough for it; returns its duration [s].

    Any object with ``duration``, ``num_joints`` and ``derivatives(t, order)`` is a
    trajectory here (a :class:`Trajectory` declares more: ``smoothness``, ``breakpoints``,
    ``default_tail``, which are used where given)."""
    if not all(hasattr(trajectory, a) for a in ("duration", "num_joints", "derivatives")):
        raise InputError(f"trajectory must have duration, num_joints and derivatives(t, order), "
                         f"got {trajectory!r}")
    if trajectory.num_joints != robot.num_joints:
        raise InputError(f"trajectory has {trajectory.num_joints} joints, "
                         f"robot {robot.name} has {robot.num_joints}")
    duration = non_negative_number("trajectory.duration", trajectory.duration, "s")
    smoothness = getattr(trajectory, "smoothness", None)
    if smoothness is not None and smoothness < robot.required_order:
        raise InputError(smoothness_message(robot, trajectory, smoothness))
    return duration


def smoothness_message(robot: ElasticRobot, trajectory: Any, smoothness: int) -> str:
    """The one message for a motion less smooth than the robot needs (objects and files)."""
    K = robot.required_order
    what = getattr(trajectory, "kind", None) or type(trajectory).__name__
    advice = getattr(trajectory, "smoothness_advice", None)  # other libraries' objects say why
    why, fix = advice(K + 1) if advice is not None else ("", "")
    return (f"the {what} has derivatives up to order {smoothness} only (it is only "
            f"C^{smoothness - 1}{'; ' + why if why else ''}), but robot {robot.name} needs derivatives "
            f"up to order {K} for its motor torques: use planner.smooth(trajectory, {K + 1}) to smooth it "
            f"exactly (limit-check: --smooth), {fix or f'or a trajectory of smoothness >= {K + 1}'}")


def check_grid(robot: ElasticRobot, trajectory: Any, end: float,
               rate: float) -> tuple[np.ndarray, list[str]]:
    """The check grid on [0, end] [s] and its notes: the uniform grid at ``rate`` [Hz] joined
    by the trajectory's breakpoints and, in pieces narrower than _PIECE_INTERVALS grid steps,
    by equally spaced interior points.

    A trajectory only C^(K-1) for the K = robot.required_order derivatives the dynamics
    needs has motor torques that jump at its breakpoints b: then b - JUMP is sampled too.
    A smoother one whose ``feature_width`` spans _PIECE_INTERVALS grid steps or more gets the
    uniform grid and its first and last breakpoint only: its motor torques are continuous and
    vary over a feature width or more, their kinks at breakpoints are found by the refinement
    (measured on Ruckig and TOPP-RA plans of lbr2, planar2, arm3 and iiwa14: durations within
    3e-9 and peaks within 1e-8 of the limits of the grid with every breakpoint).
    """
    t = uniform_grid(end, rate, minimum=3)
    breaks = np.asarray(getattr(trajectory, "breakpoints", []), dtype=float)
    breaks = np.unique(np.clip(breaks, 0.0, end))
    if breaks.size < 2:
        return t, []
    smoothness = getattr(trajectory, "smoothness", np.inf)
    wide = float(getattr(trajectory, "feature_width", 0.0)) * rate >= _PIECE_INTERVALS
    if wide and smoothness > robot.required_order:
        return np.union1d(t, breaks[[0, -1]]), []
    width = np.diff(breaks)
    narrow = width * rate < _PIECE_INTERVALS
    fractions = np.arange(1, _PIECE_INTERVALS) / _PIECE_INTERVALS
    interior = (breaks[:-1][narrow, None] + width[narrow, None] * fractions).ravel()
    notes = []
    if smoothness <= robot.required_order:
        notes.append(f"the trajectory is only C^{smoothness - 1}; robot {robot.name} "
                     f"needs derivatives up to order {robot.required_order}: motor torques jump "
                     f"at its {breaks.size} breakpoints (both sides checked)")
        breaks = np.union1d(breaks, breaks[breaks > 0] - JUMP)
    require_sample_budget(len(t) + len(breaks) + len(interior),
                          f"the {len(t)}-sample grid with the trajectory's {breaks.size} breakpoints",
                          "use a lower rate or a trajectory with fewer pieces")
    return np.union1d(np.union1d(t, breaks), interior), notes


def check_limits(robot: ElasticRobot, trajectory: Trajectory, *, margin: float = 0.0,
                 rate: float = 1000.0, tail: float | None = None, refine: bool = True,
                 rigid: bool = True, progress: bool = False) -> LimitReport:
    """Check the motor, spring and joint limits of ``robot`` along ``trajectory``.

    The elastic inverse dynamics is evaluated on the check grid (:func:`check_grid`) over
    [0, duration + tail] (tail [s], default the trajectory's ``default_tail``: 20 % of the
    duration, 0 for samples) and refined locally around every peak (``refine``). ``rate``
    [Hz] is the grid's rate, but never below MIN_RATE (1 kHz): a lower ``rate`` (e.g. an
    export rate) is raised to 1 kHz and the report says so (``report.rate`` is the rate used).
    A grid of more than MAX_SAMPLES samples is refused. ``margin`` is a fraction: 0.1 allows
    90 % of each motor/spring limit. ``rigid``: also evaluate the rigid model (from the same
    derivatives) for ``report.rigid`` and each check's ``rigid_peak``. For a sampled
    trajectory (a file) its uncertainty model (:func:`~planner.limits.uncertainty.uncertainty_of`:
    interpolation, reconstruction or smoothing) names what is checked and gives every peak its
    band (``report.uncertainty``, ``report.bands``; too coarse samples raise
    :class:`InputError`). ``progress``:
    a long log's check (:mod:`planner.limits.streamed`) prints progress lines on stderr.
    """
    require_robot(robot)
    trajectory = as_trajectory(trajectory, robot.num_joints, robot_name=f"robot {robot.name}")
    require_trajectory(robot, trajectory)
    margin = margin_fraction(margin)
    rate = positive_number("rate", rate, "Hz")
    if tail is not None:
        tail = non_negative_number("tail", tail, "s")
    notes = []
    if rate < MIN_RATE:
        notes.append(f"check grid {MIN_RATE:g} Hz (the {rate:g} Hz asked for is below the "
                     f"{MIN_RATE:g} Hz the check never goes under)")
        rate = MIN_RATE
    if isinstance(trajectory, Smoothed):
        notes.append(trajectory.describe_smoothing())
    span = float(trajectory.duration) + (default_tail(trajectory) if tail is None else tail)
    budget = MAX_LOG_SAMPLES if getattr(trajectory, "is_log", False) else MAX_SAMPLES
    if span * rate > budget:  # before any work
        raise InputError(f"rate={rate:g} Hz over {span:g} s gives {span * rate:.3g} samples, more than "
                         f"the {budget:,} allowed: use a lower rate (rate <= {budget / max(span, 1e-300):.4g})")
    uncertainty = uncertainty_of(robot, trajectory, margin)  # None: known exactly
    checked = trajectory if uncertainty is None else uncertainty.trajectory
    report = _check(robot, checked, margin, rate, tail, bool(refine), bool(rigid), notes,
                    progress=bool(progress))
    if uncertainty is None:
        return report
    found = uncertainty.bands(robot, report)
    return dataclasses.replace(report, notes=[*report.notes, *found.notes], uncertainty=uncertainty,
                               bands=found.bands, jumps=found.jumps, noise=found.noise,
                               decide=found.decide)


def _peaks(robot: ElasticRobot, trajectory: Any, evaluation: Evaluation, ranges: list[AdmissibleRange],
           model: str, grid_rho: dict[str, np.ndarray] | None = None) -> tuple[dict, int]:
    """Refined peaks of the ``model`` ("elastic" or "rigid") on the evaluation's grid."""
    def at(t: np.ndarray) -> dict[str, np.ndarray]:
        return evaluate(robot, trajectory.derivatives, t, elastic=model == "elastic",
                        rigid=model == "rigid").signals(model)

    return refined_peaks(at, evaluation.t, evaluation.signals(model), ranges, grid_rho=grid_rho)


def _rigid_peaks(robot: ElasticRobot, trajectory: Any, evaluation: Evaluation,
                 ranges: list[AdmissibleRange], refine: bool) -> dict[tuple[str, int], float]:
    """The rigid model's peak value per (quantity, joint): the refined one (``refine``) or the
    grid's."""
    rigid = evaluation.signals("rigid")
    rho_of = {r.quantity: r.utilization(rigid[r.quantity]) for r in ranges}  # once per grid
    peaks = _peaks(robot, trajectory, evaluation, ranges, "rigid", rho_of)[0] if refine else {}
    out = {}
    for r in ranges:
        rho = rho_of[r.quantity]
        for j in np.flatnonzero(np.isfinite(r.half)):
            sampled = sampled_peak(evaluation.t, rho[:, j], rigid[r.quantity][:, j])
            out[(r.quantity, int(j))] = max(peaks.get((r.quantity, j), sampled), sampled)[2]
    return out


def _check(robot: ElasticRobot, trajectory: Any, margin: float, rate: float,
           tail: float | None, refine: bool, rigid: bool, notes: Sequence[str] = (),
           progress: bool = False) -> LimitReport:
    """check_limits on validated arguments, at any grid ``rate`` (also below MIN_RATE);
    ``notes`` come first in the report. The grid of a trajectory that declares ``streamed`` (a
    log's reconstruction) of more than STREAMED samples is streamed, up to MAX_LOG_SAMPLES
    (:mod:`planner.limits.streamed`; ``progress`` on stderr)."""
    ranges = admissible_ranges(robot, margin)
    tail = default_tail(trajectory) if tail is None else float(tail)
    end = float(trajectory.duration) + tail
    if end * rate > STREAMED and getattr(trajectory, "streamed", False):
        if end * rate > MAX_LOG_SAMPLES:
            raise InputError(f"rate={rate:g} Hz over the log's {end:g} s gives {end * rate:.3g} samples, "
                             f"more than the {MAX_LOG_SAMPLES:,} a log's check may have: use a lower rate")
        from .streamed import streamed_check

        return streamed_check(robot, trajectory, ranges, margin, end, rate, refine, rigid, notes, progress)
    t, grid_notes = check_grid(robot, trajectory, end, rate)
    grid = evaluate(robot, trajectory.derivatives, t, elastic=True, rigid=rigid)
    elastic = grid.signals("elastic")
    rho_of = {r.quantity: r.utilization(elastic[r.quantity]) for r in ranges}  # once per grid
    peaks, extra = _peaks(robot, trajectory, grid, ranges, "elastic", rho_of) if refine else ({}, 0)
    rigid_peaks = _rigid_peaks(robot, trajectory, grid, ranges, refine) if rigid else {}
    checks = []
    for r in ranges:
        rho = rho_of[r.quantity]
        for j in np.flatnonzero(np.isfinite(r.half)):
            sampled = sampled_peak(t, rho[:, j], elastic[r.quantity][:, j])
            peak_rho, peak_t, peak = max(peaks.get((r.quantity, j), sampled), sampled)
            violations = violation_intervals(t, rho[:, j], r.allowed)
            if peak_rho > r.allowed and not violations:  # only the refined peak is over
                violations = [(peak_t, peak_t)]
            checks.append(LimitCheck(
                joint=robot.joint_names[j], quantity=r.quantity, unit=QUANTITIES[r.quantity][0],
                peak=peak, time=peak_t, limit=r.limit(j, peak),
                margin_percent=100.0 * (1.0 - peak_rho), allowed_percent=100.0 * r.allowed,
                violations=violations, rigid_peak=rigid_peaks.get((r.quantity, int(j)))))
    return LimitReport(
        robot=robot.name, joints=list(robot.joint_names), duration=float(trajectory.duration),
        tail=tail, rate=float(rate), margin=float(margin), checks=_friction_shares(robot, trajectory, checks), t=t,
        motion=grid.motion, elastic=grid.elastic, rigid=grid.rigid, samples=len(t) + extra,
        notes=[*notes, *grid_notes])


def _friction_shares(robot: ElasticRobot, trajectory: Any, checks: list[LimitCheck]) -> list[LimitCheck]:
    """The checks with the motor friction's share of each motor-torque peak, from the elastic
    model evaluated again at the peak times (the same derivatives, so the same torques)."""
    model = robot.model
    motor = [k for k, c in enumerate(checks) if c.quantity == "motor_torque"]
    if not motor or not (np.any(model.motor_viscous) or np.any(model.motor_coulomb)):
        return checks
    friction = evaluate(robot, trajectory.derivatives, np.array([checks[k].time for k in motor])).elastic.motor_friction
    out = list(checks)
    for row, k in enumerate(motor):
        c = checks[k]
        share = friction[row, robot.joint_names.index(c.joint)] / c.peak if c.peak else 0.0
        out[k] = dataclasses.replace(c, friction_share=float(share))
    return out


def add_rigid_model(robot: ElasticRobot, trajectory: Any, report: LimitReport, *,
                    refine: bool = True) -> LimitReport:
    """``report`` (made with ``rigid=False``) with the rigid model added: ``report.rigid`` from
    the report's own q, q_dot, q_ddot on its grid, and each check's ``rigid_peak``, refined
    (``refine``) as ``check_limits`` refines them. The result equals ``check_limits`` with
    ``rigid=True``; the elastic part is not evaluated again."""
    ranges = admissible_ranges(robot, report.margin)
    grid = Evaluation(report.t, report.motion, report.elastic, rigid_model(robot, report.motion))
    rigid_peaks = _rigid_peaks(robot, trajectory, grid, ranges, refine)
    checks = [dataclasses.replace(c, rigid_peak=rigid_peaks[(c.quantity, report.joints.index(c.joint))])
              for c in report.checks]
    return dataclasses.replace(report, checks=checks, rigid=grid.rigid, notes=list(report.notes))


class AtRest(Trajectory):
    """The path of ``trajectory`` traversed infinitely slowly: q(t), every derivative 0.

    What holding the robot still anywhere on the path costs (gravity): its limit check is the
    static feasibility of a whole family of time scalings of that path."""

    def __init__(self, trajectory: Any) -> None:
        self._trajectory = trajectory
        q = trajectory.derivatives(np.array([0.0, float(trajectory.duration)]), 0)[:, 0, :]
        super().__init__(q[0], q[1], float(trajectory.duration), np.iinfo(np.int32).max)
        self._tail = default_tail(trajectory)

    @property
    def breakpoints(self) -> np.ndarray:
        return np.array([])  # every derivative is zero: nothing jumps

    @property
    def default_tail(self) -> float:
        return self._tail

    def _rest_masks(self, t: np.ndarray, side: str) -> tuple[np.ndarray, np.ndarray]:
        none = np.zeros(t.shape, dtype=bool)
        return none, none

    def _evaluate(self, t: np.ndarray, order: int, side: str) -> np.ndarray:
        q = self._trajectory.derivatives(t, 0)[:, 0, :]
        qd = np.zeros((len(q), order + 1, q.shape[1]))
        qd[:, 0] = q
        return qd


def check_at_rest(robot: ElasticRobot, trajectory: Any, *, margin: float = 0.0,
                  samples: int = REST_SAMPLES) -> LimitReport:
    """The limits of holding ``robot`` at rest anywhere on ``trajectory``'s path (over its
    duration and default tail), on ``samples`` grid points without refinement: at rest the
    signals are gravity along the path, so a coarse grid (below MIN_RATE) suffices."""
    require_robot(robot)
    require_trajectory(robot, trajectory)
    rest = AtRest(trajectory)
    span = rest.duration + rest.default_tail
    return _check(robot, rest, margin_fraction(margin), samples / max(span, 1e-9), None,
                  refine=False, rigid=True)

