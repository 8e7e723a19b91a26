"""Trajectory generators at their extremes (issue 13): the largest orders and smoothness they
support give finite, exact values; above them, and for magnitudes double precision cannot
carry, a quick refusal whose message names the value; every Ruckig and TOPP-RA failure is an
InputError that says what to change."""

from __future__ import annotations

import math
import re
import time
from fractions import Fraction

import numpy as np
import pytest
import ruckig

import models
import planner
from planner.trajectories import filtered_step as fs
from planner.trajectories import ruckig_profile
from planner.trajectories.filtered_step import MAX_ORDER, step_response
from planner.trajectories.smoothing import MAX_SMOOTHNESS



def exact_step_derivative(n, m, x):
    """y^(m) of (1/(s+1))^n at x (a float, taken exactly): the Leibniz sum in exact rationals,
    times e^-x."""
    j, xf = m - 1, Fraction(x)
    total = sum(Fraction((-1) ** (j - i) * math.comb(j, i)) * xf ** (n - 1 - i)
                / math.factorial(n - 1 - i) for i in range(min(j, n - 1) + 1))
    return float(total * Fraction(math.exp(-x)))


def refused_quickly(call, words):
    start = time.perf_counter()
    with pytest.raises(planner.InputError, match=words):
        call()
    assert time.perf_counter() - start < 2.0


# ------------------------------------------------------------------------ filtered steps

def test_order_200_is_exact_zero_at_the_start_and_finite():
    """The issue's filtered_step(order=200): derivatives 1..199 at t = 0 are exactly 0 (they
    were NaN for 152..199), the 200th is w^200, every value is finite."""
    step = planner.filtered_step([0.0], [1.0], order=MAX_ORDER, duration=10.0)
    d = step.derivatives(np.array([0.0, 1e-3, 2.0, 5.0, 9.0, 12.0]), MAX_ORDER)[:, :, 0]
    assert np.all(np.isfinite(d))
    assert np.all(d[0, 1:MAX_ORDER] == 0.0)
    assert d[0, MAX_ORDER] == pytest.approx(step.bandwidth ** MAX_ORDER, rel=1e-12)
    # step_response itself, where w^m alone overflows: exact zeros, no NaN
    y = step_response(np.array([0.0, 0.5]), 200, 199, 275.0)
    assert not np.isnan(y).any() and np.all(y[0, 1:] == 0.0)


def test_order_200_matches_exact_rationals():
    n = MAX_ORDER
    x = np.array([0.5, 60.0, 150.0, 200.0, 260.0, 320.0])  # around the settling point 275
    y = step_response(x, n, n, 1.0)
    for m in (1, 7, 50, 100, 150, 199, 200):
        reference = np.array([exact_step_derivative(n, m, xi) for xi in x])
        scale = np.max(np.abs(reference))
        assert np.max(np.abs(y[:, m] - reference)) < 1e-12 * scale, m


def test_orders_above_the_maximum_and_overflowing_derivatives_are_refused():
    refused_quickly(lambda: planner.filtered_step([0.0], [1.0], order=MAX_ORDER + 1, duration=1.0),
                    "order must be at most 200")
    # order 200 over 1 s (the case): w^200 = 1e488 is beyond double precision, the
    # orders a check needs are not
    step = planner.filtered_step([0.0], [1.0], order=200, duration=1.0)
    refused_quickly(lambda: step.derivatives(0.0, 200),
                    r"derivative 200 of this filtered step \(order 200 over 1 s, bandwidth 275 "
                    r"rad/s\) reaches 1e488 rad/s\^200, beyond double precision: ask for "
                    r"derivatives up to 123, or use a duration of at least 8.68 s")
    refused_quickly(lambda: step.derivatives(0.0, 152), "derivatives up to 123")
    d = step.derivatives(np.array([0.0, 0.3, 0.6]), 123)
    assert np.all(np.isfinite(d)) and np.all(d[0, 1:] == 0.0)
    tiny = planner.filtered_step([0.0], [1.0], order=16, duration=1e-300)
    refused_quickly(lambda: tiny.derivatives(0.0, 1), "beyond double precision")


# ------------------------------------------------------------ Ruckig and TOPP-RA smoothness

def continuity(traj, count=200):
    """Largest relative jump of derivatives 0..r-1 at ``count`` of the breakpoints."""
    top = traj.smoothness
    b = traj.breakpoints[np.unique(np.linspace(0, traj.breakpoints.size - 1, count).astype(int))]
    left, right = traj.derivatives(b, top, side="left"), traj.derivatives(b, top, side="right")
    scale = np.abs(traj.derivatives(np.linspace(0, traj.duration, 1001), top)).max(axis=(0, 2))
    scale = np.maximum(scale, np.abs(right).max(axis=(0, 2)))
    return (np.abs(left - right).max(axis=(0, 2)) / scale)[:top].max()


@pytest.mark.parametrize("smoothness", [MAX_SMOOTHNESS + 1, 200])
def test_smoothness_above_the_maximum_is_refused_quickly(smoothness):
    words = f"smoothness must be at most {MAX_SMOOTHNESS}.*got {smoothness}"
    refused_quickly(lambda: planner.ruckig_trajectory(np.zeros(7), np.ones(7), max_velocity=3,
                                                      max_acceleration=10, max_jerk=50,
                                                      smoothness=smoothness), words)
    refused_quickly(lambda: planner.toppra_trajectory([[0.0] * 7, [1.0] * 7], max_velocity=3,
                                                      max_acceleration=10, smoothness=smoothness), words)


def test_the_largest_smoothness_is_finite_and_continuous():
    ruck = planner.ruckig_trajectory(np.zeros(3), [1.0, 0.5, -0.3], max_velocity=2.0,
                                     max_acceleration=8.0, max_jerk=40.0, smoothness=MAX_SMOOTHNESS)
    path = planner.toppra_trajectory([[0.0, 0.0], [1.0, 0.5]], max_velocity=2.0, max_acceleration=8.0,
                                     smoothness=MAX_SMOOTHNESS)
    for traj in (ruck, path):
        assert traj.smoothness == MAX_SMOOTHNESS
        t = np.linspace(0, traj.duration, 400)
        assert np.all(np.isfinite(traj.derivatives(t, MAX_SMOOTHNESS)))
        assert continuity(traj) < 1e-9
    peak = np.abs(ruck.derivatives(np.linspace(0, ruck.duration, 4001), 3)).max(axis=(0, 2))
    assert peak[1] <= 2.0 * (1 + 1e-9) and peak[2] <= 8.0 * (1 + 1e-9) and peak[3] <= 40.0 * (1 + 1e-9)


# --------------------------------------------------------------------- extreme magnitudes

def test_huge_moves_name_the_value():
    """1e6 rad is beyond any joint position; 9e4 rad is not, but Ruckig's profile would last
    longer than its 7600 s limit (it raised "ValueError: -101 is not a valid Result")."""
    refused_quickly(lambda: planner.ruckig_trajectory(np.zeros(3), [1e6, 0, 0], max_velocity=3,
                                                      max_acceleration=10, max_jerk=50),
                    re.escape("q_goal[0] = 1e+06 rad is beyond the 1e+05 rad (about 15,915 turns)"))
    for joints in (3, 1):  # Ruckig checks the duration only when it synchronizes joints
        refused_quickly(lambda: planner.ruckig_trajectory(np.zeros(joints), np.full(joints, 9e4),
                                                          max_velocity=3, max_acceleration=10, max_jerk=50),
                        r"joint 0 moves by 9e\+04 rad at max_velocity 3 rad/s, which takes at least "
                        r"3e\+04 s, beyond Ruckig's 7600 s; is the goal in degrees or encoder counts")
    refused_quickly(lambda: planner.toppra_trajectory([[0.0, 0.0], [2e5, 1.0]], max_velocity=3,
                                                      max_acceleration=10),
                    re.escape("waypoints[1][0] = 200000 rad is beyond"))


@pytest.mark.parametrize("limit, words", [
    (1e-300, r"profile of a joint cannot be computed \(ErrorExecutionTimeCalculation, code -110\): "
             r"joint 0 moves by 1 rad; max_velocity 1e-300"),
    (1e300, r"\(ErrorExecutionTimeCalculation, code -110\).*max_jerk 1e\+300"),
    (1e-9, r"\(ErrorTrajectoryDuration, code -101\): joint 0 moves by 1 rad at max_velocity 1e-09"),
])
def test_extreme_ruckig_limits_are_input_errors(limit, words):
    refused_quickly(lambda: planner.ruckig_trajectory(np.zeros(2), np.ones(2), max_velocity=limit,
                                                      max_acceleration=limit, max_jerk=limit), words)


class FakeRuckig:
    """ruckig.Ruckig answering with a given code, as the binding does."""

    code = 0

    def __init__(self, dofs):
        pass

    def calculate(self, request, trajectory):
        code = FakeRuckig.code
        if code in (-101, -104):  # not in the binding's Result enum
            raise ValueError(f"{code} is not a valid Result.")
        if code in (-110, -111):  # thrown with the input
            raise ruckig.RuckigError(f"\n[ruckig] error in step {1 if code == -110 else 2}, dof: 0 input: ")
        return ruckig.Result(code)


@pytest.mark.parametrize("code", sorted(ruckig_profile.RESULT_ERRORS))
def test_every_ruckig_result_code_is_an_input_error(monkeypatch, code):
    monkeypatch.setattr(ruckig_profile.ruckig, "Ruckig", FakeRuckig)
    monkeypatch.setattr(FakeRuckig, "code", code)
    name, meaning = ruckig_profile.RESULT_ERRORS[code]
    with pytest.raises(planner.InputError, match=re.escape(f"{meaning} ({name}, code {code})")) as err:
        planner.ruckig_trajectory(np.zeros(2), np.ones(2), max_velocity=3, max_acceleration=10,
                                  max_jerk=50)
    assert "joint 0 moves by 1 rad" in str(err.value)
    assert int(ruckig.Result.Working) == 0 and int(ruckig.Result.Finished) == 1


def test_toppra_failures_say_what_to_change():
    arm3 = models.load("arm3")
    refused_quickly(lambda: planner.toppra_trajectory([[0, 0, 0], [1, 1, 1]], max_velocity=2.0,
                                                      max_acceleration=8.0, robot=arm3,
                                                      max_joint_torque=1e-3),
                    r"TOPP-RA found no time parametrization \(FailUncontrollable: .*a torque limit "
                    r"below what gravity needs.*max_joint_torque 0.001")
    refused_quickly(lambda: planner.toppra_trajectory([[0.0], [1.0]], max_velocity=1e-12,
                                                      max_acceleration=1e-12),
                    r"the TOPP-RA motion would take 1.02e\+12 s .*give larger limits")


def test_filtered_step_module_documents_its_maximum():
    assert fs.MAX_ORDER == 200 and fs.MAX_VALUE == 1e300 and MAX_SMOOTHNESS == 40
