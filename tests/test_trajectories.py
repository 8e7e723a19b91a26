"""Trajectory generators: exactness, smoothness, limits, references, bad input.

References are independent of the code under test: finite differences,
Taylor expansions, scipy.signal simulation of the filter, exact rational
arithmetic, Ruckig's own ``at_time`` and phase data, and a Gauss-Legendre
convolution of Ruckig's profile with scipy's B-spline kernel.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
import ruckig
import scipy.signal
from scipy.interpolate import BSpline
from scipy.optimize import brentq

import planner
from dynamics import taylor
from planner.filtered_step import step_response
from planner.spline_path import SplinePath, smoothstep_taylor

LBR2_STEP = np.array([2.0, 1.5, -1.0, 2.0, 0.5, -2.0, 0.0])   # rad, 7 joints, one at rest
WAYPOINTS = [[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
             [0.8, -0.4, 0.3, 1.0, 0.2, -0.5, 0.1],
             [1.5, 0.3, -0.2, 1.8, 0.9, -1.0, 0.4],
             [2.0, 1.0, 0.5, 1.2, 1.5, -0.4, 0.0]]


class DiagonalRobot:
    """Toy rigid model for the torque limits: tau = I qdd + d qd + g sin(q)."""

    def __init__(self, n):
        self.inertia = np.linspace(2.0, 0.5, n)
        self.damping = np.full(n, 0.3)
        self.gravity = np.linspace(8.0, 1.0, n)
        self.max_motor_velocity = np.full(n, 100.0)        # rad/s
        self.reduction = np.full(n, 100.0)                 # -> 1 rad/s at the link

    def rigid_joint_torque(self, q, qd, qdd):
        return self.inertia * qdd + self.damping * qd + self.gravity * np.sin(q)


@pytest.fixture(scope="module")
def step():
    return planner.filtered_step(np.zeros(7), np.full(7, 2.0), order=16, duration=2.5)


@pytest.fixture(scope="module")
def lbr2():
    return planner.ruckig_trajectory(np.zeros(7), LBR2_STEP, max_velocity=3.0,
                                     max_acceleration=10.0, max_jerk=50.0, smoothness=10)


@pytest.fixture(scope="module")
def arm12():
    rng = np.random.default_rng(3)
    return planner.ruckig_trajectory(rng.uniform(-1, 1, 12), rng.uniform(-1, 1, 12),
                                     max_velocity=rng.uniform(1, 3, 12),
                                     max_acceleration=rng.uniform(5, 15, 12),
                                     max_jerk=rng.uniform(30, 80, 12), smoothness=26)


@pytest.fixture(scope="module")
def path():
    return planner.toppra_trajectory(WAYPOINTS, max_velocity=[2.0, 2.0, 2.0, 2.5, 2.5, 3.0, 3.0],
                                     max_acceleration=8.0, smoothness=10)


@pytest.fixture(scope="module")
def path16():
    return planner.toppra_trajectory(WAYPOINTS[:3], max_velocity=2.0, max_acceleration=8.0,
                                     smoothness=16)


KINDS = ["step", "lbr2", "arm12", "path", "path16"]


def scales(traj, order):
    """max |q^(k)| over a dense sample, per order (floor: tiny)."""
    t = np.union1d(np.linspace(0, traj.duration, 3001), traj.breakpoints)
    return np.abs(traj.derivatives(t, order)).max(axis=(0, 2)) + 1e-300


def time_scale(traj):
    """A time over which the highest derivatives vary (box width or 1/bandwidth) [s]."""
    if hasattr(traj, "bandwidth"):
        return 1.0 / traj.bandwidth
    return float(np.min(traj.box_widths))


def central_difference(f, x, h):
    """f'(x) ~ (f(x - 2h) - 8 f(x - h) + 8 f(x + h) - f(x + 2h)) / 12h; h: scalar or per x."""
    values = [f(x + i * h) for i in (-2, -1, 1, 2)]
    step = np.reshape(h, np.shape(h) + (1,) * (values[0].ndim - np.ndim(h)))
    return (values[0] - 8 * values[1] + 8 * values[2] - values[3]) / (12 * step)


# --------------------------------------------------------------------- exactness

@pytest.mark.parametrize("kind", KINDS)
def test_derivatives_match_finite_differences(kind, request):
    """q^(k+1) = 4th-order central difference of q^(k), k = 0..5."""
    traj = request.getfixturevalue(kind)
    top = 6
    h = time_scale(traj) / 200
    rng = np.random.default_rng(0)
    t = rng.uniform(2 * h, traj.duration - 2 * h, 60)
    fd = central_difference(lambda x: traj.derivatives(x, top - 1), t, h)
    exact = traj.derivatives(t, top)
    scale = scales(traj, top)
    for k in range(top):
        error = np.max(np.abs(fd[:, k] - exact[:, k + 1])) / scale[k + 1]
        assert error < 1e-6, f"{kind}: derivative {k + 1} vs FD of {k}: {error:.1e}"


@pytest.mark.parametrize("kind", KINDS)
def test_top_derivative_matches_finite_differences_inside_pieces(kind, request):
    """q^(r) = 4th-order central difference of q^(r-1), stencils inside one piece."""
    traj = request.getfixturevalue(kind)
    top = traj.smoothness
    b = traj.breakpoints
    if b.size > 2:
        pieces = np.unique(np.linspace(0, b.size - 2, 25).astype(int))
        t = 0.5 * (b[pieces] + b[pieces + 1])
        h = (b[pieces + 1] - b[pieces]) / 10
    else:
        t = np.linspace(0.05, 0.9, 25) * traj.duration
        h = np.full(t.size, 0.01 / traj.bandwidth)
    fd = central_difference(lambda x: traj.derivatives(x, top - 1)[:, top - 1], t, h)
    error = np.max(np.abs(fd - traj.derivatives(t, top)[:, top])) / scales(traj, top)[top]
    assert error < 1e-8, f"{kind}: derivative {top} vs FD of {top - 1}: {error:.1e}"


def stack_error(traj, t0, h, level):
    """|q^(j)(t0+h) - sum_{k=j}^{r} q^(k)(t0) h^(k-j)/(k-j)!| for j = level."""
    top = traj.smoothness
    d0 = traj.derivatives(t0, top)
    series = sum(d0[k] * h ** (k - level) / math.factorial(k - level)
                 for k in range(level, top + 1))
    return np.max(np.abs(traj.derivatives(t0 + h, level)[level] - series))


@pytest.mark.parametrize("kind", ["lbr2", "arm12"])
def test_piecewise_polynomial_equals_its_taylor_expansion(kind, request):
    """Inside a piece the Taylor stack up to the top order is exact at every level."""
    traj = request.getfixturevalue(kind)
    top = traj.smoothness
    scale = scales(traj, top)
    b = traj.breakpoints
    for piece in np.linspace(1, b.size - 3, 12).astype(int):
        width = b[piece + 1] - b[piece]
        t0 = b[piece] + 0.1 * width
        for level in range(top):
            error = stack_error(traj, t0, 0.8 * width, level) / scale[level]
            assert error < 1e-9, f"piece {piece}, level {level}: {error:.1e}"


@pytest.mark.parametrize("kind", ["step", "path", "path16"])
def test_taylor_truncation_error_shrinks_with_the_predicted_power(kind, request):
    """Truncating after the top order at level j leaves O(h^(r-j+1)): halving h
    divides the error by 2^(r-j+1). (Inside one piece of s(t) the composition
    is nearly polynomial, so only the top levels rise above rounding.)"""
    traj = request.getfixturevalue(kind)
    top = traj.smoothness
    scale = scales(traj, top)
    b = traj.breakpoints
    if b.size > 2:   # the widest piece of s(t) in the middle third
        middle = np.arange(b.size // 3, 2 * b.size // 3)
        piece = middle[np.argmax(np.diff(b)[middle])]
        t0, h0 = b[piece] + 0.05 * (b[piece + 1] - b[piece]), 0.4 * (b[piece + 1] - b[piece])
    else:
        t0, h0 = 0.3 * traj.duration, 0.5 / traj.bandwidth
    for level in (top - 1, top - 2):
        errors = [stack_error(traj, t0, h0 / 2 ** i, level) / scale[level] for i in range(3)]
        assert errors[-1] > 1e-12, f"level {level}: error {errors[-1]:.1e} at rounding level"
        expected = 2.0 ** (top - level + 1)
        for ratio in (errors[0] / errors[1], errors[1] / errors[2]):
            assert 0.8 < ratio / expected < 1.25, f"level {level}: ratio {ratio:.2f}, want {expected}"


# -------------------------------------------------------------------- smoothness

@pytest.mark.parametrize("kind", KINDS)
def test_continuous_below_top_order_bounded_at_top(kind, request):
    traj = request.getfixturevalue(kind)
    top = traj.smoothness
    scale = scales(traj, top)
    b = traj.breakpoints
    jump = np.abs(traj.derivatives(b, top, side="left") - traj.derivatives(b, top, side="right"))
    relative = jump.max(axis=(0, 2)) / scale
    assert np.all(relative[:top] < 1e-9), relative
    assert np.all(np.isfinite(scale))
    with pytest.raises(ValueError, match=f"order {top + 1} requested.*smooth to order {top}"):
        traj.derivatives(0.5, top + 1)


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


def test_toppra_through_many_random_waypoints_stays_in_their_box():
    points = np.random.default_rng(12).uniform(-2, 2, (12, 7))
    traj = planner.toppra_trajectory(points, max_velocity=2.0, max_acceleration=8.0,
                                     smoothness=10)
    q = traj.derivatives(np.linspace(0, traj.duration, 20001), 2)
    assert np.all(q[:, 0] >= points.min(axis=0) - 1e-12)
    assert np.all(q[:, 0] <= points.max(axis=0) + 1e-12)
    assert np.all(np.abs(q[:, 1]) <= 1.01 * 2.0) and np.all(np.abs(q[:, 2]) <= 1.01 * 8.0)


# ------------------------------------------------------------------ waypoint path

def uneven_waypoints(count, seed):
    """Steps of random direction and of lengths spread over three decades."""
    rng = np.random.default_rng(seed)
    steps = rng.normal(size=(count - 1, 7)) * 10.0 ** rng.uniform(-3, 0, (count - 1, 1))
    return np.cumsum(np.vstack([np.zeros(7), steps]), axis=0)


RANDOM_30 = np.random.default_rng(30).uniform(-2, 2, (30, 7))
PATH_CASES = [(2, "random"), (10, "random"), (26, "random"), (10, "uneven"), (26, "uneven")]


@pytest.fixture(scope="module", params=PATH_CASES, ids=[f"m{m}-{kind}" for m, kind in PATH_CASES])
def local_path(request):
    m, kind = request.param
    return SplinePath(RANDOM_30 if kind == "random" else uneven_waypoints(25, 5), m)


def path_derivatives(path, s, order, side="right"):
    """q^(k)(s), k = 0..order, from the path's Taylor coefficients; (len(s), order+1, N)."""
    return path.taylor(s, order, side=side) * taylor.factorials(order + 1)[:, None]


def path_scales(path, order):
    """max |q^(k)(s)| over a dense sample, k = 0..order."""
    return np.abs(path_derivatives(path, np.linspace(0, 1, 20001), order)).max(axis=(0, 2))


def test_local_path_passes_through_every_waypoint(local_path):
    for side in ("left", "right"):
        q = local_path.taylor(local_path.parameters, 0, side=side)[:, 0]
        assert np.max(np.abs(q - local_path.points)) < 1e-12, side


def test_local_path_derivatives_continuous_to_order_m(local_path):
    """Left and right Taylor coefficients agree for orders 0..m at the waypoints, orders
    3..m vanish there, and order m+1 does jump where the limiter is active (C^m, not more)."""
    m = local_path.smoothness
    inner = local_path.parameters[1:-1]
    left = path_derivatives(local_path, inner, m + 1, side="left")
    right = path_derivatives(local_path, inner, m + 1, side="right")
    scale = path_scales(local_path, m + 1)
    jump = np.abs(left - right).max(axis=(0, 2)) / scale
    assert np.all(jump[:m + 1] < 1e-9), jump
    assert jump[m + 1] > 1e-3
    assert np.all(np.abs(right[:, 3:m + 1]).max(axis=(0, 2)) < 1e-9 * scale[3:m + 1])


def test_local_path_derivatives_match_finite_differences(local_path):
    """q^(k+1) = 4th-order central difference of q^(k), k = 0..m-1, inside segments."""
    m, b = local_path.smoothness, local_path.parameters
    rng = np.random.default_rng(0)
    segment = rng.integers(0, b.size - 1, 100)
    width = b[segment + 1] - b[segment]
    s = b[segment] + rng.uniform(0.1, 0.9, 100) * width
    fd = central_difference(lambda x: path_derivatives(local_path, x, m), s, 1e-4 * width)
    exact = path_derivatives(local_path, s, m)
    error = np.abs(fd[:, :-1] - exact[:, 1:]).max(axis=(0, 2)) / path_scales(local_path, m)[1:]
    assert np.all(error < 1e-8), error
    # __call__ (what TOPP-RA uses) is the same function
    for order in (0, 1, 2):
        assert np.allclose(local_path(s, order), exact[:, order], rtol=1e-14, atol=0)
    assert local_path(0.3).shape == (7,)


def exact_smoothstep_taylor(m, u, order):
    """S^(k)(u)/k! of S = I_u(m+1, m+1) in exact rationals: S' = (u(1-u))^m / B(m+1, m+1),
    Taylor series of u^m and (1-u)^m multiplied out; S from its Bernstein form."""
    u = Fraction(u)
    n = 2 * m + 1
    value = sum(math.comb(n, j) * u ** j * (1 - u) ** (n - j) for j in range(m + 1, n + 1))
    a = [math.comb(m, i) * u ** (m - i) for i in range(m + 1)]
    b = [math.comb(m, i) * (1 - u) ** (m - i) * (-1) ** i for i in range(m + 1)]
    bump = [sum(a[i] * b[k - i] for i in range(max(0, k - m), min(k, m) + 1))
            for k in range(order)]
    inverse_beta = n * math.comb(2 * m, m)
    return [value] + [bump[k - 1] * inverse_beta / k for k in range(1, order + 1)]


@pytest.mark.parametrize("m", [1, 10, 26, 27])
def test_smoothstep_taylor_coefficients_exact_to_degree_55(m):
    u = [Fraction(k, 64) for k in range(65)] + [Fraction(1, 3), Fraction(1, 1000)]
    order = 2 * m + 2
    reference = np.array([[float(c) for c in exact_smoothstep_taylor(m, x, order)] for x in u])
    computed = smoothstep_taylor(np.array([float(x) for x in u]), m, order).T
    scale = np.abs(reference).max(axis=0)
    assert np.all(reference[:, -1] == 0) and np.all(computed[:, -1] == 0)
    error = np.abs(computed - reference)[:, :-1].max(axis=0) / scale[:-1]
    assert np.all(error < 1e-12), error


def test_local_path_does_not_ring(local_path):
    """Each segment stays in the box spanned by its two waypoints (so the path stays in the
    waypoints' bounding box: here checked with 10 % slack as well as to rounding)."""
    b, points = local_path.parameters, local_path.points
    u = np.linspace(0, 1, 201)
    for i in range(b.size - 1):
        q = local_path(b[i] + u * (b[i + 1] - b[i]))
        low, high = np.minimum(points[i], points[i + 1]), np.maximum(points[i], points[i + 1])
        assert np.all(q >= low - 1e-12) and np.all(q <= high + 1e-12), i
    q = local_path(np.linspace(0, 1, 200 * b.size))
    low, high = points.min(axis=0), points.max(axis=0)
    assert np.all(q >= low - 0.1 * (high - low)) and np.all(q <= high + 0.1 * (high - low))
    assert local_path.overshoot.max() < 1e-12


@pytest.mark.parametrize("order", ["forward", "back_and_forth"])
def test_collinear_waypoints_give_a_straight_path(order):
    rng = np.random.default_rng(4)
    origin, direction = rng.uniform(-1, 1, 7), rng.normal(size=7)
    direction /= np.linalg.norm(direction)
    along = {"forward": [0.0, 0.1, 0.5, 2.0, 2.2, 4.0],
             "back_and_forth": [0.0, 1.0, 3.0, 2.0, 2.5, 5.0, -1.0, 0.3]}[order]
    path = SplinePath(origin + np.outer(along, direction), 10)
    q = path(np.linspace(0, 1, 20001))
    offset = q - origin
    distance = np.linalg.norm(offset - np.outer(offset @ direction, direction), axis=1)
    assert distance.max() < 1e-14 * (1 + np.abs(along).max())
    if order == "forward":   # in order: the straight line at constant speed
        s = np.linspace(0, 1, 101)
        assert np.allclose(path(s, 1), (along[-1] - along[0]) * direction, rtol=1e-12)
        assert np.abs(path(s, 2)).max() < 1e-10


def test_two_waypoints_give_the_chord():
    path = SplinePath([[0.0, 1.0], [2.0, -1.0]], 26)
    s = np.linspace(0, 1, 11)
    assert np.allclose(path(s), np.outer(1 - s, [0.0, 1.0]) + np.outer(s, [2.0, -1.0]),
                       rtol=0, atol=1e-15)
    assert np.all(path.taylor(s, 26)[:, 2:] == 0)


# ---------------------------------------------------------------------- contract

@pytest.mark.parametrize("kind", ["step", "lbr2", "path"])
def test_contract_shapes_rest_and_sampling(kind, request):
    traj = request.getfixturevalue(kind)
    n = traj.num_joints
    assert isinstance(traj, planner.Trajectory)
    assert traj.derivatives(0.3, 2).shape == (3, n)
    assert traj.derivatives(np.array([0.1, 0.2]), 4).shape == (2, 5, n)
    before = traj.derivatives(-1.0, 3)
    assert np.array_equal(before[0], traj.q_start) and np.all(before[1:] == 0)
    if kind != "step":
        after = traj.derivatives(traj.duration + 0.5, 3)
        assert np.array_equal(after[0], traj.q_goal) and np.all(after[1:] == 0)
    else:  # the filtered step keeps its exact (C^(n-1)) filter tail after `duration`
        after = traj.derivatives(traj.duration + np.array([0.0, 0.5]), 3)
        moved = traj.q_goal != traj.q_start
        residual = np.abs(after[:, 0] - traj.q_goal)[:, moved]
        assert np.all(residual <= (1 + 1e-9) * traj.tolerance * np.abs(traj.q_goal - traj.q_start)[moved])
        assert np.all(residual[1] < residual[0])  # still approaching, monotonically
    t, qd = traj.sample(rate_hz=200.0, order=2)
    assert t[0] == 0.0 and t[-1] == traj.duration and np.all(np.diff(t) <= 1 / 200.0 + 1e-12)
    assert qd.shape == (t.size, 3, n)


# --------------------------------------------------------------------- bad input

@pytest.mark.parametrize("call, message", [
    (lambda: planner.filtered_step([0, 0], [1, 1, 1], duration=1.0), "q_goal has 3 entries"),
    (lambda: planner.filtered_step([0, np.nan], [1, 1], duration=1.0), r"q_start\[1\] = nan"),
    (lambda: planner.filtered_step([0], [1], duration=1.0, bandwidth=2.0), "exactly one"),
    (lambda: planner.filtered_step([0], [1]), "exactly one"),
    (lambda: planner.filtered_step([0], [1], duration=-1.0), "duration must be a positive"),
    (lambda: planner.filtered_step([0], [1], order=0, duration=1.0), "order must be an integer"),
    (lambda: planner.filtered_step([0], [1], bandwidth=np.inf), "bandwidth must be a positive"),
    (lambda: planner.ruckig_trajectory([0, 0], [1, 1], 1.0, [1.0, -2.0], 1.0),
     r"max_acceleration\[1\] = -2.0 must be positive"),
    (lambda: planner.ruckig_trajectory([0, 0], [1, 1], [1.0, 2.0, 3.0], 1.0, 1.0),
     "max_velocity has 3 entries, expected 2"),
    (lambda: planner.ruckig_trajectory([0, 0], [1, np.inf], 1.0, 1.0, 1.0), r"q_goal\[1\] = inf"),
    (lambda: planner.ruckig_trajectory([0], [1], 1.0, 1.0), "max_jerk is required"),
    (lambda: planner.ruckig_trajectory([0], [1], 1.0, 1.0, 1.0, smoothing_time=-0.1),
     "smoothing_time must be a positive"),
    (lambda: planner.ruckig_trajectory([0, 1], [0, 1], 1.0, 1.0, 1.0), "no motion to plan"),
    (lambda: planner.toppra_trajectory([[0, 0], [1]], 1.0, 1.0), "ragged"),
    (lambda: planner.toppra_trajectory([0, 1, 2], 1.0, 1.0), "2-D array"),
    (lambda: planner.toppra_trajectory([[0, 0]], 1.0, 1.0), "at least 2 waypoints"),
    (lambda: planner.toppra_trajectory([[0, 0], [0, 0]], 1.0, 1.0), "waypoints 0 and 1 coincide"),
    (lambda: planner.toppra_trajectory([[0, 0], [1, np.nan]], 1.0, 1.0),
     r"waypoints\[1\]\[1\] = nan"),
    (lambda: planner.toppra_trajectory([[0, 0], [1, 1]], 0.0, 1.0),
     r"max_velocity\[0\] = 0.0 must be positive"),
    (lambda: planner.toppra_trajectory([[0, 0], [1, 1]], 1.0, 1.0, max_joint_torque=[1, 1]),
     "needs a robot"),
    (lambda: planner.toppra_trajectory([[0, 0], [1, 1]], 1.0, 1.0, smoothness=0),
     "smoothness must be an integer >= 1"),
    (lambda: SplinePath([[0, 0], [1, 1]], 0), "smoothness must be an integer >= 1"),
])
def test_bad_input_is_rejected_clearly(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_bad_evaluation_requests(step):
    with pytest.raises(ValueError, match="order 17 requested.*smooth to order 16"):
        step.derivatives([0.1], 17)
    with pytest.raises(ValueError, match="NaN or inf"):
        step.derivatives([0.1, np.nan], 1)
    with pytest.raises(ValueError, match="order must be an integer >= 0"):
        step.derivatives(0.1, -1)
    with pytest.raises(ValueError, match="side must be"):
        step.derivatives(0.1, 1, side="middle")
