"""The admissible ranges (planner/limits/ranges.py): a joint position at its bound within
rounding is at the bound, not beyond it; a real excess still violates (issue 13)."""

from __future__ import annotations

import numpy as np
import pytest

import models
import planner
from planner.limits.ranges import POSITION_ROUNDING, admissible_ranges
from planner.trajectories import Hold


@pytest.fixture(scope="module")
def arm3():
    return models.load("arm3")


def positions(robot):
    return next(r for r in admissible_ranges(robot) if r.quantity == "position")


def test_rounding_at_a_bound_counts_as_the_bound(arm3):
    r = positions(arm3)
    upper, lower = np.asarray(arm3.joint_upper), np.asarray(arm3.joint_lower)
    width = upper - lower
    assert np.all(r.rounding == POSITION_ROUNDING * np.maximum(width, 1.0))
    assert np.all(r.utilization(upper) == 1.0) and np.all(r.utilization(lower) == 1.0)
    assert np.all(r.utilization(upper + 3.3e-13) == 1.0)  # the largest overshoot measured
    assert np.all(r.utilization(lower - 3.3e-13) == 1.0)
    assert np.all(r.utilization(upper + 1e-9) > 1.0) and np.all(r.utilization(lower - 1e-9) > 1.0)
    assert np.all(r.utilization(0.5 * (upper + lower)) == 0.0)
    # per-joint form used by the peak refinement: the same values
    x = np.array([[upper[0] + 1e-13, upper[0] + 1e-9], [lower[2] - 1e-13, 0.0]])
    rho = r.utilization(x, np.array([0, 2]))
    assert rho[0, 0] == 1.0 and rho[0, 1] > 1.0 and rho[1, 0] == 1.0


def test_one_nanoradian_over_the_limit_is_still_a_violation(arm3):
    q = np.asarray(arm3.joint_upper) + np.array([1e-9, 0.0, 0.0])
    report = planner.check_limits(arm3, Hold(q))
    check = report.check("j1", "position")
    assert not report.feasible and check.violations and check.margin_percent < 0
    with pytest.raises(planner.InfeasibleError, match="goal: joint j1 = .* is outside its range"):
        planner.plan(arm3, q)
    at_limit = planner.check_limits(arm3, Hold(np.asarray(arm3.joint_upper)))
    assert at_limit.check("j1", "position").violations == []


@pytest.mark.parametrize("name", ["arm3", "lbr2"])
def test_ruckig_plan_to_a_goal_at_the_joint_limits_is_feasible(name, deadline):
    """Smoothing the Ruckig profile overshoots such a goal by rounding (up to 1e-13 rad), which
    refused the plan; filtered steps and TOPP-RA never went past it."""
    robot = models.load(name)
    goal = np.asarray(robot.joint_upper)
    plan = planner.plan(robot, goal, method="ruckig")
    assert plan.feasible and plan.duration > 0
    q = plan.trajectory.derivatives(np.linspace(0, plan.duration, 20001), 0)[:, 0]
    over = np.max(q - goal)
    assert 0 < over < 1e-12  # it does overshoot, by rounding only
    for c in plan.report.checks:
        if c.quantity == "position":
            assert c.violations == [] and c.margin_percent >= 0
