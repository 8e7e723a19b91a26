"""planner.plan: the plan is feasible on a finer independent grid, 2 % faster is not."""

from __future__ import annotations

import re
import shutil

import numpy as np
import pytest
import yaml

import dynamics
import models
import planner

ATTRIBUTES = {"tau": "max_motor_torque", "theta_dot": "max_motor_velocity",
              "u": "max_joint_torque", "deflection": "max_deflection"}
GOAL = np.full(7, 2.0)
WAYPOINTS = np.array([[0.5, 1.0, 0.5, 1.0, 0.0, 0.5, 0.0], [1.5, 0.5, 1.0, 1.5, 1.0, 1.0, 1.0]])


def utilization(robot, trajectory, rate=20000.0):
    """Independent peak |x| / limit over all limited quantities on a dense grid."""
    t = np.linspace(0, 1.2 * trajectory.duration, int(1.2 * trajectory.duration * rate) + 1)
    res = dynamics.inverse_dynamics(robot, trajectory.derivatives(t, robot.required_order))
    ratios = [np.nanmax(np.abs(getattr(res, a)).max(axis=0) / getattr(robot, lim))
              for a, lim in ATTRIBUTES.items()]
    return float(max(ratios))


def faster(robot, plan, factor):
    """The member of the plan's family whose motion takes ``factor`` times as long."""
    p, start, goal = plan.parameters, plan.trajectory.q_start, plan.trajectory.q_goal
    if plan.method == "filtered_step":
        return planner.filtered_step(start, goal, order=p["order"], duration=factor * p["duration"])
    v, a = p["max_velocity"] / factor, p["max_acceleration"] / factor**2
    if plan.method == "ruckig":
        return planner.ruckig_trajectory(start, goal, v, a, p["max_jerk"] / factor**3,
                                         smoothness=robot.required_order + 1)
    path = np.vstack([start, WAYPOINTS, goal])
    return planner.toppra_trajectory(path, v, a, smoothness=robot.required_order + 1)


@pytest.fixture(scope="module")
def lbr2():
    return models.load("lbr2")


@pytest.fixture(scope="module", params=["filtered_step", "ruckig", "toppra"])
def lbr2_plan(request, lbr2):
    waypoints = WAYPOINTS if request.param == "toppra" else None
    return planner.plan(lbr2, GOAL, method=request.param, waypoints=waypoints)


def test_plan_is_feasible_on_a_finer_grid(lbr2, lbr2_plan):
    assert lbr2_plan.report.feasible
    assert utilization(lbr2, lbr2_plan.trajectory) <= 1.0 + 1e-3
    np.testing.assert_allclose(lbr2_plan.trajectory.q_goal, GOAL)


def test_plan_two_percent_faster_is_infeasible(lbr2, lbr2_plan):
    shorter = faster(lbr2, lbr2_plan, 0.98)
    assert shorter.duration == pytest.approx(0.98 * lbr2_plan.duration, rel=5e-3)
    assert utilization(lbr2, shorter) > 1.0


def test_plan_search_record(lbr2_plan):
    history = lbr2_plan.history
    assert lbr2_plan.evaluations == len(history) <= 25
    shortest_feasible = min(c.duration for c in history if c.feasible)
    longest_infeasible = max(c.duration for c in history if not c.feasible)
    assert lbr2_plan.duration == pytest.approx(shortest_feasible)
    assert shortest_feasible <= 1.01 * longest_infeasible
    assert lbr2_plan.t.shape == (len(lbr2_plan.report.t),)
    assert lbr2_plan.result.tau.shape == (len(lbr2_plan.t), 7)


def test_margin_keeps_headroom():
    arm3 = models.load("arm3")
    goal = np.array([1.5, 1.0, -1.5])
    plain = planner.plan(arm3, goal)
    safe = planner.plan(arm3, goal, margin=0.1)
    assert safe.duration > plain.duration
    assert utilization(arm3, safe.trajectory) <= 0.9 * (1 + 1e-3)
    assert utilization(arm3, faster(arm3, safe, 0.98)) > 0.9


def copy_model(tmp_path, name):
    shutil.copytree(models.path(name).parent, tmp_path / name)
    return tmp_path / name / f"{name}.yaml"


def test_gravity_beyond_a_motor_limit_is_infeasible(tmp_path):
    path = copy_model(tmp_path, "arm3")
    data = yaml.safe_load(path.read_text())
    data["joints"][1]["max_motor_torque"] = 0.01
    path.write_text(yaml.safe_dump(data))
    robot = dynamics.ElasticRobot.from_file(path)
    goal = np.array([0.0, 1.0, 0.0])
    holding = np.abs(robot.rigid_joint_torque(goal[None], np.zeros((1, 3)), np.zeros((1, 3)))[0])
    assert holding[1] / robot.reduction[1] > 0.01  # independently: gravity needs more
    with pytest.raises(planner.InfeasibleError, match=r"gravity.*j2.*0\.01") as err:
        planner.plan(robot, goal)
    assert not err.value.report.feasible


def test_too_heavy_payload_is_infeasible(tmp_path):
    path = copy_model(tmp_path, "arm3")
    urdf = path.parent / "arm3.urdf"
    text = urdf.read_text()
    masses = list(re.finditer(r'<mass value="([0-9.eE+-]+)"', text))
    last = masses[-1]  # the outermost link carries a 200 kg payload
    urdf.write_text(text[:last.start(1)] + str(float(last.group(1)) + 200.0) + text[last.end(1):])
    with pytest.raises(planner.InfeasibleError, match="gravity"):
        planner.plan(dynamics.ElasticRobot.from_file(path), np.array([0.5, 1.0, 0.5]))


def test_gives_up_beyond_max_duration():
    # this step needs about 1.3 s
    with pytest.raises(planner.InfeasibleError, match="up to 1 s") as err:
        planner.plan(models.load("planar2"), np.array([1.0, 1.0]), max_duration=1.0)
    assert err.value.report.duration == pytest.approx(1.0) and not err.value.report.feasible


def test_goal_outside_the_joint_range_is_infeasible():
    arm3 = models.load("arm3")
    with pytest.raises(planner.InfeasibleError, match=r"goal.*j2.*2\.5.*\[-2, 2\]"):
        planner.plan(arm3, np.array([0.0, 2.5, 0.0]))


@pytest.mark.parametrize("kwargs, message", [
    ({"goal": [1.0, 1.0]}, "goal must be 3"),
    ({"goal": [1.0, 1.0, 1.0], "method": "spline"}, "unknown method"),
    ({"goal": [1.0, 1.0, 1.0], "waypoints": [[0.5, 0.5, 0.5]]}, "toppra"),
    ({"goal": [0.0, 0.0, 0.0]}, "nothing to plan"),
    ({"goal": [1.0, 1.0, 1.0], "margin": 1.0}, "margin"),
    ({"goal": [1.0, 1.0, 1.0], "order": 6}, "order must be at least 7"),
    ({}, "goal is required"),
])
def test_bad_input(kwargs, message):
    with pytest.raises(ValueError, match=message):
        planner.plan(models.load("arm3"), **kwargs)


def test_progress_only_when_asked(capsys):
    planar2 = models.load("planar2")
    planner.plan(planar2, np.array([1.0, 1.0]))
    assert capsys.readouterr().err == ""
    result = planner.plan(planar2, np.array([1.0, 1.0]), progress=True)
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == result.evaluations + 1 and "feasible" in lines[0]
