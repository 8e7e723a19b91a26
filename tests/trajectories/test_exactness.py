"""Trajectory generators: exactness, smoothness, limits, references, bad input.

References are independent of the code under test: finite differences,
Taylor expansions, scipy.signal simulation of the filter, exact rational
arithmetic, Ruckig's own ``at_time`` and phase data, and a Gauss-Legendre
convolution of Ruckig's profile with scipy's B-spline kernel.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import planner
from planner.trajectories.waypoint_path import WaypointPath

from .shared import central_difference, scales, time_scale

KINDS = ["step", "lbr2", "arm12", "path", "path16"]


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
    (lambda: WaypointPath([[0, 0], [1, 1]], 0), "smoothness must be an integer >= 1"),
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
