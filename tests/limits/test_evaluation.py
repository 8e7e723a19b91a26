"""One evaluation per trajectory: the derivatives at the check grid are computed once and feed
the elastic and the rigid model; the rigid model added afterwards equals the one computed with
the check."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import dynamics
import models
import planner
from planner.limits import evaluation
from planner.limits.check import add_rigid_model


class Recording:
    """A trajectory that records the times and orders it is asked for."""

    def __init__(self, trajectory):
        self.inner = trajectory
        self.duration, self.num_joints = trajectory.duration, trajectory.num_joints
        self.smoothness, self.breakpoints = trajectory.smoothness, trajectory.breakpoints
        self.calls = []

    def derivatives(self, t, order, side="right"):
        self.calls.append((np.array(t, dtype=float), order))
        return self.inner.derivatives(t, order, side=side)


@pytest.fixture(scope="module")
def arm3():
    return models.load("arm3")


@pytest.fixture(scope="module")
def motion(arm3):
    return planner.ruckig_trajectory([0.0, 0.0, 0.0], [0.8, -0.5, 0.7], 1.0, 5.0, 50.0,
                                     smoothness=arm3.required_order + 1)


def test_the_grid_is_evaluated_once_for_both_models(arm3, motion):
    recorded = Recording(motion)
    report = planner.check_limits(arm3, recorded)
    on_grid = [order for t, order in recorded.calls if t.shape == report.t.shape and np.array_equal(t, report.t)]
    assert on_grid == [arm3.required_order]  # one call, at the elastic model's order
    # the rigid model of that same array is the rigid model of the motion
    rigid = dynamics.inverse_dynamics(arm3, motion.derivatives(report.t, 2), rigid=True)
    for field in ("tau", "theta", "theta_dot", "u"):
        np.testing.assert_allclose(getattr(report.rigid, field), getattr(rigid, field), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(report.motion, motion.derivatives(report.t, 2), rtol=0, atol=0)


def test_evaluate_runs_each_model_once_per_chunk(arm3, motion, monkeypatch):
    monkeypatch.setattr(evaluation, "CHUNK", 700)
    calls = []
    original = evaluation.inverse_dynamics
    monkeypatch.setattr(evaluation, "inverse_dynamics",
                        lambda model, qd, **kw: calls.append((len(qd), kw.get("rigid", False))) or original(model, qd, **kw))
    t = np.linspace(0.0, motion.duration, 2001)
    recorded = Recording(motion)
    result = evaluation.evaluate(arm3, recorded.derivatives, t, elastic=True, rigid=True)
    assert [len(c[0]) for c in recorded.calls] == [700, 700, 601]
    assert calls == [(700, False), (700, True), (700, False), (700, True), (601, False), (601, True)]
    elastic = dynamics.inverse_dynamics(arm3, motion.derivatives(t, arm3.required_order))
    np.testing.assert_allclose(result.elastic.tau, elastic.tau, rtol=1e-12, atol=1e-12)


def test_rigid_model_added_afterwards_equals_the_check_with_it(arm3, motion):
    full = planner.check_limits(arm3, motion)
    elastic_only = planner.check_limits(arm3, motion, rigid=False)
    assert elastic_only.rigid is None and all(c.rigid_peak is None for c in elastic_only.checks)
    assert all(c["rigid_peak"] is None for c in elastic_only.to_dict()["checks"])
    rows = elastic_only.table().splitlines()
    column = rows[2].index("rigid peak")  # the header row; no rigid peak is shown below it
    assert all(row[column:column + 10].strip() == "-" for row in rows[4:4 + len(elastic_only.checks)])
    added = add_rigid_model(arm3, motion, elastic_only)
    assert [dataclasses.astuple(c) for c in added.checks] == [dataclasses.astuple(c) for c in full.checks]
    np.testing.assert_array_equal(added.rigid.tau, full.rigid.tau)
    assert added.samples == full.samples == elastic_only.samples
