"""Other libraries' trajectories in: pydrake, Ruckig and TOPP-RA objects as toolkit trajectories.

:func:`as_trajectory` maps an object to a :class:`~planner.trajectories.base.Trajectory`; the
object's rows (pydrake), degrees of freedom (Ruckig) or columns (TOPP-RA) are the robot's
joints in order [rad], its time [s] is shifted to start at 0 (``start_time`` keeps the
object's own). Where the object is piecewise polynomial, its pieces are read exactly
(:class:`ExternalPieces`) and its smoothness is what they show:

* pydrake ``PiecewisePolynomial``: each segment's polynomial matrix (coefficients in the
  segment's local time), exactly;
* pydrake ``BsplineTrajectory``: its basis (knots, order) and control points as a B-spline,
  converted to local Taylor coefficients per knot interval (scipy);
* ``ruckig.Trajectory`` (one section): its piecewise-constant jerk integrated from its state
  at t = 0 (:func:`planner.trajectories.ruckig_profile.jerk_profile`): C^2;
* TOPP-RA: ``ParametrizeSpline`` and ``SplineInterpolator`` (their scipy ``CubicSpline``,
  C^2), ``PolynomialPath``, and ``ParametrizeConstAccel`` (the path q(s) -- a spline or
  polynomial path -- composed exactly with its piecewise-quadratic s(t): C^1).

The smoothness r of pieces (derivatives 0..r-1 continuous) is the lowest order k whose
one-sided values differ at an interior breakpoint by more than ``JUMP_TOLERANCE`` of that
derivative's largest magnitude; at its two ends the object is compared with rest at its end
positions (the toolkit's protocol) when it stops there -- its velocity zero to that tolerance
at both ends: then an acceleration (or higher derivative) that does not vanish at an end is a
jump too -- and otherwise (a piece of a longer motion), like a log, it is not extrapolated: its
check covers its own time span only (``default_tail`` 0).

Other pydrake ``Trajectory`` objects (``PathParameterizedTrajectory``, ``Trajectory``
subclasses of your own, ...) are evaluated through ``EvalDerivative(t, k)``
(:class:`DrakeTrajectory`): a ``PathParameterizedTrajectory`` is as smooth as the less smooth
of its path and time scaling; any other is taken as smooth to the highest derivative it
evaluates (up to MAX_SMOOTHNESS): its breaks cannot be seen from outside, so the caller vouches
for it. Objects of the wrong size raise :class:`InputError` naming the sizes.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._validate import InputError
from .base import OwnSpan, Trajectory
from .pieces import PiecewiseTrajectory, PolynomialPieces
from .smoothing import MAX_SMOOTHNESS

__all__ = ["JUMP_TOLERANCE", "DrakeTrajectory", "ExternalPieces", "as_trajectory",
           "pieces_smoothness", "polynomial_pieces"]

#: a one-sided difference of derivative k larger than this fraction of max |q^(k)| is a jump
JUMP_TOLERANCE = 1e-7
_SMOOTH = 10**6  # smoothness of pieces that show no jump at all (C^inf)


def _one_sided(pieces: PolynomialPieces, order: int) -> tuple[np.ndarray, np.ndarray]:
    """Derivatives (P, order+1, N) at each piece's start (right limits) and end (left limits)."""
    from dynamics import taylor

    fac = taylor.factorials(order + 1)[None, :, None]
    local = np.moveaxis(pieces.coeffs, 1, 0)                               # (D+1, P, N)
    right = np.moveaxis(taylor.shift(local, np.zeros(pieces.num_pieces), order), 0, 1) * fac
    left = np.moveaxis(taylor.shift(local, pieces.widths, order), 0, 1) * fac
    return right, left


def _end_values(pieces: PolynomialPieces, p: int, order: int) -> np.ndarray:
    """Derivatives (order+1, N) of piece p at its own end (its left limit there)."""
    return _one_sided(PolynomialPieces(pieces.breakpoints[p:p + 2], pieces.coeffs[p:p + 1]), order)[1][0]


_DERIVATIVES = {1: "velocity", 2: "acceleration", 3: "jerk", 4: "snap"}


def _derivative(k: int) -> str:
    return _DERIVATIVES.get(k, f"derivative {k}")


def _first_jump(pieces: PolynomialPieces, *, ends: bool) -> tuple[int, str, float]:
    """The smoothness r of ``pieces`` (module docstring) and where derivative r jumps first:
    "interior", "start" or "end" (against rest), or "" (C^inf), and the time [s] there."""
    order = pieces.degree + 1
    right, left = _one_sided(pieces, order)
    interior = right[1:] - left[:-1]                          # (P-1, order+1, N)
    start, end = right[:1].copy(), left[-1:].copy()
    start[:, 0] = end[:, 0] = 0.0                             # positions: compared with themselves
    scale = np.maximum(np.abs(right).max(axis=(0, 2)), np.abs(left).max(axis=(0, 2)))  # (order+1,)
    places = [(interior, "interior")] + ([(start, "start"), (end, "end")] if ends else [])
    for k in range(order + 1):
        for jumps, place in places:
            if len(jumps) and np.abs(jumps[:, k]).max() > JUMP_TOLERANCE * scale[k] + 1e-300:
                at = {"start": 0, "end": -1}.get(place, int(np.argmax(np.abs(jumps[:, k]).max(axis=1))) + 1)
                return k, place, float(pieces.breakpoints[at])
    return _SMOOTH, "", 0.0


def pieces_smoothness(pieces: PolynomialPieces, *, ends: bool) -> int:
    """The smoothness r of ``pieces`` (module docstring): the lowest derivative that jumps at an
    interior breakpoint (and, with ``ends``, against rest at the two ends), or C^inf."""
    return _first_jump(pieces, ends=ends)[0]


def _rests_at_ends(pieces: PolynomialPieces) -> bool:
    """Whether the velocity is zero (to JUMP_TOLERANCE of its peak) at both ends: then the
    object stops there, and whatever else jumps against rest counts."""
    right, left = _one_sided(pieces, 1)
    scale = max(np.abs(right[:, 1]).max(), np.abs(left[:, 1]).max(), 1e-300)
    return bool(max(np.abs(right[0, 1]).max(), np.abs(left[-1, 1]).max()) <= JUMP_TOLERANCE * scale)


class ExternalPieces(PiecewiseTrajectory):
    """Another library's piecewise-polynomial trajectory read as exact pieces.

    Attributes (besides those of :class:`PiecewiseTrajectory`): ``kind`` (what it was, e.g.
    "pydrake PiecewisePolynomial"), ``source`` (the object), ``start_time`` [s] (its own
    start), ``rests`` (whether it stops at both ends -- zero velocity: else its check covers
    its own span only, ``default_tail`` 0, and nothing is extrapolated)."""

    def __init__(self, pieces: PolynomialPieces, kind: str, source: Any, start_time: float = 0.0) -> None:
        breaks = pieces.breakpoints - pieces.breakpoints[0]
        pieces = PolynomialPieces(breaks, pieces.coeffs)
        self.rests = _rests_at_ends(pieces)
        smoothness, *self._jump = _first_jump(pieces, ends=self.rests)
        ends = pieces.derivatives(breaks[[0]], 0)[0, 0], _end_values(pieces, pieces.num_pieces - 1, 0)[0]
        super().__init__(ends[0], ends[1], pieces, min(smoothness, _SMOOTH))
        self.kind, self.source, self.start_time = kind, source, float(start_time)

    def smoothness_advice(self, order: int) -> tuple[str, str]:
        """(why, what to do): why the object is only as smooth as it is (the first jump), and
        what would make it smooth to ``order`` (the smoothness a robot needs), for the
        smoothness error; ("", "") where nothing jumps."""
        (k, degree), (place, at) = (self.smoothness, self.position.degree), self._jump
        if not place:
            return "", ""
        if place == "interior":
            why = f"its {_derivative(k)} jumps at t = {self.start_time + at:.6g} s, where two pieces meet"
        else:
            value = self.derivatives(np.array([at]), k, side="right" if place == "start" else "left")[0, k]
            j = int(np.argmax(np.abs(value)))
            why = (f"{'it starts at rest' if place == 'start' else 'it comes to rest at its end'} (zero "
                   f"velocity at t = {self.start_time + at:.6g} s), but its {_derivative(k)} there is "
                   f"{value[j]:.4g} rad/s^{k} (joint {j + 1}), not zero against the rest "
                   f"{'before it' if place == 'start' else 'that follows'}")
        if self.kind == "pydrake BsplineTrajectory":
            spline = self.source.basis().order()
            why += (f"; a B-spline of order {spline} (degree {spline - 1}) is C^{spline - 2} at simple knots "
                    f"and rests at an end to derivative m where m + 1 control points there are equal")
            fix = (f"a B-spline of order >= {order + 1} whose first and last {order} control points "
                   f"are equal")
        else:
            why += (" (a cubic spline, as CubicWithContinuousSecondDerivatives makes, is C^2 and jumps "
                    "in jerk at its breaks)" if degree == 3 else f" (pieces of degree {degree})")
            fix = (f"pieces of degree >= {order} joined with {order - 1} continuous derivatives and "
                   f"derivatives 1..{order - 1} zero where it rests")
        return why, f"planner.retime(robot, trajectory) to retime it smoothed, or {fix}"

    def _describe(self) -> list[str]:
        return [self.kind, f"{self.position.num_pieces} pieces"] + ([] if self.rests else ["not at rest at its ends"])

    @property
    def default_tail(self) -> float:
        return super().default_tail if self.rests else 0.0

    def _rest_masks(self, t: np.ndarray, side: str) -> tuple[np.ndarray, np.ndarray]:
        if self.rests:
            return super()._rest_masks(t, side)
        none = np.zeros(t.shape, dtype=bool)
        return none, none

    def _evaluate(self, t: np.ndarray, order: int, side: str) -> np.ndarray:
        return self.position.derivatives(np.clip(t, 0.0, self.duration), order, side)


# ---------------------------------------------------------------------------------------
# pydrake


def _drake_pp(pp: Any) -> PolynomialPieces:
    times = np.asarray(pp.get_segment_times(), float)
    rows = pp.rows()
    degree = max(pp.getSegmentPolynomialDegree(i, r, 0) for i in range(len(times) - 1) for r in range(rows))
    coeffs = np.zeros((len(times) - 1, degree + 1, rows))
    for i in range(len(times) - 1):
        for r in range(rows):
            c = np.asarray(pp.getPolynomial(i, r, 0).GetCoefficients(), float).ravel()
            coeffs[i, :c.size, r] = c
    return PolynomialPieces(times, coeffs)


def _drake_bspline(traj: Any) -> PolynomialPieces:
    basis = traj.basis()
    knots = np.asarray(basis.knots(), float)
    degree = basis.order() - 1
    points = np.column_stack([np.asarray(c, float).ravel() for c in traj.control_points()]).T
    return bspline_pieces(knots, points, degree, traj.start_time(), traj.end_time())


def _drake_bezier(curve: Any) -> PolynomialPieces:
    """A pydrake BezierCurve (control points (N, d+1) on [t0, t1]) as one exact piece (scipy's
    Bernstein-to-power conversion)."""
    from scipy.interpolate import BPoly, PPoly

    points = np.asarray(curve.control_points(), float)                 # (N, d+1)
    span = [float(curve.start_time()), float(curve.end_time())]
    return _ppoly_pieces(PPoly.from_bernstein_basis(BPoly(points.T[:, None, :], span)))


def _drake_segments(traj: Any) -> PolynomialPieces:
    """A pydrake CompositeTrajectory (as GcsTrajectoryOptimization returns) of Bezier curves,
    B-splines or piecewise polynomials, its segments' pieces joined (degrees padded)."""
    parts = []
    for i in range(traj.get_number_of_segments()):
        segment = traj.segment(i)
        read = _exact_reader(segment)
        if read is None:
            raise InputError(f"a pydrake CompositeTrajectory segment of type {type(segment).__name__} "
                             f"is not read exactly (BezierCurve, BsplineTrajectory, PiecewisePolynomial are)")
        parts.append(read(segment))
    degree = max(part.degree for part in parts)
    coeffs = [np.pad(part.coeffs, ((0, 0), (0, degree - part.degree), (0, 0))) for part in parts]
    breaks = np.r_[parts[0].breakpoints[0], np.concatenate([part.breakpoints[1:] for part in parts])]
    return PolynomialPieces(breaks, np.concatenate(coeffs))


def bspline_pieces(knots: np.ndarray, coefficients: np.ndarray, degree: int, start: float,
                   end: float) -> PolynomialPieces:
    """The B-spline (knots, coefficients (n, N), degree) on [start, end] as exact pieces (one
    per knot interval)."""
    from scipy.interpolate import BSpline  # its 0.7 s import only where it is used

    spline = BSpline(knots, coefficients, degree, extrapolate=False)
    edges = np.unique(knots[(knots >= start) & (knots <= end)])
    edges = np.unique(np.r_[start, edges, end])
    fac = np.cumprod(np.r_[1.0, np.arange(1, degree + 1)])
    coeffs = np.stack([spline(edges[:-1], nu=i) / fac[i] for i in range(degree + 1)], axis=1)
    return PolynomialPieces(edges, coeffs)


class DrakeTrajectory(OwnSpan):
    """A pydrake ``Trajectory`` (N rows, 1 column) evaluated by ``EvalDerivative(t, k)`` per
    sample (module docstring); ``source`` the object, ``start_time`` [s] its own start. Not
    extrapolated: its check covers its own time span (``default_tail`` 0)."""

    def __init__(self, traj: Any, smoothness: int, kind: str) -> None:
        self.source, self.kind = traj, kind
        self.start_time = float(traj.start_time())
        duration = float(traj.end_time()) - self.start_time
        value = lambda t: np.asarray(traj.value(t), float).ravel()
        super().__init__(value(traj.start_time()), value(traj.end_time()), duration, smoothness)

    def _describe(self) -> list[str]:
        return [self.kind]

    def _evaluate(self, t: np.ndarray, order: int, side: str) -> np.ndarray:
        times = np.clip(t, 0.0, self.duration) + self.start_time
        out = np.empty((t.size, order + 1, self.num_joints))
        for i, ti in enumerate(times):
            for k in range(order + 1):
                out[i, k] = np.asarray(self.source.EvalDerivative(float(ti), k), float).ravel()
        return out


def _drake_smoothness(traj: Any) -> int:
    """PathParameterizedTrajectory: the less smooth of its parts; other: the highest derivative
    it evaluates (at most MAX_SMOOTHNESS)."""
    from pydrake.trajectories import PathParameterizedTrajectory

    if isinstance(traj, PathParameterizedTrajectory):
        return min(_drake_part_smoothness(traj.path()), _drake_part_smoothness(traj.time_scaling()))
    if not traj.has_derivative():
        return 0
    middle = 0.5 * (traj.start_time() + traj.end_time())
    for k in range(1, MAX_SMOOTHNESS + 1):
        try:
            traj.EvalDerivative(middle, k)
        except Exception:  # noqa: BLE001 -- whatever a Trajectory raises past its derivatives
            return k - 1
    return MAX_SMOOTHNESS


def _drake_part_smoothness(part: Any) -> int:
    read = _exact_reader(part)
    if read is not None:
        return min(pieces_smoothness(read(part), ends=False), MAX_SMOOTHNESS)
    return _drake_smoothness(part)


def _exact_reader(traj: Any) -> Any:
    """The reader of a pydrake trajectory whose pieces are read exactly, or None."""
    from pydrake import trajectories

    for name, read in (("PiecewisePolynomial", _drake_pp), ("BsplineTrajectory", _drake_bspline),
                       ("BezierCurve", _drake_bezier), ("CompositeTrajectory", _drake_segments)):
        if isinstance(traj, getattr(trajectories, name)):
            return read
    return None


def _from_drake(traj: Any) -> Trajectory:
    if traj.cols() != 1:
        raise InputError(f"a pydrake trajectory of joint positions must have one column (its rows "
                         f"are the joints), got {traj.rows()} x {traj.cols()}")
    name, read = type(traj).__name__, _exact_reader(traj)
    if read is None:
        return DrakeTrajectory(traj, _drake_smoothness(traj), f"pydrake {name}")
    if hasattr(traj, "get_number_of_segments") and traj.get_number_of_segments() == 0:
        raise InputError(f"the pydrake {name} is empty (no segments)")
    return ExternalPieces(read(traj), f"pydrake {name}", traj, traj.start_time())


# ---------------------------------------------------------------------------------------
# Ruckig and TOPP-RA


def _from_ruckig(traj: Any) -> Trajectory:
    from .ruckig_profile import jerk_profile
    from .smoothing import smooth_rest_to_rest

    if len(traj.intermediate_durations) > 1:
        raise InputError(f"a ruckig.Trajectory with {len(traj.intermediate_durations)} sections "
                         f"(waypoints) is not supported: give one section per trajectory")
    p0, v0, a0 = (np.asarray(x, float) for x in traj.at_time(0.0)[:3])
    position = smooth_rest_to_rest(jerk_profile(traj), [], [a0, v0, p0])
    end = position.derivatives([position.breakpoints[-1]], 0, side="left")[0, 0]
    goal = np.asarray(traj.at_time(traj.duration)[0], float)
    if np.max(np.abs(end - goal)) > 1e-9 * (1.0 + np.max(np.abs(goal - p0))):
        raise InputError(f"the ruckig.Trajectory reads back inconsistently: its jerk profile ends "
                         f"at {end}, at_time(duration) gives {goal}")
    return ExternalPieces(position, "ruckig.Trajectory", traj)


def _ppoly_pieces(spline: Any) -> PolynomialPieces:
    """A scipy CubicSpline / PPoly (x (P+1,), c (D+1, P, N) in descending powers) as pieces."""
    c = np.asarray(spline.c, float)
    c = c.reshape(c.shape[0], c.shape[1], -1)
    return PolynomialPieces(np.asarray(spline.x, float), np.moveaxis(c[::-1], 0, 1))


def _polynomial_path(path: Any) -> PolynomialPieces:
    """toppra's PolynomialPath: q(s) = sum_i coeff[:, i] s^i on its path interval."""
    from dynamics import taylor

    coeff = np.atleast_2d(np.asarray(path.coeff, float))        # (N, D+1)
    s0, s1 = (float(x) for x in np.asarray(path.path_interval, float))
    series = taylor.shift(coeff.T[:, None, :], np.array([s0]), coeff.shape[1] - 1)[:, 0]
    return PolynomialPieces([s0, s1], series[None])


def _toppra_path_pieces(path: Any) -> PolynomialPieces | None:
    if hasattr(path, "cspl"):
        return _ppoly_pieces(path.cspl)
    if hasattr(path, "coeff"):
        return _polynomial_path(path)
    return None


def _compose_const_accel(param: Any) -> PolynomialPieces:
    """ParametrizeConstAccel: q(s(t)), s(t) = s_i + sd_i tau + u_i tau^2 / 2 on [t_i, t_i+1],
    split where s(t) crosses a breakpoint of the path, composed exactly (degree 2 D)."""
    from dynamics import taylor

    # toppra (0.6, pinned in pyproject) keeps its constructor's arguments -- path, gridpoints,
    # velocities -- as _path, _ss, _velocities and has no public accessor for them; the times
    # and accelerations follow from them as its _process_parametrization computes them
    path = _toppra_path_pieces(param._path)
    if path is None:
        raise InputError(f"toppra ParametrizeConstAccel over a {type(param._path).__name__} path: "
                         f"only SplineInterpolator and PolynomialPath paths are read exactly")
    ss, sd = np.asarray(param._ss, float), np.asarray(param._velocities, float)
    ts = np.r_[0.0, np.cumsum(2.0 * np.diff(ss) / (sd[:-1] + sd[1:]))]
    us = 0.5 * np.diff(sd**2) / np.diff(ss)
    starts, s_coeffs = [], []
    for i in range(len(ts) - 1):
        cuts = [0.0]
        inside = path.breakpoints[(path.breakpoints > ss[i]) & (path.breakpoints < ss[i + 1])]
        for b in inside:  # solve s_i + sd_i tau + u_i tau^2 / 2 = b for tau in (0, dt)
            a, bb, c = 0.5 * us[i], sd[i], ss[i] - b
            tau = (-c / bb if abs(a) < 1e-300 else
                   (-bb + np.sqrt(max(bb * bb - 4 * a * c, 0.0))) / (2 * a))
            cuts.append(float(np.clip(tau, 0.0, ts[i + 1] - ts[i])))
        for tau in cuts:
            starts.append(ts[i] + tau)
            s_coeffs.append([ss[i] + sd[i] * tau + 0.5 * us[i] * tau * tau, sd[i] + us[i] * tau, 0.5 * us[i]])
    starts = np.r_[starts, ts[-1]]
    keep = np.r_[np.diff(starts) > 0, False]
    starts, s_coeffs = np.r_[starts[:-1][keep[:-1]], ts[-1]], np.asarray(s_coeffs)[keep[:-1]]
    order = 2 * path.degree
    mid = s_coeffs[:, 0] + 0.5 * np.diff(starts) * (s_coeffs[:, 1])  # inside the piece
    index = path.piece_index(mid)
    outer = np.moveaxis(taylor.shift(np.moveaxis(path.coeffs[index], 1, 0),
                                     s_coeffs[:, 0] - path.breakpoints[index], order), 0, 0)
    inner = np.zeros((order + 1, len(s_coeffs)))
    inner[:3] = s_coeffs.T
    q = taylor.compose(outer, inner)                               # (order+1, P, N)
    return PolynomialPieces(starts, np.moveaxis(q, 0, 1))


def _from_toppra(obj: Any) -> Trajectory:
    kind = f"toppra {type(obj).__name__}"
    if type(obj).__name__ == "ParametrizeConstAccel":
        return ExternalPieces(_compose_const_accel(obj), kind, obj)
    pieces = _toppra_path_pieces(obj)
    if pieces is None:
        raise InputError(f"{kind}: not a TOPP-RA output the toolkit reads (ParametrizeSpline, "
                         f"ParametrizeConstAccel, SplineInterpolator, PolynomialPath)")
    return ExternalPieces(pieces, kind, obj, float(pieces.breakpoints[0]))


# ---------------------------------------------------------------------------------------


def _module(obj: Any) -> str:
    return type(obj).__module__ or ""


def _is_drake(obj: Any) -> bool:
    """A pydrake Trajectory, also a Python subclass of one (pydrake loaded: it is imported)."""
    import sys

    if _module(obj).startswith("pydrake"):
        return True
    module = sys.modules.get("pydrake.trajectories")
    return module is not None and isinstance(obj, module.Trajectory)


def polynomial_pieces(trajectory: Any) -> PolynomialPieces | None:
    """The exact pieces of q(t) on [0, duration] of a toolkit trajectory (its
    ``exact_pieces()``: piecewise trajectories, sampled interpolants, time stretches of these),
    or None where it is not piecewise polynomial (a filtered step, a TOPP-RA composition)."""
    method = getattr(trajectory, "exact_pieces", None)
    return method() if method is not None else None


def as_trajectory(obj: Any, num_joints: int | None = None, *, robot_name: str = "the robot") -> Any:
    """``obj`` as a toolkit trajectory (module docstring): toolkit trajectories (and any object
    with ``duration``, ``num_joints`` and ``derivatives``) as they are; pydrake, Ruckig and
    TOPP-RA objects converted. With ``num_joints``, a size mismatch is an :class:`InputError`."""
    if all(hasattr(obj, a) for a in ("duration", "num_joints", "derivatives")):
        trajectory = obj
    elif getattr(obj, "offset", None) == 0 and hasattr(obj, "trajectory") and _is_drake(obj):
        trajectory = obj.trajectory  # the toolkit's own, through as_pydrake(): unwrapped
    elif _is_drake(obj):
        trajectory = _from_drake(obj)
    elif _module(obj).startswith("ruckig"):
        trajectory = _from_ruckig(obj)
    elif _module(obj).startswith("toppra"):
        trajectory = _from_toppra(obj)
    else:
        raise InputError(
            f"not a trajectory: {type(obj).__name__}; a trajectory must have duration, num_joints "
            f"and derivatives(t, order) (a planner.Trajectory), or be a pydrake Trajectory, a "
            f"ruckig.Trajectory or a TOPP-RA output such as ParametrizeSpline")
    if num_joints is not None and trajectory.num_joints != num_joints:
        what = getattr(trajectory, "kind", type(trajectory).__name__)
        raise InputError(f"the {what} has {trajectory.num_joints} rows (joints), {robot_name} has "
                         f"{num_joints} joints: its rows must be the robot's joints, in order")
    return trajectory
