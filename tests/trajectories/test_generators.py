"""The generators one by one: the filtered step against scipy and exact rationals, Ruckig
against its own samples and a B-spline convolution, TOPP-RA on its path and within its limits."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
import scipy.signal
from scipy.interpolate import BSpline
from scipy.optimize import brentq

import planner
from planner.trajectories.filtered_step import step_response

from .shared import WAYPOINTS, DiagonalRobot, scales


def test_top_order_of_filtered_step_jumps_at_start(step):
    n, w = step.order, step.bandwidth
    right = step.derivatives(0.0, n)
    left = step.derivatives(0.0, n, side="left")
    assert np.all(left[1:] == 0)
    assert np.allclose(right[n], 2.0 * w ** n, rtol=1e-12)


# ------------------------------------------------------------- filtered step

def test_filtered_step_rests_until_order_n(step):
    d = step.derivatives(0.0, step.order)
    assert np.all(d[0] == 0)
    assert np.all(d[1:step.order] == 0)
    assert step.smoothness == 16


def test_filtered_step_matches_scipy_simulation(step):
    """Cascade of n first-order lags w/(s+w), simulated by scipy.signal.lsim."""
    n, w = step.order, step.bandwidth
    A = -w * np.eye(n) + w * np.eye(n, k=-1)
    B = np.zeros((n, 1))
    B[0, 0] = w
    C = np.zeros((2, n))
    C[0, -1] = 1.0                        # y
    C[1, -2:] = [w, -w]                   # y' = w (x_{n-1} - x_n)
    t = np.linspace(0, 1.5 * step.duration, 1501)
    _, y, _ = scipy.signal.lsim((A, B, C, np.zeros((2, 1))), np.ones_like(t), t)
    d = step.derivatives(t, 1)
    assert np.max(np.abs(d[:, 0, 0] - 2.0 * y[:, 0])) < 1e-9
    assert np.max(np.abs(d[:, 1, 0] - 2.0 * y[:, 1])) < 1e-9 * w


def test_filtered_step_monotone_and_settled(step):
    t = np.linspace(0, 3 * step.duration, 20001)
    d = step.derivatives(t, 1)
    assert np.all(np.diff(d[:, 0], axis=0) >= 0) and np.all(d[:, 1] >= 0)
    # independent settling error: Poisson tail e^{-x} sum_{k<n} x^k/k!
    x = step.bandwidth * step.duration
    residual = math.exp(-x) * sum(x ** k / math.factorial(k) for k in range(step.order))
    assert residual == pytest.approx(1e-6, rel=1e-9)
    gap = np.abs(step.derivatives(step.duration, 0)[0] - step.q_goal)
    assert np.all(gap <= 1e-6 * 2.0 * (1 + 1e-9)) and np.all(gap > 0.99e-6 * 2.0)
    late = np.abs(step.derivatives(np.linspace(step.duration, 4 * step.duration, 50), 0)[:, 0]
                  - step.q_goal)
    assert np.all(late <= 1e-6 * 2.0 * (1 + 1e-9))


def test_filtered_step_bandwidth_form():
    traj = planner.filtered_step([0.0, 1.0], [1.0, -1.0], order=4, bandwidth=10.0)
    x = 10.0 * traj.duration
    assert math.exp(-x) * sum(x ** k / math.factorial(k) for k in range(4)) == pytest.approx(1e-6)
    # closed form of (10/(s+10))^4: y = 1 - e^{-x}(1 + x + x^2/2 + x^3/6), x = 10 t
    t = 0.37
    x = 10 * t
    y = 1 - math.exp(-x) * (1 + x + x ** 2 / 2 + x ** 3 / 6)
    assert traj.derivatives(t, 0)[0] == pytest.approx([y, 1 - 2 * y], rel=1e-13)


def exact_step_derivative(n, m, x):
    """y^(m) of (1/(s+1))^n at x via Leibniz, exact rationals (then one exp)."""
    j, xf = m - 1, Fraction(x)
    total = sum(Fraction((-1) ** (j - i) * math.comb(j, i)) * xf ** (n - 1 - i)
                / math.factorial(n - 1 - i) for i in range(min(j, n - 1) + 1))
    return float(total) * math.exp(-x)


@pytest.mark.parametrize("n", [1, 3, 16, 30])
def test_step_derivatives_accurate_to_order_26(n):
    x = np.array([0.0, 0.01, 0.5, 2.0, n / 2, n, n + 3 * math.sqrt(n), 2 * n + 10])
    y = step_response(x, n, 26, 1.0)
    for m in range(1, 27):
        reference = np.array([exact_step_derivative(n, m, xi) for xi in x])
        scale = np.max(np.abs(reference)) + 1e-300
        assert np.max(np.abs(y[:, m] - reference)) < 1e-12 * scale, (n, m)


# ---------------------------------------------------------------------- Ruckig

def ruckig_samples(solution, t):
    p, v, a = zip(*(solution.at_time(float(ti))[:3] for ti in t))
    return np.array(p), np.array(v), np.array(a)


def test_profile_matches_ruckig(lbr2):
    # second case: drivetrain-derived limits where some joints' phases end 1 ulp after the
    # trajectory's duration (once lost the last phase)
    late = planner.ruckig_trajectory(
        np.zeros(7), np.full(7, 2.0), [4.6875] * 4 + [8.0, 9.0, 9.0],
        [55.344592137471885, 32.402935342375436, 65.7004972673783, 64.48528337932103,
         193.20695004202187, 220.26825608137497, 231.92631369690545],
        [2911.3725910901217, 1392.9653314649602, 4640.970016504793, 4373.747630477917,
         22000.672984294415, 30528.436550139253, 23122.5988751121], smoothness=11)
    for traj in (lbr2, late):
        t = np.linspace(0, traj.profile_duration, 1001)
        p, v, a = ruckig_samples(traj.ruckig, t)
        d = traj.profile.derivatives(t, 2)
        scale = np.abs(a).max()
        assert np.max(np.abs(d[:, 0] - p)) < 1e-12
        assert np.max(np.abs(d[:, 1] - v)) < 1e-13 * scale
        assert np.max(np.abs(d[:, 2] - a)) < 1e-12 * scale


@pytest.mark.parametrize("kind", ["lbr2", "arm12"])
def test_smoothing_does_not_raise_peaks(kind, request):
    traj = request.getfixturevalue(kind)
    solution = traj.ruckig
    t = np.linspace(0, solution.duration, 4001)
    p, v, a = ruckig_samples(solution, t)
    jerk = np.array([max([abs(j) for j, dt in zip(prof.j, prof.t) if dt > 0] or [0.0])
                     for prof in solution.profiles[0]])
    ts = np.union1d(np.linspace(0, traj.duration, 40001), traj.breakpoints)
    d = traj.derivatives(ts, 3)
    peak = np.abs(d).max(axis=0)
    rounding = 1e-11          # 23 cascaded exact convolutions in floating point
    assert np.all(peak[1] <= np.abs(v).max(axis=0) * (1 + rounding) + 1e-15)
    assert np.all(peak[2] <= np.abs(a).max(axis=0) * (1 + rounding) + 1e-15)
    assert np.all(peak[3] <= jerk * (1 + rounding) + 1e-15)
    assert np.all(peak[3] <= traj.max_jerk * (1 + rounding))
    # and the position never leaves the Ruckig range (convex averaging)
    assert np.all(d[:, 0] >= p.min(axis=0) - 1e-12) and np.all(d[:, 0] <= p.max(axis=0) + 1e-12)


@pytest.mark.parametrize("kind", ["lbr2", "arm12"])
def test_exact_rest_at_start_and_goal(kind, request):
    traj = request.getfixturevalue(kind)
    r = traj.smoothness
    start = traj.derivatives(0.0, r - 1)
    end = traj.derivatives(traj.duration, r - 1, side="left")
    scale = scales(traj, r - 1)
    assert np.array_equal(start[0], traj.q_start)
    assert np.all(np.abs(start[1:]) <= 1e-12 * scale[1:, None])
    assert np.allclose(end[0], traj.q_goal, rtol=0, atol=1e-12)
    assert np.all(np.abs(end[1:]) <= 1e-11 * scale[1:, None])
    assert np.array_equal(traj.derivatives(traj.duration + 1.0, 0)[0], traj.q_goal)
    assert traj.duration == pytest.approx(traj.profile_duration + traj.smoothing_time)


def test_smoothed_ruckig_equals_profile_convolved_with_bspline_kernel(lbr2):
    """Independent: sum of r-3 boxes of width w = B-spline kernel on [0, m w];
    Gauss-Legendre on the intervals where kernel and Ruckig profile are polynomial."""
    widths = lbr2.box_widths
    m, w = widths.size, widths[0]
    assert np.allclose(widths, w)
    kernel = BSpline.basis_element(np.arange(m + 1) * w, extrapolate=False)
    phase_times = np.unique(np.concatenate(
        [np.r_[0, np.cumsum(prof.t)] for prof in lbr2.ruckig.profiles[0]]))
    nodes, weights = np.polynomial.legendre.leggauss(m + 4)
    rest = (lbr2.q_start, lbr2.q_goal)

    def profile(tau):
        if tau <= 0 or tau >= lbr2.profile_duration:
            return np.array([rest[int(tau > 0)], np.zeros(7), np.zeros(7)])
        return np.array(lbr2.ruckig.at_time(float(tau))[:3])

    t = np.linspace(0, lbr2.duration, 23)
    reference = np.zeros((t.size, 3, 7))
    for i, ti in enumerate(t):
        cuts = np.union1d(np.arange(m + 1) * w, ti - phase_times)
        cuts = cuts[(cuts >= 0) & (cuts <= m * w)]
        for lo, hi in zip(cuts[:-1], cuts[1:]):
            u = 0.5 * (hi - lo) * nodes + 0.5 * (hi + lo)
            for uk, wk in zip(u, weights):
                reference[i] += 0.5 * (hi - lo) * wk * kernel(uk) / w * profile(ti - uk)
    d = lbr2.derivatives(t, 2)
    assert np.max(np.abs(d - reference)) < 1e-11


def test_default_smoothing_time_and_override(lbr2):
    shortest = min(dt for prof in lbr2.ruckig.profiles[0] for j, dt in zip(prof.j, prof.t)
                   if j != 0 and dt >= 0.02 * lbr2.profile_duration)
    width = min(shortest, 0.1 * lbr2.profile_duration) / 7
    assert np.allclose(lbr2.box_widths, width) and lbr2.box_widths.size == 7
    assert lbr2.smoothing_time == pytest.approx(7 * width)
    custom = planner.ruckig_trajectory(np.zeros(2), [1.0, -1.0], 3.0, 10.0, 50.0,
                                       smoothness=8, smoothing_time=0.2)
    assert custom.smoothing_time == pytest.approx(0.2) and custom.box_widths.size == 5
    assert custom.duration == pytest.approx(custom.profile_duration + 0.2)
    plain = planner.ruckig_trajectory(np.zeros(2), [1.0, -1.0], 3.0, 10.0, 50.0, smoothness=3)
    assert plain.smoothness == 3 and plain.smoothing_time == 0.0
    assert plain.duration == plain.profile_duration


def test_ruckig_velocity_from_robot_drivetrain():
    robot = DiagonalRobot(3)
    traj = planner.ruckig_trajectory(np.zeros(3), np.full(3, 2.0), max_acceleration=10.0,
                                     max_jerk=50.0, smoothness=6, robot=robot)
    assert np.allclose(traj.max_velocity, 1.0)
    assert np.abs(traj.derivatives(np.linspace(0, traj.duration, 2001), 1)[:, 1]).max() \
        <= 1.0 + 1e-12


# --------------------------------------------------------------------- TOPP-RA

def test_path_passes_through_waypoints_and_starts_ends_at_them(path):
    spline = path.path
    assert np.max(np.abs(spline(spline.parameters) - np.array(WAYPOINTS))) < 1e-12
    assert np.allclose(path.derivatives(0.0, 0)[0], WAYPOINTS[0], atol=1e-14)
    assert np.allclose(path.derivatives(path.duration, 0, side="left")[0], WAYPOINTS[-1],
                       atol=1e-12)
    scale = scales(path, path.smoothness - 1)
    for t in (0.0, path.duration):
        side = "left" if t else "right"
        d = path.derivatives(t, path.smoothness - 1, side=side)
        assert np.all(np.abs(d[1:]) <= 1e-10 * scale[1:, None])


@pytest.mark.parametrize("kind", ["path", "path16"])
def test_motion_stays_on_the_geometric_path(kind, request):
    traj = request.getfixturevalue(kind)
    spline = traj.path
    grid = np.linspace(0, 1, 20001)
    dense = spline(grid)
    for t in np.linspace(0, traj.duration, 37):
        q = traj.derivatives(t, 0)[0]
        i = np.argmin(np.linalg.norm(dense - q, axis=1))
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
        slope = lambda s: np.dot(spline(s) - q, spline(s, 1))   # noqa: E731
        if slope(lo) * slope(hi) < 0:   # foot point (path(s) - q) . path'(s) = 0 in between
            foot = brentq(slope, lo, hi, xtol=1e-16)
        else:                           # nearest point is an end of the path
            foot = grid[i]
        assert np.linalg.norm(spline(foot) - q) < 1e-12, t


@pytest.mark.parametrize("kind", ["path", "path16"])
def test_toppra_limits_respected_and_s_monotone(kind, request):
    traj = request.getfixturevalue(kind)
    t = np.linspace(0, traj.duration, 20011)
    d = traj.derivatives(t, 2)
    assert np.all(np.abs(d[:, 1]) <= 1.01 * traj.max_velocity)
    assert np.all(np.abs(d[:, 2]) <= 1.01 * traj.max_acceleration)
    sdot = traj.path_parameter.derivatives(t, 1)[:, 1, 0]
    assert np.all(sdot >= -1e-12)
    assert max(traj.peak_ratio.values()) <= 1.01
    assert traj.duration == pytest.approx(traj.toppra_duration + traj.smoothing_time)


def test_toppra_torque_limits_and_drivetrain_velocity():
    robot = DiagonalRobot(3)
    torque = np.array([9.0, 5.0, 1.2])
    traj = planner.toppra_trajectory([[0, 0, 0], [1.0, 0.5, -0.5], [1.5, 1.5, 0.5]],
                                     max_acceleration=6.0, smoothness=6, robot=robot,
                                     max_joint_torque=torque)
    assert np.allclose(traj.max_velocity, 1.0)
    t = np.linspace(0, traj.duration, 8001)
    d = traj.derivatives(t, 2)
    tau = robot.rigid_joint_torque(d[:, 0], d[:, 1], d[:, 2])
    assert np.all(np.abs(tau) <= 1.01 * torque)
    assert np.all(np.abs(d[:, 1]) <= 1.01) and np.all(np.abs(d[:, 2]) <= 1.01 * 6.0)
    # the torque limit is active somewhere, else this would not test it
    assert np.max(np.abs(tau) / torque) > 0.9


@pytest.mark.slow
def test_toppra_through_many_random_waypoints_stays_in_their_box():
    points = np.random.default_rng(12).uniform(-2, 2, (12, 7))
    traj = planner.toppra_trajectory(points, max_velocity=2.0, max_acceleration=8.0,
                                     smoothness=10)
    q = traj.derivatives(np.linspace(0, traj.duration, 20001), 2)
    assert np.all(q[:, 0] >= points.min(axis=0) - 1e-12)
    assert np.all(q[:, 0] <= points.max(axis=0) + 1e-12)
    assert np.all(np.abs(q[:, 1]) <= 1.01 * 2.0) and np.all(np.abs(q[:, 2]) <= 1.01 * 8.0)
