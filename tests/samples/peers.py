"""Other planners' motions with the jumps their own objects show, and logs of them carrying the
defects real logs carry (the noise model of planner.samples.noise: quantization, float32, time
stamp jitter), for the tests of planner.samples and of the log check.

The true jumps are read off the peers' own objects: their pieces where they expose them
(TOPP-RA's ``cspl``, Ruckig's profiles, scipy's splines), else the derivatives they evaluate,
densely (TOPP-RA's constant-acceleration segments)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class TrueJump:
    order: int
    time: float
    joint: int
    size: float


@dataclass
class Peer:
    """A motion: ``name``, ``duration`` [s], ``evaluate(t, k)`` (T, N) its k-th derivative
    (k <= ``orders``), ``jumps`` its true jumps."""

    name: str
    duration: float
    evaluate: Callable[[np.ndarray, int], np.ndarray]
    orders: int
    jumps: list[TrueJump]

    def columns(self, t: np.ndarray, velocities: bool = False) -> list[np.ndarray]:
        return [self.evaluate(t, k) for k in range(2 if velocities else 1)]


def dense_jumps(peer_eval, duration: float, orders: int, step: float = 2e-5) -> list[TrueJump]:
    """The jumps of orders 0..``orders`` that dense evaluation shows: where a derivative changes
    over ``step`` by more than 20 times its median change (and 1e-6 of its peak), at the middle
    of that step, by the change."""
    t = np.arange(step, duration - step, step)
    out: list[TrueJump] = []
    for k in range(orders + 1):
        values = np.asarray(peer_eval(t, k))
        change = np.diff(values, axis=0)
        peak = np.abs(values).max(axis=0) + 1e-300
        for j in range(values.shape[1]):
            median = np.median(np.abs(change[:, j])) + 1e-300
            for i in np.flatnonzero(np.abs(change[:, j]) > 20 * median + 1e-6 * peak[j]):
                out.append(TrueJump(k, float(0.5 * (t[i] + t[i + 1])), j, float(change[i, j])))
    return out


WAYPOINTS = np.array([[0.0, 0.0, 0.0], [0.5, -0.3, 0.4], [1.0, -0.5, 0.6], [0.6, 0.1, 0.9]])


def toppra_motion(parametrizer: str) -> Peer:
    """TOPP-RA's time-optimal parametrization of a spline path through WAYPOINTS (velocity and
    acceleration limits): ``ParametrizeConstAccel`` (q'' jumps at every grid point) or
    ``ParametrizeSpline`` (a cubic spline in t: q''' jumps at its knots)."""
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    ta.setup_logging("WARNING")
    n = WAYPOINTS.shape[1]
    path = ta.SplineInterpolator(np.linspace(0, 1, len(WAYPOINTS)), WAYPOINTS)
    limits = [constraint.JointVelocityConstraint(np.array([[-1.0, 1.0]] * n)),
              constraint.JointAccelerationConstraint(np.array([[-2.0, 2.0]] * n))]
    trajectory = algo.TOPPRA(limits, path, parametrizer=parametrizer).compute_trajectory()
    duration = float(trajectory.duration)
    evaluate = lambda t, k: np.asarray(trajectory(np.clip(t, 0, duration), k))  # noqa: E731
    if parametrizer == "ParametrizeSpline":
        c, x = trajectory.cspl.c, trajectory.cspl.x
        jumps = [TrueJump(3, float(x[i]), j, float(6.0 * (c[0, i, j] - c[0, i - 1, j])))
                 for i in range(1, len(x) - 1) for j in range(n)]
    else:
        jumps = dense_jumps(evaluate, duration, 2)
    return Peer(f"toppra {parametrizer}", duration, evaluate, 2, jumps)


def ruckig_motion(goal=(0.8, -0.6, 0.7), jerk: float = 20.0) -> Peer:
    """A Ruckig rest-to-rest move (jerk-limited: jerk steps of up to 2 ``jerk``); the true
    jumps from its profiles (phase durations and jerks per degree of freedom)."""
    from ruckig import InputParameter, Ruckig, Trajectory

    n = len(goal)
    inp = InputParameter(n)
    inp.current_position, inp.target_position = [0.0] * n, list(goal)
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [1.0] * n, [3.0] * n, [jerk] * n
    trajectory = Trajectory(n)
    Ruckig(n).calculate(inp, trajectory)
    duration = float(trajectory.duration)

    def evaluate(t, k):
        return np.array([trajectory.at_time(float(np.clip(x, 0, duration)))[k] for x in t])

    jumps = []
    for j in range(n):
        profile = trajectory.profiles[0][j]
        start = float(profile.brake.duration) if profile.brake is not None else 0.0
        times = np.r_[start, start + np.cumsum(profile.t)]
        jerks = np.r_[0.0, profile.j, 0.0]
        for i, when in enumerate(times):
            if abs(jerks[i + 1] - jerks[i]) > 1e-9 and 0.0 < when < duration:
                jumps.append(TrueJump(3, float(when), j, float(jerks[i + 1] - jerks[i])))
    return Peer("ruckig", duration, evaluate, 2, jumps)


def scipy_spline(degree: int, duration: float = 2.0) -> Peer:
    """A scipy spline of ``degree`` (3: CubicSpline, clamped, C^2; 5: make_interp_spline at
    rest at both ends, C^4) through WAYPOINTS: its derivative ``degree`` jumps at its knots."""
    from scipy.interpolate import CubicSpline, make_interp_spline

    x = np.linspace(0.0, duration, len(WAYPOINTS))
    if degree == 3:
        spline = CubicSpline(x, WAYPOINTS, bc_type="clamped")
    else:
        ends = [(1, np.zeros(3)), (2, np.zeros(3))]
        spline = make_interp_spline(x, WAYPOINTS, k=degree, bc_type=(ends, ends))
    evaluate = lambda t, k: spline(np.clip(t, 0, duration), k)  # noqa: E731
    jumps = []
    for xi in x[1:-1]:
        size = spline(xi + 1e-12, degree) - spline(xi - 1e-12, degree)
        jumps += [TrueJump(degree, float(xi), j, float(size[j])) for j in range(3)]
    return Peer(f"scipy spline of degree {degree}", duration, evaluate, degree, jumps)


def write_log(path, times: np.ndarray, columns: list[np.ndarray], digits: int = 9,
              names=("j1", "j2", "j3"), time_format: str = "{:.9f}") -> None:
    """CSV: the stamps ``times``, then q (and q_dot ...) of every joint at ``digits`` digits."""
    prefixes = ["q", "q_dot", "q_ddot"][:len(columns)]
    header = ["t"] + [f"{p}_{n}" for p in prefixes for n in names]
    data = np.hstack(columns)
    with open(path, "w") as f:
        f.write(",".join(header) + "\n")
        for ti, row in zip(times, data):
            f.write(time_format.format(ti) + "," + ",".join(f"{x:.{digits}g}" for x in row) + "\n")


def matches(found, truth: list[TrueJump], step: float, tolerance: float = 0.1) -> bool:
    """A reported jump is a true one: same joint and order, within two samples, size within
    ``tolerance``."""
    return any(t.joint == found.joint and t.order == found.order and abs(t.time - found.time) <= 2 * step
               and abs(found.size - t.size) <= tolerance * abs(t.size) for t in truth)
