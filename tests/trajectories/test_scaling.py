"""Time stretches: a Ruckig or TOPP-RA family member built at slowness x equals the unit member
played x times slower (what lets the search build the unit member once)."""

from __future__ import annotations

import numpy as np
import pytest

import models
import planner
from planner.planning.families import link_side_limits, scaled_limits
from planner.trajectories.scaling import TimeScaled

CASES = {"planar2": ([1.0, 1.0], [[0.3, 0.5], [0.7, 0.8]]),
         "arm3": ([0.8, -0.5, 0.7], [[0.3, -0.2, 0.3], [0.6, -0.4, 0.5]]),
         "lbr2": ([2.0] * 7, [[0.5] * 7, [1.5] * 7])}
SLOWNESS = (0.45, 1.3, 2.7)


def bounds(name):
    robot = models.load(name)
    goal, waypoints = CASES[name]
    path = np.vstack([np.zeros(robot.num_joints), waypoints, goal])
    return robot, path, link_side_limits(robot, path)


def compare(stretched, built, orders):
    """Relative duration difference and, per order, max |difference| / max |built| on a dense
    grid over both trajectories and a tail."""
    duration = abs(stretched.duration / built.duration - 1)
    t = np.linspace(0.0, 1.1 * built.duration, 6001)
    a, b = stretched.derivatives(t, orders), built.derivatives(t, orders)
    return duration, np.abs(a - b).max(axis=(0, 2)) / np.abs(b).max(axis=(0, 2))


@pytest.mark.parametrize("name", list(CASES))
def test_stretched_ruckig_member_equals_the_rebuilt_one(name):
    robot, path, base = bounds(name)
    K = robot.required_order
    keys = ("max_velocity", "max_acceleration", "max_jerk")
    unit = planner.ruckig_trajectory(path[0], path[-1], smoothness=K + 1, smoothing_time=0.05,
                                     **scaled_limits(base, 1.0, keys))
    for x in SLOWNESS:
        built = planner.ruckig_trajectory(path[0], path[-1], smoothness=K + 1, smoothing_time=0.05 * x,
                                          **scaled_limits(base, x, keys))
        stretched = TimeScaled(unit, x)
        duration, error = compare(stretched, built, K + 1)
        assert duration < 1e-12 and np.all(error < 1e-11), (x, duration, error)
        np.testing.assert_allclose(stretched.breakpoints, built.breakpoints, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("name", ["planar2", "arm3"])
def test_stretched_toppra_member_equals_the_rebuilt_one_to_toppra_reproducibility(name):
    """TOPP-RA's own solution moves by ~1e-8 (duration) and ~1e-6 (orders 1-2) when its limits
    change by 1e-7: the stretch agrees with a rebuilt member to that level, no better."""
    robot, path, base = bounds(name)
    keys = ("max_velocity", "max_acceleration")
    order = robot.required_order + 1
    unit = planner.toppra_trajectory(path, smoothness=order, **scaled_limits(base, 1.0, keys))
    for x in SLOWNESS:
        built = planner.toppra_trajectory(path, smoothness=order, **scaled_limits(base, x, keys))
        duration, error = compare(TimeScaled(unit, x), built, 2)
        assert duration < 1e-6 and np.all(error < 2e-5), (x, duration, error)


def test_time_scaled_contract():
    unit = planner.filtered_step([0.0, 1.0], [1.0, -1.0], order=8, duration=1.0)
    slow = TimeScaled(unit, 2.5)
    assert isinstance(slow, planner.Trajectory)
    assert slow.duration == 2.5 and slow.smoothness == 8 and slow.num_joints == 2
    assert slow.default_tail == pytest.approx(0.2 * slow.duration)
    np.testing.assert_array_equal(slow.q_start, unit.q_start)
    # the same motion 2.5 times slower: the filtered step of duration 2.5 (closed form)
    reference = planner.filtered_step([0.0, 1.0], [1.0, -1.0], order=8, duration=2.5)
    t = np.linspace(-0.5, 3.5, 801)
    np.testing.assert_allclose(slow.derivatives(t, 8), reference.derivatives(t, 8), rtol=1e-10,
                               atol=1e-12 * np.abs(reference.derivatives(t, 8)).max())
    with pytest.raises(ValueError, match="factor must be a positive"):
        TimeScaled(unit, 0.0)


def test_breakpoints_map_back_exactly():
    """At a stretched breakpoint t = x b the unit is evaluated at b itself (not at t / x, which
    may round to the other side of b): the one-sided limits are those of the unit."""
    unit = planner.ruckig_trajectory([0.0], [1.0], 1.0, 5.0, 40.0, smoothness=3)
    x = 1.1
    slow = TimeScaled(unit, x)
    for side in ("left", "right"):
        a = slow.derivatives(slow.breakpoints, 3, side=side)
        b = unit.derivatives(unit.breakpoints, 3, side=side) * x ** -np.arange(4.0)[None, :, None]
        np.testing.assert_array_equal(a, b)
