"""Motor-side limit check of a trajectory with the elastic inverse dynamics.

For every joint i and quantity x the check measures the *utilisation*

    rho(t) = |x(t) - c| / h,

the distance from the centre c of the admissible range in units of its half width h
(c = 0, h = limit for the symmetric limits |tau| <= tau_max, |theta_dot| <= omega_max,
|u| <= u_max, |q - theta/N| <= delta_max; c, h from [joint_lower, joint_upper] for q).
A check passes when max_t rho <= 1 - margin (joint ranges are hard geometric limits and
take no margin). The maximum is found on a uniform grid (default 1 kHz) and then refined:
the dynamics is re-evaluated on a fine local grid between the grid neighbours of each
candidate maximum and a parabola through the best three local samples gives the peak.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Protocol

import numpy as np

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
_PIECE_INTERVALS = 6  # a trajectory piece narrower than this many grid steps is sampled
                      # at this many equal intervals (features are about a piece wide)
_JUMP = 1e-9  # [s] a sample this long before a breakpoint gives the left-hand limit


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

    def value(self, joint: int, rho: float, sign: float) -> float:
        """The signed value that has utilisation rho on the side ``sign``."""
        return float(self.centre[joint] + np.copysign(rho * self.half[joint], sign))


def admissible_ranges(robot: Any, margin: float = 0.0) -> list[AdmissibleRange]:
    """The ranges the check compares against; joints without a limit get h = inf."""
    if not 0.0 <= margin < 1.0:
        raise ValueError(f"margin must be a fraction in [0, 1), got {margin}")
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


def signals(robot: Any, qd: np.ndarray, *, rigid: bool = False) -> dict[str, np.ndarray]:
    """Inverse dynamics of the samples qd (T, K+1, N) as {quantity: (T, N)}, plus the result."""
    result = dynamics.inverse_dynamics(robot, qd, rigid=rigid)
    return {
        "motor_torque": np.asarray(result.tau),
        "motor_velocity": np.asarray(result.theta_dot),
        "spring_torque": np.asarray(result.u),
        "deflection": np.asarray(result.deflection),
        "position": qd[:, 0, :],
        "result": result,
    }


def _evaluator(robot: Any, trajectory: Trajectory, rigid: bool) -> Callable[[np.ndarray], dict]:
    order = 2 if rigid else robot.required_order
    return lambda t: signals(robot, trajectory.derivatives(t, order), rigid=rigid)


# ---------------------------------------------------------------------------------------
# peaks and violation intervals


def _candidates(rho: np.ndarray) -> np.ndarray:
    """Grid indices of the local maxima of rho (T,) within the candidate band of the max."""
    padded = np.concatenate(([-np.inf], rho, [-np.inf]))
    local = (rho >= padded[:-2]) & (rho >= padded[2:])
    index = np.flatnonzero(local & (rho >= (1.0 - _CANDIDATE_BAND) * rho.max()))
    return index[np.argsort(rho[index])[::-1][:_MAX_CANDIDATES]]


def _parabolic_peak(y: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Vertex of the parabola through each row's maximum and its neighbours.

    y, t: (W, P) samples on uniform local grids; returns peak value and time (W,).
    """
    rows = np.arange(len(y))
    k = np.clip(y.argmax(axis=1), 1, y.shape[1] - 2)
    y0, ym, yp = y[rows, k], y[rows, k - 1], y[rows, k + 1]
    curvature = ym - 2.0 * y0 + yp
    concave = curvature < 0
    offset = np.where(concave, 0.5 * (ym - yp) / np.where(concave, curvature, -1.0), 0.0)
    offset = np.clip(offset, -1.0, 1.0)
    vertex = y0 - 0.25 * (ym - yp) * offset
    step = t[:, 1] - t[:, 0]
    best = y.argmax(axis=1)
    # keep the sampled maximum if it lies on the window edge (peak at the trajectory ends)
    on_edge = (best == 0) | (best == y.shape[1] - 1)
    value = np.where(on_edge, y[rows, best], np.maximum(vertex, y0))
    time = np.where(on_edge, t[rows, best], t[rows, k] + offset * step)
    return value, time


def _refined_peaks(evaluate: Callable[[np.ndarray], dict], t: np.ndarray,
                   grid: dict[str, np.ndarray], ranges: list[AdmissibleRange]):
    """Refine every (quantity, joint) peak with one batched local evaluation.

    Returns {(quantity, joint): (rho_peak, t_peak, signed_value)} and the number of
    locally evaluated samples.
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
    local = evaluate(local_t.ravel())
    peaks: dict[tuple[str, int], tuple[float, float, float]] = {}
    for r_index, r in enumerate(ranges):
        mine = np.flatnonzero(w_range == r_index)
        if not len(mine):
            continue
        joint = w_joint[mine]
        x = local[r.quantity].reshape(len(windows), _REFINE_POINTS, -1)[mine, :, joint]
        centre = r.centre[joint, None]
        rho = np.abs(x - centre) / r.half[joint, None]
        value, time = _parabolic_peak(rho, local_t[mine])
        sign = x[np.arange(len(mine)), rho.argmax(axis=1)] - centre[:, 0]
        for m, v, tp, s in zip(mine, value, time, sign):
            key = (r.quantity, int(w_joint[m]))
            if key not in peaks or v > peaks[key][0]:
                peaks[key] = (float(v), float(tp), float(s))
    return peaks, local_t.size


def _sampled_peak(t: np.ndarray, rho: np.ndarray, offset: np.ndarray) -> tuple[float, float, float]:
    k = int(rho.argmax())
    return float(rho[k]), float(t[k]), float(offset[k])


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


def time_grid(duration: float, rate: float) -> np.ndarray:
    """Uniform grid on [0, duration] with at most 1/rate spacing [s]."""
    if not (np.isfinite(rate) and rate > 0):
        raise ValueError(f"sampling rate must be positive, got {rate}")
    if not (np.isfinite(duration) and duration >= 0):
        raise ValueError(f"duration must be finite and non-negative, got {duration}")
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
    return np.union1d(np.union1d(t, breaks), interior), notes


def check_limits(robot: Any, trajectory: Trajectory, *, margin: float = 0.0,
                 rate: float = 1000.0, tail: float | None = None,
                 refine: bool = True) -> LimitReport:
    """Check the motor, spring and joint limits of ``robot`` along ``trajectory``.

    The elastic inverse dynamics is evaluated on a grid of ``rate`` [Hz] over
    [0, duration + tail] (tail [s], default :func:`default_tail`), joined by the
    trajectory's ``breakpoints`` if it has any, and refined locally around every peak; the rigid model (theta = N q) is evaluated beside it.
    ``margin`` is a fraction: 0.1 allows 90 % of each motor/spring limit.
    """
    if trajectory.num_joints != robot.num_joints:
        raise ValueError(f"trajectory has {trajectory.num_joints} joints, "
                         f"robot {robot.name} has {robot.num_joints}")
    ranges = admissible_ranges(robot, margin)
    tail = default_tail(trajectory) if tail is None else float(tail)
    if tail < 0:
        raise ValueError(f"tail must be non-negative, got {tail}")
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
            sampled = _sampled_peak(t, rho[:, j], elastic[r.quantity][:, j] - r.centre[j])
            peak_rho, peak_t, sign = max(peaks.get((r.quantity, j), sampled), sampled)
            sampled = _sampled_peak(t, rho_rigid[:, j], rigid[r.quantity][:, j] - r.centre[j])
            rigid_rho, _, rigid_sign = max(rigid_peaks.get((r.quantity, j), sampled), sampled)
            violations = violation_intervals(t, rho[:, j], r.allowed)
            if peak_rho > r.allowed and not violations:  # only the refined peak is over
                violations = [(peak_t, peak_t)]
            peak = r.value(j, peak_rho, sign)
            checks.append(LimitCheck(
                joint=robot.joint_names[j], quantity=r.quantity, unit=QUANTITIES[r.quantity][0],
                peak=peak, time=peak_t, limit=r.limit(j, peak),
                margin_percent=100.0 * (1.0 - peak_rho), allowed_percent=100.0 * r.allowed,
                violations=violations, rigid_peak=r.value(j, rigid_rho, rigid_sign)))
    return LimitReport(
        robot=robot.name, joints=list(robot.joint_names), duration=float(trajectory.duration),
        tail=tail, rate=float(rate), margin=float(margin), checks=checks, t=t,
        q=elastic["position"], elastic=elastic["result"], rigid=rigid["result"],
        evaluations=2 if refine else 1, samples=samples, notes=notes)
