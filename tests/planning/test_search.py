"""The search's data flow: members are time stretches of one unit member (Ruckig and TOPP-RA
run once per plan), the rigid model runs for the plan's member only, and the plan's report is
the full check of its trajectory."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import models
import planner
from planner.limits import evaluation
from planner.planning import request, search
from planner.trajectories import ruckig_profile, toppra_path
from planner.trajectories.scaling import TimeScaled

WAYPOINTS = [[0.3, 0.5], [0.7, 0.8]]


@pytest.fixture(scope="module")
def planar2():
    return models.load("planar2")


@pytest.mark.parametrize("method, generator, runs", [("ruckig", "ruckig_trajectory", 2),
                                                     ("toppra", "toppra_trajectory", 1)])
def test_members_are_stretched_not_rebuilt(planar2, monkeypatch, method, generator, runs):
    calls = []
    module = ruckig_profile if method == "ruckig" else toppra_path  # imported by its family, lazily
    original = getattr(module, generator)
    monkeypatch.setattr(module, generator, lambda *a, **k: calls.append(1) or original(*a, **k))
    result = planner.plan(planar2, [1.0, 1.0], method=method,
                          waypoints=WAYPOINTS if method == "toppra" else None)
    # Ruckig: the profile (for its duration, which sets the smoothing time) and the unit member
    assert len(calls) == runs and result.evaluations >= 3
    assert isinstance(result.trajectory, TimeScaled)
    assert result.trajectory.factor == result.parameters["time_stretch"]


def test_rigid_model_only_for_the_plans_member(planar2, monkeypatch):
    phase = {"rigid allowed": False}
    rigid_outside = []
    original = evaluation.inverse_dynamics

    def counting(model, qd, *, rigid=False, **kw):
        if rigid and not phase["rigid allowed"]:
            rigid_outside.append(len(qd))
        return original(model, qd, rigid=rigid, **kw)

    def allowing(function):
        def wrapped(*args, **kwargs):
            phase["rigid allowed"] = True
            try:
                return function(*args, **kwargs)
            finally:
                phase["rigid allowed"] = False
        return wrapped

    monkeypatch.setattr(evaluation, "inverse_dynamics", counting)
    added = []
    for module in (search, request):  # one family's plan, or the plan kept of those compared
        monkeypatch.setattr(module, "add_rigid_model", allowing(
            lambda *a, **k: added.append(1) or planner.limits.add_rigid_model(*a, **k)))
    monkeypatch.setattr(request, "check_at_rest", allowing(planner.limits.check_at_rest))
    result = planner.plan(planar2, [1.0, 1.0], method="toppra")
    assert result.evaluations >= 3 and rigid_outside == [] and added == [1]
    added.clear()
    # three families compared: the rigid model for the plan's member, and for the first family's
    # (searched without a bound: its report would be the one an InfeasibleError gives) if it lost
    result = planner.plan(planar2, [1.0, 1.0])
    first_lost = result.alternatives[0].exact  # searched in full, yet slower
    assert len(result.alternatives) == 2 and rigid_outside == [] and added == [1] * (1 + first_lost)
    assert result.report.rigid is not None


def test_plan_report_is_the_full_check_of_its_trajectory(planar2):
    result = planner.plan(planar2, [1.0, 1.0], method="ruckig")
    full = planner.check_limits(planar2, result.trajectory)
    assert [dataclasses.astuple(c) for c in result.report.checks] == [dataclasses.astuple(c) for c in full.checks]
    np.testing.assert_array_equal(result.report.rigid.tau, full.rigid.tau)


def test_infeasible_reports_carry_the_rigid_model(deadline):
    with pytest.raises(planner.InfeasibleError) as err:
        planner.plan(models.load("planar2"), np.array([1.0, 1.0]), method="filtered_step", max_duration=1.0)
    assert err.value.report.rigid is not None
    assert all(c.rigid_peak is not None for c in err.value.report.checks)


def test_errors_have_one_home():
    import dynamics.errors as errors

    assert planner.InputError is errors.InputError and planner.InfeasibleError is errors.InfeasibleError
    assert planner.SearchError is errors.SearchError
    for error in (planner.InputError, planner.InfeasibleError, planner.SearchError):
        assert issubclass(error, errors.ElasticMotionError)
    assert issubclass(planner.InfeasibleError, ValueError) and issubclass(planner.SearchError, RuntimeError)
    assert not hasattr(planner.cli, "UsageError")
