"""Motor-side limit check of a trajectory with the elastic inverse dynamics.

For every joint i and quantity x the check measures the *utilisation*

    rho(t) = |x(t) - c| / h,

the distance from the centre c of the admissible range in units of its half width h
(c = 0, h = limit for the symmetric limits |tau| <= tau_max, |theta_dot| <= omega_max,
|u| <= u_max, |q - theta/N| <= delta_max; c, h from [joint_lower, joint_upper] for q).
A check passes when max_t rho <= 1 - margin (joint ranges are hard geometric limits and
take no margin). The maximum is found on a uniform grid of at least 1 kHz (MIN_RATE) and
then refined: the dynamics is re-evaluated on a fine local grid between the grid
neighbours of each candidate maximum, and the bracket around the best local sample is
narrowed 4-fold per level (zoom) until the samples around it differ by less than 1e-6.
The reported peak is always the largest *evaluated* sample and its time: never an
extrapolation (a parabola through samples overshoots where the signal has a kink).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol

import numpy as np

from ._checks import MAX_SAMPLES, InputError, margin_fraction, number, positive_number, require_robot  # noqa: F401 (re-exported)

import dynamics

# quantity -> (unit, label); the order is the order of the report
QUANTITIES: dict[str, tuple[str, str]] = {
    "motor_torque": ("Nm", "motor torque"),
    "motor_velocity": ("rad/s", "motor velocity"),
    "spring_torque": ("Nm", "spring torque"),
    "deflection": ("rad", "deflection"),
    "position": ("rad", "joint position"),
}
_LIMIT_ATTRIBUTE = {
    "motor_torque": "max_motor_torque",
    "motor_velocity": "max_motor_velocity",
    "spring_torque": "max_joint_torque",
    "deflection": "max_deflection",
}
_REFINE_POINTS = 21  # local samples per candidate peak, spanning +-1 grid step
_CANDIDATE_BAND = 0.05  # refine local maxima within 5 % of the sampled maximum ...
_MAX_CANDIDATES = 4  # ... at most this many per joint and quantity
_ZOOM_BAND = 0.02  # windows within 2 % of the best of their joint and quantity are zoomed
_ZOOM_OFFSETS = np.array([-3.0, -2.0, -1.0, 1.0, 2.0, 3.0]) / 4.0  # new samples per level,
                                     # in units of the current spacing h (then h /= 4)
_ZOOM_LEVELS = 12  # at most; the zoom stops earlier once ...
_ZOOM_SPREAD = 1e-6  # ... the samples within +-3h/4 of the best are this close to it
_PIECE_INTERVALS = 6  # a trajectory piece narrower than this many grid steps is sampled
                      # at this many equal intervals (features are about a piece wide)
_JUMP = 1e-9  # [s] a sample this long before a breakpoint gives the left-hand limit
_CHUNK = 10_000  # samples per inverse-dynamics call (bounds the working memory)
MIN_RATE = 1000.0  # [Hz] the check never samples coarser than this


class Trajectory(Protocol):
    duration: float
    num_joints: int

    def derivatives(self, t: np.ndarray, order: int) -> np.ndarray: ...


@dataclass(frozen=True)
class LimitCheck:
    """One joint and quantity: peak, its time [s], the limit, headroom and violations.

    ``peak`` is the signed value where the utilisation is largest; ``limit`` is the
    nominal magnitude (for positions: the bound on the side of the peak);
    ``margin_percent`` = 100 (1 - rho_peak) is the headroom to the nominal limit;
    ``violations`` are the intervals [t0, t1] where the allowed utilisation is exceeded.
    """

    joint: str
    quantity: str
    unit: str
    peak: float
    time: float
    limit: float
    margin_percent: float
    allowed_percent: float
    violations: list[tuple[float, float]]
    rigid_peak: float

    @property
    def utilization(self) -> float:
        """Peak utilisation relative to the allowed value (> 1: violated)."""
        return (100.0 - self.margin_percent) / self.allowed_percent

    @property
    def feasible(self) -> bool:
        return not self.violations

    def to_dict(self) -> dict[str, Any]:
        return {
            "joint": self.joint,
            "quantity": self.quantity,
            "unit": self.unit,
            "peak": self.peak,
            "time": self.time,
            "limit": self.limit,
            "margin_percent": self.margin_percent,
            "violations": [[t0, t1] for t0, t1 in self.violations],
            "rigid_peak": self.rigid_peak,
        }


@dataclass
class LimitReport:
    """Result of :func:`check_limits`; ``t``, ``elastic``, ``rigid`` hold the grid data."""

    robot: str
    joints: list[str]
    duration: float
    tail: float
    rate: float
    margin: float
    checks: list[LimitCheck]
    t: np.ndarray
    q: np.ndarray
    elastic: Any
    rigid: Any
    evaluations: int = 2
    samples: int = 0
    notes: list[str] = field(default_factory=list)

    @property
    def feasible(self) -> bool:
        return all(c.feasible for c in self.checks)

    @property
    def worst(self) -> LimitCheck:
        """The check with the largest utilisation relative to its allowed value."""
        return max(self.checks, key=lambda c: c.utilization)

    @property
    def violated(self) -> list[LimitCheck]:
        return [c for c in self.checks if not c.feasible]

    def check(self, joint: str, quantity: str) -> LimitCheck:
        for c in self.checks:
            if c.joint == joint and c.quantity == quantity:
                return c
        raise KeyError(f"no {quantity} check for joint {joint}")

    def to_dict(self) -> dict[str, Any]:
        return {
            "feasible": self.feasible,
            "robot": self.robot,
            "duration": self.duration,
            "tail": self.tail,
            "rate": self.rate,
            "margin": self.margin,
            "joints": list(self.joints),
            "checks": [c.to_dict() for c in self.checks],
            "notes": list(self.notes),
        }

    def summary(self) -> str:
        """One line: feasible, or the worst violation."""
        if self.feasible:
            w = self.worst
            return (f"FEASIBLE: smallest headroom {w.margin_percent:.1f} % "
                    f"({w.joint} {QUANTITIES[w.quantity][1]})")
        parts = [f"{c.joint} {QUANTITIES[c.quantity][1]} {100 - c.margin_percent:.1f} % of limit "
                 f"at {c.time:.4f} s" for c in self.violated]
        return f"VIOLATED ({len(parts)} of {len(self.checks)} checks): " + "; ".join(parts)

    def table(self) -> str:
        """Readable table: one row per joint and quantity."""
        head = (f"robot {self.robot}: trajectory {self.duration:.4g} s (+{self.tail:.3g} s tail), "
                f"grid {self.rate:.0f} Hz + peak refinement, margin {100 * self.margin:.3g} %"
                + (f" (violation: above {100 * (1 - self.margin):.3g} % of a motor/spring limit)"
                   if self.margin else ""))
        columns = ("joint", "quantity", "peak", "at [s]", "limit", "headroom", "rigid peak",
                   "violations")
        rows = [columns] + [
            (c.joint, QUANTITIES[c.quantity][1], f"{c.peak:.5g} {c.unit}", f"{c.time:.4f}",
             f"{c.limit:.5g}", f"{c.margin_percent:.1f} %", f"{c.rigid_peak:.5g}",
             _format_intervals(c.violations) if c.violations else "-")
            for c in self.checks]
        widths = [max(len(r[k]) for r in rows) for k in range(len(columns))]
        lines = ["  ".join(s.ljust(w) for s, w in zip(r, widths)).rstrip() for r in rows]
        lines.insert(1, "  ".join("-" * w for w in widths))
        return "\n".join([head, *self.notes, "", *lines, "", self.summary()])

    def __str__(self) -> str:
        return self.table()


def _format_intervals(intervals: list[tuple[float, float]], shown: int = 3) -> str:
    text = ", ".join(f"[{a:.4f}, {b:.4f}]" for a, b in intervals[:shown])
    return text + (f" +{len(intervals) - shown} more" if len(intervals) > shown else "")


# ---------------------------------------------------------------------------------------
# validation of the arguments (shared with planner.search)


def _require_trajectory(robot: Any, trajectory: Any) -> float:
    """Checks ``trajectory`` against ``robot``; returns its duration [s]."""
    if not all(hasattr(trajectory, a) for a in ("duration", "num_joints", "derivatives")):
        raise InputError(f"trajectory must have duration, num_joints and derivatives(t, order), "
                         f"got {trajectory!r}")
    if trajectory.num_joints != robot.num_joints:
        raise InputError(f"trajectory has {trajectory.num_joints} joints, "
                         f"robot {robot.name} has {robot.num_joints}")
    duration = number("trajectory.duration", trajectory.duration)
    if not (np.isfinite(duration) and duration >= 0):
        raise InputError(f"trajectory.duration must be finite and non-negative [s], got {duration}")
    smoothness = getattr(trajectory, "smoothness", None)
    if smoothness is not None and smoothness < robot.required_order:
        raise InputError(
            f"the trajectory has derivatives up to order {smoothness} only (C^{smoothness - 1}), "
            f"but robot {robot.name} needs derivatives up to order {robot.required_order} for its "
            f"motor torques: use a trajectory of smoothness >= {robot.required_order + 1}")
    return duration


# ---------------------------------------------------------------------------------------
# admissible ranges and signals


@dataclass(frozen=True)
class AdmissibleRange:
    """Admissible range of one quantity for all joints: centre c, half width h (N,)."""

    quantity: str
    centre: np.ndarray
    half: np.ndarray
    allowed: float  # allowed utilisation, 1 - margin (1 for positions)

    def utilization(self, x: np.ndarray) -> np.ndarray:
        return np.abs(x - self.centre) / self.half

    def limit(self, joint: int, value: float) -> float:
        if self.quantity == "position":
            return float(self.centre[joint] + np.copysign(self.half[joint], value - self.centre[joint]))
        return float(self.half[joint])


def admissible_ranges(robot: Any, margin: float = 0.0) -> list[AdmissibleRange]:
    """The ranges the check compares against; joints without a limit get h = inf."""
    margin = margin_fraction(margin)
    n = robot.num_joints
    ranges = []
    for quantity, attribute in _LIMIT_ATTRIBUTE.items():
        limit = np.asarray(getattr(robot, attribute), dtype=float).reshape(n)
        half = np.where(np.isfinite(limit) & (limit > 0), limit, np.inf)
        ranges.append(AdmissibleRange(quantity, np.zeros(n), half, 1.0 - margin))
    lower = np.asarray(robot.joint_lower, dtype=float).reshape(n)
    upper = np.asarray(robot.joint_upper, dtype=float).reshape(n)
    bounded = np.isfinite(lower) & np.isfinite(upper) & (upper > lower)
    centre = np.where(bounded, 0.5 * (lower + upper), 0.0)
    half = np.where(bounded, 0.5 * (upper - lower), np.inf)
    ranges.append(AdmissibleRange("position", centre, half, 1.0))
    return ranges


def _signals_of(result: Any, q: np.ndarray) -> dict[str, Any]:
    return {
        "motor_torque": np.asarray(result.tau),
        "motor_velocity": np.asarray(result.theta_dot),
        "spring_torque": np.asarray(result.u),
        "deflection": np.asarray(result.deflection),
        "position": q,
        "result": result,
    }


def signals(robot: Any, qd: np.ndarray, *, rigid: bool = False) -> dict[str, np.ndarray]:
    """Inverse dynamics of the samples qd (T, K+1, N) as {quantity: (T, N)}, plus the result."""
    return _signals_of(dynamics.inverse_dynamics(robot, qd, rigid=rigid), qd[:, 0, :])


def _evaluator(robot: Any, trajectory: Trajectory, rigid: bool) -> Callable[[np.ndarray], dict]:
    """t -> signals, evaluated in chunks of _CHUNK samples (bounded working memory)."""
    order = 2 if rigid else robot.required_order

    def evaluate(t: np.ndarray) -> dict:
        t = np.asarray(t, dtype=float)
        if len(t) <= _CHUNK:
            return signals(robot, trajectory.derivatives(t, order), rigid=rigid)
        parts, q = [], []
        for k in range(0, len(t), _CHUNK):
            qd = trajectory.derivatives(t[k:k + _CHUNK], order)
            parts.append(dynamics.inverse_dynamics(robot, qd, rigid=rigid))
            q.append(qd[:, 0, :])
        joined = {f.name: np.concatenate([getattr(p, f.name) for p in parts])
                  for f in dataclasses.fields(parts[0]) if f.name != "rigid"}
        return _signals_of(dataclasses.replace(parts[0], **joined), np.concatenate(q))

    return evaluate


# ---------------------------------------------------------------------------------------
# peaks and violation intervals


def _candidates(rho: np.ndarray) -> np.ndarray:
    """Grid indices of the local maxima of rho (T,) within the candidate band of the max."""
    padded = np.concatenate(([-np.inf], rho, [-np.inf]))
    local = (rho >= padded[:-2]) & (rho >= padded[2:])
    index = np.flatnonzero(local & (rho >= (1.0 - _CANDIDATE_BAND) * rho.max()))
    return index[np.argsort(rho[index])[::-1][:_MAX_CANDIDATES]]


def _window_values(local: dict, ranges: list[AdmissibleRange], w_range: np.ndarray,
                   w_joint: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Utilisation and value (W, P) of each window's own quantity and joint, from signals
    evaluated at the W x P times of the windows (row-major)."""
    w = len(w_range)
    rho, value = np.empty((w, 0)), np.empty((w, 0))
    for r_index, r in enumerate(ranges):
        mine = np.flatnonzero(w_range == r_index)
        if not mine.size:
            continue
        joint = w_joint[mine]
        x = local[r.quantity].reshape(w, -1, local[r.quantity].shape[-1])[mine, :, joint]
        if not rho.size:
            rho, value = np.empty((w, x.shape[1])), np.empty((w, x.shape[1]))
        value[mine] = x
        rho[mine] = np.abs(x - r.centre[joint, None]) / r.half[joint, None]
    return rho, value


def _refined_peaks(evaluate: Callable[[np.ndarray], dict], t: np.ndarray,
                   grid: dict[str, np.ndarray], ranges: list[AdmissibleRange]):
    """Refine every (quantity, joint) peak with batched local evaluations.

    Each candidate grid maximum k gets a window between its grid neighbours (not across a
    jump at a breakpoint), sampled at _REFINE_POINTS; the best windows are then zoomed:
    around the best sample b (spacing h), the samples b + h * _ZOOM_OFFSETS are evaluated,
    the best of all becomes b and h /= 4. Every reported value is an evaluated sample.
    Returns {(quantity, joint): (rho_peak, t_peak, value)} and the number of samples.
    """
    windows = []  # (quantity index, joint, grid index)
    for r_index, r in enumerate(ranges):
        rho = r.utilization(grid[r.quantity])
        for j in np.flatnonzero(np.isfinite(r.half)):
            windows += [(r_index, j, k) for k in _candidates(rho[:, j])]
    if not windows:
        return {}, 0
    w_range, w_joint, w_index = (np.array(a) for a in zip(*windows))
    lo = t[np.maximum(w_index - 1, 0)]  # the neighbouring grid points, but not across
    hi = t[np.minimum(w_index + 1, len(t) - 1)]  # a jump at a breakpoint (b - _JUMP, b)
    lo = np.where(t[w_index] - lo <= 2 * _JUMP, t[w_index], lo)
    hi = np.where(hi - t[w_index] <= 2 * _JUMP, t[w_index], hi)
    local_t = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, _REFINE_POINTS)
    rho, value = _window_values(evaluate(local_t.ravel()), ranges, w_range, w_joint)
    samples = local_t.size
    rows = np.arange(len(windows))
    k = rho.argmax(axis=1)
    best_rho, best_t, best_value = rho[rows, k], local_t[rows, k], value[rows, k]

    # zoom into the windows that can still decide the peak of their joint and quantity
    key = w_range * (w_joint.max() + 1) + w_joint
    top = np.full(key.max() + 1, -np.inf)
    np.maximum.at(top, key, best_rho)
    active = (best_rho >= (1.0 - _ZOOM_BAND) * top[key]) & (hi > lo)
    h = (hi - lo) / (_REFINE_POINTS - 1)
    for _ in range(_ZOOM_LEVELS):
        zoom = np.flatnonzero(active)
        if not zoom.size:
            break
        zt = np.clip(best_t[zoom, None] + h[zoom, None] * _ZOOM_OFFSETS, lo[zoom, None], hi[zoom, None])
        z_rho, z_value = _window_values(evaluate(zt.ravel()), ranges, w_range[zoom], w_joint[zoom])
        samples += zt.size
        m = z_rho.argmax(axis=1)
        z_rows = np.arange(len(zoom))
        spread = best_rho[zoom] - z_rho.min(axis=1)  # before the update: old best vs the new
        better = z_rho[z_rows, m] > best_rho[zoom]
        update = zoom[better]
        best_rho[update] = z_rho[z_rows, m][better]
        best_t[update] = zt[z_rows, m][better]
        best_value[update] = z_value[z_rows, m][better]
        h[zoom] /= 4.0
        active[zoom] = np.abs(spread) > _ZOOM_SPREAD * np.maximum(best_rho[zoom], 1e-300)

    peaks: dict[tuple[str, int], tuple[float, float, float]] = {}
    for w in range(len(windows)):
        key_w = (ranges[w_range[w]].quantity, int(w_joint[w]))
        if key_w not in peaks or best_rho[w] > peaks[key_w][0]:
            peaks[key_w] = (float(best_rho[w]), float(best_t[w]), float(best_value[w]))
    return peaks, samples


def _sampled_peak(t: np.ndarray, rho: np.ndarray, value: np.ndarray) -> tuple[float, float, float]:
    k = int(rho.argmax())
    return float(rho[k]), float(t[k]), float(value[k])


def violation_intervals(t: np.ndarray, rho: np.ndarray, allowed: float) -> list[tuple[float, float]]:
    """Intervals of t where rho > allowed; ends interpolated linearly between samples."""
    over = rho > allowed
    if not over.any():
        return []
    edges = np.diff(over.astype(int))
    starts = list(np.flatnonzero(edges == 1) + 1)
    ends = list(np.flatnonzero(edges == -1))
    if over[0]:
        starts.insert(0, 0)
    if over[-1]:
        ends.append(len(t) - 1)

    def crossing(k0: int, k1: int) -> float:  # rho crosses `allowed` between samples k0, k1
        return float(t[k0] + (allowed - rho[k0]) / (rho[k1] - rho[k0]) * (t[k1] - t[k0]))

    return [(crossing(a - 1, a) if a > 0 else float(t[0]),
             crossing(b, b + 1) if b < len(t) - 1 else float(t[-1]))
            for a, b in zip(starts, ends)]


# ---------------------------------------------------------------------------------------


def default_tail(trajectory: Trajectory) -> float:
    """Time evaluated after the end [s]: 20 % of the duration, unless the trajectory
    declares its own ``default_tail`` (sampled data: 0, it must not be extrapolated)."""
    tail = getattr(trajectory, "default_tail", None)
    return 0.2 * float(trajectory.duration) if tail is None else float(tail)


def _refuse_large(samples: float, duration: float, rate: float, name: str) -> None:
    if samples > MAX_SAMPLES:
        raise InputError(
            f"{name}={rate:g} Hz over {duration:g} s would take {samples:.3g} samples, more than "
            f"the {MAX_SAMPLES:,} allowed: use a lower {name} (at most "
            f"{MAX_SAMPLES / max(duration, 1e-300):.4g} Hz here) or a shorter trajectory")


def time_grid(duration: float, rate: float, *, name: str = "rate") -> np.ndarray:
    """Uniform grid on [0, duration] with at most 1/rate spacing [s] (at most MAX_SAMPLES)."""
    rate = positive_number(name, rate, "Hz")
    if not (np.isfinite(duration) and duration >= 0):
        raise InputError(f"duration must be finite and non-negative, got {duration}")
    _refuse_large(duration * rate + 1, duration, rate, name)
    return np.linspace(0.0, duration, max(int(np.ceil(duration * rate - 1e-9)) + 1, 3))


def _grid(robot: Any, trajectory: Trajectory, end: float, rate: float) -> tuple[np.ndarray, list[str]]:
    """The uniform grid joined by the trajectory's breakpoints and, in pieces narrower than
    _PIECE_INTERVALS grid steps, by equally spaced interior points.

    A trajectory only C^(K-1) for the K = robot.required_order derivatives the dynamics
    needs has motor torques that jump at its breakpoints b: then b - _JUMP is sampled too.
    """
    t = time_grid(end, rate)
    breaks = np.asarray(getattr(trajectory, "breakpoints", []), dtype=float)
    breaks = np.unique(np.clip(breaks, 0.0, end))
    if breaks.size < 2:
        return t, []
    width = np.diff(breaks)
    narrow = width * rate < _PIECE_INTERVALS
    fractions = np.arange(1, _PIECE_INTERVALS) / _PIECE_INTERVALS
    interior = (breaks[:-1][narrow, None] + width[narrow, None] * fractions).ravel()
    notes = []
    if getattr(trajectory, "smoothness", np.inf) <= robot.required_order:
        notes.append(f"the trajectory is only C^{trajectory.smoothness - 1}; robot {robot.name} "
                     f"needs derivatives up to order {robot.required_order}: motor torques jump "
                     f"at its {breaks.size} breakpoints (both sides checked)")
        breaks = np.union1d(breaks, breaks[breaks > 0] - _JUMP)
    if len(t) + len(breaks) + len(interior) > MAX_SAMPLES:
        raise InputError(f"the trajectory has {breaks.size} breakpoints: with the {len(t)}-sample "
                         f"grid that is more than the {MAX_SAMPLES:,} samples the check allows")
    return np.union1d(np.union1d(t, breaks), interior), notes


def check_limits(robot: Any, trajectory: Trajectory, *, margin: float = 0.0,
                 rate: float = 1000.0, tail: float | None = None,
                 refine: bool = True) -> LimitReport:
    """Check the motor, spring and joint limits of ``robot`` along ``trajectory``.

    The elastic inverse dynamics is evaluated on a uniform grid over [0, duration + tail]
    (tail [s], default :func:`default_tail`), joined by the trajectory's ``breakpoints``
    if it has any, and refined locally around every peak; the rigid model (theta = N q) is
    evaluated beside it. ``rate`` [Hz] is the grid's rate, but never below MIN_RATE
    (1 kHz): a lower ``rate`` (e.g. an export rate) is raised to 1 kHz for the check, and
    the report says so (``report.rate`` is the rate used). A grid of more than
    MAX_SAMPLES samples is refused. ``margin`` is a fraction: 0.1 allows 90 % of each
    motor/spring limit.
    """
    require_robot(robot)
    _require_trajectory(robot, trajectory)
    margin = margin_fraction(margin)
    rate = positive_number("rate", rate, "Hz")
    if tail is not None:
        tail = number("tail", tail)
        if not (np.isfinite(tail) and tail >= 0):
            raise InputError(f"tail must be a finite non-negative time [s], got {tail!r}")
    notes = []
    if rate < MIN_RATE:
        notes.append(f"check grid {MIN_RATE:g} Hz (the {rate:g} Hz asked for is below the "
                     f"{MIN_RATE:g} Hz the check never goes under)")
        rate = MIN_RATE
    report = _check(robot, trajectory, margin, rate, tail, bool(refine))
    report.notes[:0] = notes
    return report


def _check(robot: Any, trajectory: Trajectory, margin: float, rate: float,
           tail: float | None, refine: bool) -> LimitReport:
    """check_limits on validated arguments, at any grid ``rate`` (also below MIN_RATE)."""
    ranges = admissible_ranges(robot, margin)
    tail = default_tail(trajectory) if tail is None else float(tail)
    t, notes = _grid(robot, trajectory, float(trajectory.duration) + tail, rate)
    elastic_eval = _evaluator(robot, trajectory, rigid=False)
    rigid_eval = _evaluator(robot, trajectory, rigid=True)
    elastic, rigid = elastic_eval(t), rigid_eval(t)
    samples = len(t)
    if refine:
        peaks, extra = _refined_peaks(elastic_eval, t, elastic, ranges)
        rigid_peaks, _ = _refined_peaks(rigid_eval, t, rigid, ranges)
        samples += extra
    else:
        peaks = rigid_peaks = {}

    checks = []
    for r in ranges:
        rho, rho_rigid = r.utilization(elastic[r.quantity]), r.utilization(rigid[r.quantity])
        for j in np.flatnonzero(np.isfinite(r.half)):
            sampled = _sampled_peak(t, rho[:, j], elastic[r.quantity][:, j])
            peak_rho, peak_t, peak = max(peaks.get((r.quantity, j), sampled), sampled)
            sampled = _sampled_peak(t, rho_rigid[:, j], rigid[r.quantity][:, j])
            _, _, rigid_peak = max(rigid_peaks.get((r.quantity, j), sampled), sampled)
            violations = violation_intervals(t, rho[:, j], r.allowed)
            if peak_rho > r.allowed and not violations:  # only the refined peak is over
                violations = [(peak_t, peak_t)]
            checks.append(LimitCheck(
                joint=robot.joint_names[j], quantity=r.quantity, unit=QUANTITIES[r.quantity][0],
                peak=peak, time=peak_t, limit=r.limit(j, peak),
                margin_percent=100.0 * (1.0 - peak_rho), allowed_percent=100.0 * r.allowed,
                violations=violations, rigid_peak=rigid_peak))
    return LimitReport(
        robot=robot.name, joints=list(robot.joint_names), duration=float(trajectory.duration),
        tail=tail, rate=float(rate), margin=float(margin), checks=checks, t=t,
        q=elastic["position"], elastic=elastic["result"], rigid=rigid["result"],
        evaluations=2 if refine else 1, samples=samples, notes=notes)
