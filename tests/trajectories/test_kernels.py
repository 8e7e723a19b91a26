"""The compiled trajectory evaluation (``planner/trajectories/kernels.py``) equals the numpy
reference: the filtered step's closed forms, the Taylor shift of polynomial pieces, the waypoint
path and its composition with s(t) (TOPP-RA motions), each to 1e-12 of the largest magnitude of
each derivative order; a sample's values do not depend on how the samples are split over
threads; and the check grid of a box-smoothed motion (uniform, without its breakpoints) finds
the peaks that a 100 kHz brute force with every breakpoint finds.
"""

from __future__ import annotations

import numpy as np
import pytest

import models
import planner
from planner.trajectories.filtered_step import step_response, step_response_reference
from planner.trajectories.pieces import PolynomialPieces
from planner.trajectories.waypoint_path import WaypointPath

TOL = 1e-12


def order_errors(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """max |a - b| per derivative order (axis 1) over max |b| of that order (0/0 counts as 0)."""
    axes = tuple(i for i in range(a.ndim) if i != 1)
    diff, scale = np.max(np.abs(a - b), axis=axes), np.max(np.abs(b), axis=axes)
    return np.where(diff == 0, 0.0, diff / np.where(scale == 0, np.inf, scale))


@pytest.mark.parametrize("order, derivatives, bandwidth", [
    (1, 3, 2.0), (2, 12, 0.5), (16, 10, 10.0), (16, 20, 1e3), (27, 27, 40.0), (40, 40, 275.0),
    (200, 199, 2.0)])
def test_step_response_equals_the_numpy_forms(order, derivatives, bandwidth):
    # from t = 0 (where y^(m) = 0 exactly for m < n) to far past settling, where w^m overflows
    settle = order / bandwidth
    t = np.r_[0.0, np.linspace(0.0, 3.0 * settle, 2999), 1e-9, 50.0 * settle]
    with np.errstate(invalid="ignore"):
        reference = step_response_reference(t, order, derivatives, bandwidth)
    compiled = step_response(t, order, derivatives, bandwidth)
    # the filtered step's own accuracy claim (module doc): 4e-13 of each peak up to n = 200
    assert np.all(order_errors(compiled[:, :, None], reference[:, :, None]) < (TOL if order < 100 else 4e-13))
    assert np.array_equal(compiled == 0, reference == 0)  # exact zeros stay exact
    assert np.all(np.isfinite(compiled))


def test_filtered_step_motion_is_numpys_broadcast_product():
    """q^(m) = q_start [m = 0] + (q_goal - q_start) y^(m): the compiled pass makes numpy's own
    products (bitwise), over threads and at a step whose joints move by very different amounts."""
    q_start, q_goal = np.array([0.3, -1.0, 2.0, 0.0]), np.array([0.3 + 1e-9, 2.5, -3.0, 1e3])
    step = planner.filtered_step(q_start, q_goal, order=12, duration=0.8)
    t = np.r_[np.linspace(0.0, 1.2, 1500), 0.8]
    y = step_response(t, 12, 12, step.bandwidth)
    expected = (q_goal - q_start)[None, None, :] * y[:, :, None]
    expected[:, 0] += q_start
    np.testing.assert_array_equal(step.derivatives(t, 12), expected)
    np.testing.assert_array_equal(step.derivatives(t[:3], 12), expected[:3])  # one thread


@pytest.mark.parametrize("degree, order", [(0, 3), (3, 3), (11, 10), (15, 20)])
def test_piece_taylor_shift_equals_the_binomial_sums(degree, order):
    rng = np.random.default_rng(degree)
    breakpoints = np.r_[0.0, np.cumsum(rng.uniform(0.01, 0.3, 40))]
    pieces = PolynomialPieces(breakpoints, rng.normal(size=(40, degree + 1, 3)))
    t = np.r_[rng.uniform(-0.1, breakpoints[-1] + 0.1, 3000), breakpoints]
    for side in ("right", "left"):
        compiled, reference = pieces.taylor(t, order, side), pieces.taylor_reference(t, order, side)
        assert np.all(order_errors(compiled, reference) < TOL)
        assert not np.any(compiled[:, degree + 1:])  # zero above the degree


@pytest.mark.parametrize("smoothness", [1, 2, 5, 11, 27, 40])
def test_waypoint_path_equals_the_numpy_blend(smoothness):
    rng = np.random.default_rng(smoothness)
    points = np.cumsum(rng.normal(size=(6, 4)), axis=0)
    path = WaypointPath(points, smoothness)
    s = np.r_[rng.uniform(0.0, 1.0, 3000), path.parameters, -0.5, 1.5]  # clipped outside [0, 1]
    order = min(2 * smoothness + 4, 30)
    for side in ("right", "left"):
        compiled, reference = path.taylor(s, order, side), path.taylor_reference(s, order, side)
        # scipy's Jacobi polynomials against our recurrence: ~1e-14 of max |S^(k)| (module doc)
        assert np.all(order_errors(compiled, reference) < TOL), smoothness


def test_toppra_motion_equals_its_numpy_composition():
    robot = models.load("lbr2")
    motion = planner.toppra_trajectory([[0.0] * 7, [0.5, 0.2, 0.9, 0.1, 0.4, 0.3, 0.6], [1.5] * 7],
                                       smoothness=robot.required_order + 1, max_velocity=2.0,
                                       max_acceleration=6.0)
    t = np.r_[np.linspace(0.0, motion.duration, 4001)[:-1], motion.breakpoints[:-1]]
    compiled = motion.derivatives(t, robot.required_order)
    reference = motion.derivatives_reference(t, robot.required_order)
    assert np.all(order_errors(compiled, reference) < TOL)


def test_a_sample_does_not_depend_on_the_split_over_threads():
    # from 512 samples on the kernels split the samples over threads: each sample alone is the same
    t = np.linspace(0.0, 3.0, 5000)
    whole = step_response(t, 16, 12, 8.0)
    alone = np.concatenate([step_response(t[k:k + 7], 16, 12, 8.0) for k in range(0, t.size, 7)])
    np.testing.assert_array_equal(whole, alone)
    motion = planner.toppra_trajectory([[0.0] * 3, [1.0, 0.5, -0.5]], smoothness=9, max_velocity=1.0,
                                       max_acceleration=4.0)
    t = np.linspace(0.0, motion.duration, 3000)
    whole = motion.derivatives(t, 8)
    alone = np.concatenate([motion.derivatives(t[k:k + 5], 8) for k in range(0, t.size, 5)])
    np.testing.assert_array_equal(whole, alone)


@pytest.mark.slow
@pytest.mark.parametrize("method", ["ruckig", "toppra"])
def test_box_smoothed_plans_are_checked_on_the_uniform_grid(method):
    """A planned Ruckig / TOPP-RA member (boxes of >= 6 grid steps) is checked on the uniform
    grid and its ends, without its breakpoints; its refined peaks equal the 100 kHz brute force
    over every breakpoint's both sides (never above it: every peak is an evaluated sample)."""
    from tests.limits.test_check import brute_force_peaks

    robot = models.load("planar2")
    kwargs = {"waypoints": [[0.3, 0.2]]} if method == "toppra" else {}
    plan = planner.plan(robot, [0.5, 1.0], method=method, **kwargs)
    motion = plan.trajectory
    assert motion.feature_width * 1000.0 >= 6 and motion.breakpoints.size > 50
    report = planner.check_limits(robot, motion)
    grid = planner.limits.check_grid(robot, motion, motion.duration * 1.2, 1000.0)[0]
    assert grid.size == planner.trajectories.uniform_grid(motion.duration * 1.2, 1000.0).size + 1
    for quantity in ("motor_torque", "motor_velocity"):
        brute = brute_force_peaks(robot, motion, quantity)
        for j, joint in enumerate(robot.joint_names):
            peak = abs(report.check(joint, quantity).peak)
            assert peak == pytest.approx(brute[j], rel=1e-6)  # the brute force misses by ~1e-9
