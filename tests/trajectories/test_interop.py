"""Other libraries' trajectories in (pydrake, Ruckig, TOPP-RA: planner.trajectories.adapters),
the toolkit's out (as_pydrake), smooth() and its commutation with time stretches."""

from __future__ import annotations

import numpy as np
import pytest
import ruckig
import toppra
import toppra.algorithm
import toppra.constraint
from pydrake.math import BsplineBasis, KnotVectorType
from pydrake.trajectories import (BsplineTrajectory, PathParameterizedTrajectory,
                                  PiecewisePolynomial)
from scipy.interpolate import BSpline

import models
import planner
from planner.trajectories import PiecewiseTrajectory, PolynomialPieces, TimeScaled, as_trajectory
from planner.trajectories.adapters import bspline_pieces
from planner.trajectories.smoothing import box_convolve

GOAL = np.array([1.0, 0.7])


@pytest.fixture(scope="module")
def planar2():
    return models.load("planar2")


def drake_derivatives(traj, t, order):
    return np.array([[np.asarray(traj.EvalDerivative(x, k)).ravel() for k in range(order + 1)] for x in t])


def relative(a, b):
    return np.max(np.abs(a - b) / np.maximum(np.abs(b).max(axis=0, keepdims=True), 1e-300))


def cubic():
    """A C2 pydrake cubic through three points, starting and ending at rest in velocity."""
    return PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        [0.0, 0.6, 1.2], np.array([[0.0, 0.5, 1.0], [0.0, 0.2, 0.7]]), np.zeros(2), np.zeros(2))


def test_round_trip_to_pydrake_and_back():
    """toolkit -> pydrake -> toolkit: equal derivatives to 1e-12 relative, pieces (Ruckig) and
    closed forms (a filtered step, through the Trajectory subclass)."""
    fast = planner.ruckig_trajectory(np.zeros(3), [1.0, 0.5, -0.3], max_velocity=2.0,
                                     max_acceleration=5.0, max_jerk=30.0, smoothness=9)
    pp = fast.as_pydrake()
    assert isinstance(pp, PiecewisePolynomial) and pp.rows() == 3 and pp.cols() == 1
    t = np.linspace(0.0, fast.duration, 77)
    assert relative(drake_derivatives(pp, t, 8), fast.derivatives(t, 8)) < 1e-12
    back = as_trajectory(pp)
    assert back.smoothness == fast.smoothness and relative(back.derivatives(t, 8), fast.derivatives(t, 8)) < 1e-12
    step = planner.filtered_step(np.zeros(2), GOAL, duration=1.0)
    wrapped = step.as_pydrake()
    assert wrapped.end_time() == 1.0 and wrapped.rows() == 2
    assert relative(drake_derivatives(wrapped, t[:20], 6), step.derivatives(t[:20], 6)) < 1e-12
    assert np.allclose(np.asarray(wrapped.MakeDerivative(2).value(0.3)).ravel(), step.derivatives(0.3, 2)[2])
    assert as_trajectory(wrapped) is step
    stretched = TimeScaled(fast, 1.7).as_pydrake()  # pieces of a time stretch are pieces
    assert isinstance(stretched, PiecewisePolynomial)
    assert relative(drake_derivatives(stretched, 1.7 * t, 5), TimeScaled(fast, 1.7).derivatives(1.7 * t, 5)) < 1e-12


def test_trajectory_source_plays_as_pydrake():
    """In a Drake diagram (TrajectorySource -> VectorLogSink, Simulator) the outputs are the
    values of as_pydrake() at the sample times, pieces and Trajectory subclass alike."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import TrajectorySource, VectorLogSink

    for motion in (planner.filtered_step(np.zeros(2), GOAL, duration=1.0),
                   planner.ruckig_trajectory(np.zeros(2), GOAL, max_velocity=2.0, max_acceleration=5.0,
                                             max_jerk=30.0, smoothness=8)):
        builder = DiagramBuilder()
        source = builder.AddSystem(TrajectorySource(motion.as_pydrake(), output_derivative_order=1))
        sink = builder.AddSystem(VectorLogSink(4, publish_period=0.1))
        builder.Connect(source.get_output_port(), sink.get_input_port())
        simulator = Simulator(builder.Build())
        simulator.AdvanceTo(0.95)
        log = sink.FindLog(simulator.get_context())
        times, data = log.sample_times(), log.data()
        assert len(times) >= 9
        exact = motion.derivatives(times, 1)
        assert np.allclose(data[:2].T, exact[:, 0], rtol=0, atol=1e-12)
        assert np.allclose(data[2:].T, exact[:, 1], rtol=0, atol=1e-9)


def test_cubic_gets_the_smoothness_error_and_smooth_fixes_it(planar2):
    pp = cubic()
    converted = as_trajectory(pp)
    assert converted.smoothness == 2 and converted.rests  # q'' jumps at the ends (from rest)
    with pytest.raises(planner.InputError, match=r"pydrake PiecewisePolynomial .* only C\^1.*"
                                                 r"planner.smooth\(trajectory, 7\)"):
        planner.check_limits(planar2, pp)
    smoothed = planner.smooth(pp, planar2.required_order + 1)
    assert smoothed.smoothness == 7 and np.isclose(smoothed.smoothing_time, 5 * 0.01)
    assert np.isclose(smoothed.duration, 1.2 + smoothed.smoothing_time)
    report = planner.check_limits(planar2, smoothed)
    assert report.verdict == "feasible" and "0.05 s added" in " ".join(report.notes)
    # the smoothed motion is the box cascade of the cubic's velocity (exact), integrated
    velocity = PolynomialPieces(converted.position.breakpoints,
                                converted.position.coeffs[:, 1:] * np.arange(1, 4)[None, :, None])
    for w in smoothed.box_widths:
        velocity = box_convolve(velocity, w)
    t = np.linspace(0.0, smoothed.duration, 200)
    assert np.allclose(smoothed.derivatives(t, 1)[:, 1], velocity.derivatives(t, 0)[:, 0], atol=1e-12)


def test_bspline_is_accepted_and_checks_as_the_same_toolkit_spline(planar2):
    """A BsplineTrajectory of order K + 2 (C^K) with clamped rest ends: accepted, and its check
    equals the check of the same spline built in the toolkit (scipy BSpline -> pieces)."""
    K = planar2.required_order
    order = K + 2
    profile = np.r_[np.zeros(K + 1), np.linspace(0.0, 1.0, 8)[1:-1], np.ones(K + 1)]  # rests to order K
    count = len(profile)
    basis = BsplineBasis(order, count, KnotVectorType.kClampedUniform, 0.0, 1.5)
    points = [np.array([[GOAL[0] * p], [GOAL[1] * p]]) for p in profile]
    spline = BsplineTrajectory(basis, points)
    converted = as_trajectory(spline)
    assert converted.smoothness == K + 1 and converted.rests
    knots = np.asarray(basis.knots())
    own = PiecewiseTrajectory(np.zeros(2), GOAL, bspline_pieces(
        knots, np.array([p.ravel() for p in points]), order - 1, 0.0, 1.5), K + 1)
    t = np.linspace(0.0, 1.5, 301)
    ref = BSpline(knots, np.array([p.ravel() for p in points]), order - 1)
    assert relative(own.derivatives(t, 3)[:, 3], ref(t, 3)) < 1e-10
    a, b = planner.check_limits(planar2, spline), planner.check_limits(planar2, own)
    assert a.verdict == b.verdict
    for x, y in zip(a.checks, b.checks):
        assert (x.joint, x.quantity) == (y.joint, y.quantity)
        assert abs(x.peak - y.peak) <= 1e-9 * abs(y.peak) and abs(x.time - y.time) < 1e-9


def test_path_parameterized_trajectory_through_eval_derivative(planar2):
    """A PathParameterizedTrajectory: evaluated by EvalDerivative, as smooth as its parts."""
    path = cubic()
    scaling = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        [0.0, 2.0], np.array([[0.0, 1.2]]), np.zeros(1), np.zeros(1))
    traj = PathParameterizedTrajectory(path, scaling)
    converted = as_trajectory(traj)
    assert converted.smoothness == 3 and converted.duration == 2.0
    t = np.linspace(0.0, 2.0, 9)
    assert relative(converted.derivatives(t, 2), drake_derivatives(traj, t, 2)) < 1e-14
    with pytest.raises(planner.InputError, match="only C"):
        planner.check_limits(planar2, traj)


def ruckig_solution():
    solver, request, out = ruckig.Ruckig(2), ruckig.InputParameter(2), ruckig.Trajectory(2)
    request.current_position, request.target_position = [0.0, 0.0], list(GOAL)
    request.max_velocity, request.max_acceleration, request.max_jerk = [1.0, 1.0], [3.0, 3.0], [20.0, 20.0]
    solver.calculate(request, out)
    return out


def toppra_outputs():
    path = toppra.interpolator.SplineInterpolator(np.linspace(0, 1, 4), np.array(
        [[0, 0], [0.3, 0.1], [0.6, 0.5], GOAL]))
    limits = [toppra.constraint.JointVelocityConstraint(np.array([[-1.0, 1.0]] * 2)),
              toppra.constraint.JointAccelerationConstraint(np.array([[-2.0, 2.0]] * 2))]
    return [toppra.algorithm.TOPPRA(limits, path).compute_trajectory(),
            toppra.algorithm.TOPPRA(limits, path, parametrizer="ParametrizeConstAccel").compute_trajectory()]


@pytest.mark.parametrize("make, smoothness", [(ruckig_solution, 3), (lambda: toppra_outputs()[0], 2),
                                              (lambda: toppra_outputs()[1], 2)])
def test_ruckig_and_toppra_objects(planar2, make, smoothness):
    """ruckig.Trajectory (C2: its jerk profile), toppra ParametrizeSpline (C2 inside, from rest:
    q'' jumps at the ends) and ParametrizeConstAccel (q(s(t)) composed exactly: C1) are read
    exactly, refused with the smoothness error and checkable once smoothed."""
    obj = make()
    converted = as_trajectory(obj)
    assert converted.smoothness == smoothness
    duration = obj.duration
    t = np.linspace(0.0, duration, 41)[:-1]  # at its end the toolkit's protocol rests (right limit)
    if isinstance(obj, ruckig.Trajectory):
        exact = np.array([np.array(obj.at_time(x)[:3]) for x in t])
    else:
        exact = np.stack([obj(t, k) for k in range(3)], axis=1)
    assert np.max(np.abs(converted.derivatives(t, 2) - exact)) < 1e-9
    with pytest.raises(planner.InputError, match=r"only C\^.*planner.smooth"):
        planner.check_limits(planar2, obj)
    report = planner.check_limits(planar2, planner.smooth(obj, planar2.required_order + 1))
    assert report.verdict in ("feasible", "violated") and report.checks


def test_size_mismatch_and_unknown_objects(planar2):
    three = PiecewisePolynomial.FirstOrderHold([0.0, 1.0], np.zeros((3, 2)))
    with pytest.raises(planner.InputError, match="3 rows .* robot planar2 has 2 joints"):
        planner.check_limits(planar2, three)
    with pytest.raises(planner.InputError, match="not a trajectory: dict"):
        planner.smooth({})


def test_smoothing_commutes_with_stretching():
    """smooth(TimeScaled(q, x), width=w x) = TimeScaled(smooth(q, width=w), x): retime smooths
    once and stretches."""
    r = planner.ruckig_trajectory(np.zeros(2), GOAL, max_velocity=2.0, max_acceleration=5.0,
                                  max_jerk=30.0, smoothing_time=0)
    for x in (0.6, 2.3):
        a = planner.smooth(TimeScaled(r, x), 9, width=0.01 * x)
        b = TimeScaled(planner.smooth(r, 9, width=0.01), x)
        assert np.isclose(a.duration, b.duration, rtol=1e-14)
        t = np.linspace(0.0, a.duration, 333)
        assert relative(a.derivatives(t, 9), b.derivatives(t, 9)) < 1e-9


def test_smooth_leaves_smooth_motions_alone_and_validates():
    step = planner.filtered_step(np.zeros(2), GOAL, duration=1.0)
    assert planner.smooth(step, 7) is step
    with pytest.raises(planner.InputError, match="order must be at most 40"):
        planner.smooth(step, 41)
    with pytest.raises(planner.InputError, match="piecewise-polynomial"):
        planner.smooth(TimeScaled(step, 2.0), 20)
    r = planner.ruckig_trajectory(np.zeros(2), GOAL, max_velocity=2.0, max_acceleration=5.0,
                                  max_jerk=30.0, smoothing_time=0)
    default = planner.smooth(r)  # 2 N + 3 = 7: four boxes of 10 ms
    assert default.smoothness == 7 and np.allclose(default.box_widths, 0.01)
    with pytest.raises(planner.InputError, match="width"):
        planner.smooth(r, 7, width=-1.0)


def test_toppra_const_accel_is_read_from_its_arguments():
    """adapters.py reads ParametrizeConstAccel's constructor arguments (toppra has no public
    accessor for them): the installed toppra is within pyproject's pinned range, keeps them
    where the adapter reads them, and the motion read equals toppra's own evaluation."""
    import re
    from importlib.metadata import version
    from pathlib import Path

    pyproject = (Path(__file__).resolve().parents[2] / "pyproject.toml").read_text()
    low, high = re.search(r'"toppra>=([0-9.]+),<([0-9.]+)"', pyproject).groups()
    installed = tuple(int(x) for x in version("toppra").split(".")[:2])
    assert tuple(int(x) for x in low.split(".")[:2]) <= installed < tuple(int(x) for x in high.split(".")[:2])
    path = toppra.interpolator.SplineInterpolator(np.linspace(0, 1, 4), np.array([[0, 0], [0.3, 0.1], [0.6, 0.5], GOAL]))
    grid = np.linspace(0.0, 1.0, 60)
    velocities = np.sin(np.pi * grid) ** 2 + 0.05  # path speed [1/s], positive: a made-up profile
    param = toppra.parametrizer.ParametrizeConstAccel(path, grid, velocities)
    assert param._path is path and np.array_equal(param._ss, grid) and np.array_equal(param._velocities, velocities)
    converted = as_trajectory(param)
    t = np.linspace(0.0, param.duration, 301)[:-1]
    exact = np.stack([param(t, k) for k in range(3)], axis=1)
    assert np.max(np.abs(converted.derivatives(t, 2) - exact)) < 1e-9 * np.abs(exact).max()
