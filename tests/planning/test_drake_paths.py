"""Drake's own paths (examples/drake_paths.py): a KinematicTrajectoryOptimization path on the
iiwa14 retimed to the fastest elastic-feasible motion with planner.retime and handed back with
as_pydrake(), checked through Drake's own evaluation of that object; and the smoothness messages
for Drake's B-splines, cubic splines and GCS paths, against Drake's own derivatives."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from pydrake.math import BsplineBasis, KnotVectorType
from pydrake.trajectories import BsplineTrajectory, PiecewisePolynomial

import dynamics
import models
import planner
from planner.trajectories import TimeScaled

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "examples"))
from drake_paths import gcs_trajectory, kinematic_trajectory  # noqa: E402

GOAL = np.array([0.34, 0.48, 0.05, -1.62, -0.03, 1.04, 0.4])
LIMITS = {"tau": "max_motor_torque", "theta_dot": "max_motor_velocity"}


@pytest.fixture(scope="module")
def iiwa():
    return models.load("iiwa14")


def drake_derivatives(traj, t, order):
    """(T, order+1, N) by Drake's own EvalDerivative of the object."""
    return np.array([[np.asarray(traj.EvalDerivative(float(x), k)).ravel() for k in range(order + 1)]
                     for x in t])


def utilization(robot, qd):
    """Peak |tau| and |theta_dot| over their limits (the iiwa's YAML has no others)."""
    res = dynamics.inverse_dynamics(robot, qd)
    return max(float(np.max(np.abs(getattr(res, a)) / getattr(robot, limit))) for a, limit in LIMITS.items())


@pytest.mark.slow
def test_a_kinematic_trajectory_optimization_path_retimed_and_handed_back(iiwa):
    path = kinematic_trajectory(iiwa, np.zeros(7), GOAL)
    assert isinstance(path, BsplineTrajectory)
    plan = planner.retime(iiwa, path)
    assert plan.feasible and isinstance(plan.trajectory, TimeScaled)
    motion = plan.trajectory.as_pydrake()
    assert isinstance(motion, PiecewisePolynomial) and motion.end_time() == pytest.approx(plan.duration)
    K = iiwa.required_order
    # the motion Drake evaluates: feasible, on a 10 kHz grid; 2 % faster it is not
    t = np.linspace(0.0, motion.end_time(), int(10000 * motion.end_time()) + 1)
    assert utilization(iiwa, drake_derivatives(motion, t, K)) <= 1.0 + 1e-3
    faster = TimeScaled(plan.trajectory.unit, 0.98 * plan.parameters["time_stretch"])
    assert utilization(iiwa, faster.derivatives(t * 0.98, K)) > 1.0
    # it is Drake's path: same ends, and every point within the smoothing's reach of it
    np.testing.assert_allclose(np.asarray(motion.value(0.0)).ravel(), 0.0, atol=1e-9)
    np.testing.assert_allclose(np.asarray(motion.value(motion.end_time())).ravel(), GOAL, atol=1e-9)
    x, width = plan.parameters["time_stretch"], plan.parameters["smoothing_time"]
    s = np.linspace(path.start_time(), path.end_time(), 400)
    drake_path = drake_derivatives(path, s, 1)
    speed = np.abs(drake_path[:, 1]).max() / x
    q = drake_derivatives(motion, np.clip(s * x + width, 0.0, motion.end_time()), 0)[:, 0]
    assert np.abs(q - drake_path[:, 0]).max() <= speed * width


def test_bspline_message_says_why_and_what_to_do(iiwa):
    path = kinematic_trajectory(iiwa, np.zeros(7), GOAL)
    acceleration = np.asarray(path.EvalDerivative(path.start_time(), 2)).ravel()  # Drake's own
    j = int(np.argmax(np.abs(acceleration)))
    with pytest.raises(planner.InputError) as err:
        planner.check_limits(iiwa, path)
    message = str(err.value)
    assert "only C^1; it starts at rest (zero velocity at t = 0 s), but its acceleration there is " \
           f"{acceleration[j]:.4g} rad/s^2 (joint {j + 1}), not zero against the rest before it" in message
    assert "a B-spline of order 4 (degree 3)" in message
    assert "planner.retime(robot, trajectory)" in message
    assert "a B-spline of order >= 12 whose first and last 11 control points are equal" in message


def test_the_bspline_the_message_asks_for_is_smooth_enough(iiwa):
    """Order 12 with the first and last 11 control points equal: Drake's own derivatives 1..10
    vanish at both ends, and the check accepts it (no smoothness error)."""
    points = [np.zeros((7, 1))] * 11 + [0.5 * GOAL[:, None]] + [GOAL[:, None]] * 11
    spline = BsplineTrajectory(BsplineBasis(12, len(points), KnotVectorType.kClampedUniform, 0.0, 3.0), points)
    ends = drake_derivatives(spline, [0.0, 3.0], 10)[:, 1:]
    assert np.abs(ends).max() <= 1e-9 * np.abs(drake_derivatives(spline, [1.5], 10)).max()
    assert planner.as_trajectory(spline).smoothness >= iiwa.required_order + 1
    assert planner.check_limits(iiwa, spline).checks


def test_cubic_spline_messages(iiwa):
    breaks = [0.0, 0.6, 1.2, 1.8, 2.4]
    samples = np.outer(np.ones(7), [0.0, 0.3, 0.5, 0.6, 0.8]) * GOAL[:, None] / 0.8
    free = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(breaks, samples)  # not at rest
    jerk = drake_derivatives(free, [0.6 - 1e-9, 0.6 + 1e-9, 1.2 - 1e-9, 1.2 + 1e-9], 3)[:, 3]
    first = 0.6 if np.abs(jerk[1] - jerk[0]).max() > 1e-6 else 1.2  # Drake: where the jerk jumps
    with pytest.raises(planner.InputError, match=rf"only C\^2; its jerk jumps at t = {first:g} s, where two "
                                                 r"pieces meet \(a cubic spline, as CubicWithContinuous"):
        planner.check_limits(iiwa, free)
    resting = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(breaks, samples, np.zeros(7), np.zeros(7))
    acceleration = np.asarray(resting.EvalDerivative(0.0, 2)).ravel()
    j = int(np.argmax(np.abs(acceleration)))
    with pytest.raises(planner.InputError, match=rf"only C\^1; it starts at rest \(zero velocity at t = 0 s\), "
                                                 rf"but its acceleration there is {acceleration[j]:.4g} rad/s\^2 "
                                                 rf"\(joint {j + 1}\), not zero against the rest before it"):
        planner.check_limits(iiwa, resting)
    later = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(np.add(breaks, 5.0), samples, np.zeros(7),
                                                                     np.zeros(7))  # its own times
    with pytest.raises(planner.InputError, match=r"zero velocity at t = 5 s"):
        planner.check_limits(iiwa, later)


def test_a_gcs_path_is_read_exactly(iiwa):
    """GcsTrajectoryOptimization's CompositeTrajectory of Bezier curves: read as exact pieces
    (Drake's own derivatives), its velocity jump where it arrives found and said."""
    path = gcs_trajectory(iiwa, np.zeros(7), GOAL)
    converted = planner.as_trajectory(path, 7)
    t = np.linspace(path.start_time(), path.end_time(), 97)[1:-1]
    exact = drake_derivatives(path, t, 3)
    np.testing.assert_allclose(converted.position.derivatives(t - path.start_time(), 3), exact,
                               rtol=1e-9, atol=1e-9 * np.abs(exact).max())
    arrival = path.segment(path.get_number_of_segments() - 1).start_time()
    jump = np.abs(drake_derivatives(path, [arrival - 1e-9], 1)[0, 1] - drake_derivatives(path, [arrival + 1e-9], 1)[0, 1])
    assert jump.max() > 1e-3 and converted.smoothness == 1
    with pytest.raises(planner.InputError, match=rf"only C\^0; its velocity jumps at t = {arrival:.6g} s"):
        planner.check_limits(iiwa, path)
    assert planner.retime(iiwa, path).feasible
