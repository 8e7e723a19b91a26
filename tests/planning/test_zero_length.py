"""Zero-length plans (issue 13): a goal equal to the start is a valid plan of duration 0 that
holds the robot still against gravity, for every method and on the command line."""

from __future__ import annotations

import json

import numpy as np
import pytest

import models
import planner
from planner import cli
from planner.trajectories import Hold
from planner.trajectories.base import HOLD_TAIL


@pytest.fixture(scope="module")
def arm3():
    return models.load("arm3")


@pytest.mark.parametrize("method", ["filtered_step", "ruckig", "toppra"])
def test_goal_at_the_start_is_a_feasible_hold(arm3, method):
    start = np.array([0.3, -0.4, 0.5])
    plan = planner.plan(arm3, start, start, method=method)
    assert isinstance(plan.trajectory, Hold) and plan.duration == 0.0 and plan.feasible
    assert plan.method == method and plan.evaluations == 1 and plan.parameters == {"duration": 0.0}
    assert plan.report.tail == HOLD_TAIL == 0.1 and plan.t[0] == 0.0 and plan.t[-1] == HOLD_TAIL
    d = plan.trajectory.derivatives(plan.t, 12)
    assert np.all(d[:, 0] == start) and np.all(d[:, 1:] == 0.0)
    # the report is the static torques: gravity at the start, elastic = rigid
    gravity = arm3.rigid_joint_torque(start[None], np.zeros((1, 3)), np.zeros((1, 3)))[0]
    np.testing.assert_allclose(plan.result.u[0], gravity, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(plan.result.tau, plan.report.rigid.tau, rtol=1e-9, atol=1e-12)
    assert json.dumps(plan.to_dict())


def test_holding_against_too_much_gravity_is_infeasible(arm3):
    heavy = arm3.with_payload(200.0)
    with pytest.raises(planner.InfeasibleError, match="the goal is the start, and holding the robot "
                                                      "there needs .* \\(gravity\\), limit") as err:
        planner.plan(heavy, [0.0, 0.6, 0.0], [0.0, 0.6, 0.0])
    assert err.value.report is not None and not err.value.report.feasible


def test_check_and_export_of_a_zero_duration_trajectory(arm3, tmp_path):
    hold = Hold([0.1, 0.2, 0.3])
    assert hold.default_tail == HOLD_TAIL and planner.trajectories.default_tail(hold) == HOLD_TAIL
    report = planner.check_limits(arm3, hold)
    assert report.duration == 0.0 and report.tail == HOLD_TAIL and len(report.t) == 101
    data = planner.io.export_feedforward(tmp_path / "hold.npz", arm3, hold)
    assert data["t"].shape == (101,) and np.all(data["q"] == [0.1, 0.2, 0.3])
    assert len(planner.check_limits(arm3, hold, tail=0.0).t) >= 1  # an explicit tail of 0 works


def test_plan_goal_at_start_on_the_command_line(tmp_path, capsys):
    """exit 0, the JSON of the hold, and --export writes the holding feed-forward over the
    0.1 s tail (101 samples at 1 kHz), which checks as it is."""
    out = tmp_path / "hold.csv"
    code = cli.main(["plan", "--robot", "arm3", "--goal", "0.3,-0.4,0.5", "--start", "0.3,-0.4,0.5",
                     "--method", "ruckig", "--export", str(out), "--json", "--quiet"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["feasible"] and data["duration"] == 0.0 and data["tail"] == 0.1
    assert data["plan"]["duration"] == 0.0 and data["plan"]["method"] == "ruckig"
    assert any("the goal is the start: the robot holds still there" in n for n in data["notes"])
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    assert table.shape[0] == 101 and np.all(table[:, 1:4] == [0.3, -0.4, 0.5])
    assert cli.main(["check", str(out), "--robot", "arm3"]) == 0
