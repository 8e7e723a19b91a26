"""planner.plan: the plan is feasible on a finer independent grid, 2 % faster is not."""

from __future__ import annotations

import gc
import re
import shutil
import weakref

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
    ratios = [np.abs(getattr(res, a)).max(axis=0) / getattr(robot, lim) for a, lim in ATTRIBUTES.items()]
    return float(np.nanmax(ratios))  # NaN: a limit the robot does not give


def faster(robot, plan, factor):
    """The member of the plan's family whose motion takes ``factor`` times as long."""
    p, start, goal = plan.parameters, plan.trajectory.q_start, plan.trajectory.q_goal
    if plan.method == "filtered_step":
        return planner.filtered_step(start, goal, order=p["order"], duration=factor * p["duration"])
    v, a = p["max_velocity"] / factor, p["max_acceleration"] / factor**2
    if plan.method == "ruckig":
        return planner.ruckig_trajectory(start, goal, v, a, p["max_jerk"] / factor**3,
                                         smoothness=robot.required_order + 1,
                                         smoothing_time=factor * p["smoothing_time"])
    return planner.toppra_trajectory(plan.request.path, v, a, smoothness=robot.required_order + 1)


@pytest.fixture(scope="module")
def lbr2():
    return models.load("lbr2")


@pytest.fixture(scope="module", params=["filtered_step", "ruckig", "toppra"])
def lbr2_plan(request, lbr2):
    waypoints = WAYPOINTS if request.param == "toppra" else None
    return planner.plan(lbr2, GOAL, method=request.param, waypoints=waypoints)


@pytest.mark.slow
def test_plan_is_feasible_on_a_finer_grid(lbr2, lbr2_plan):
    assert lbr2_plan.report.feasible
    assert utilization(lbr2, lbr2_plan.trajectory) <= 1.0 + 1e-3
    np.testing.assert_allclose(lbr2_plan.trajectory.q_goal, GOAL)


@pytest.mark.slow
def test_plan_two_percent_faster_is_infeasible(lbr2, lbr2_plan):
    shorter = faster(lbr2, lbr2_plan, 0.98)
    assert shorter.duration == pytest.approx(0.98 * lbr2_plan.duration, rel=5e-3)
    assert utilization(lbr2, shorter) > 1.0


@pytest.mark.slow
def test_plan_result_is_the_inverse_dynamics_of_its_trajectory(lbr2, lbr2_plan):
    t = lbr2_plan.t
    assert np.diff(t).max() <= 1e-3 * (1 + 1e-9) and t[-1] >= lbr2_plan.duration
    res = dynamics.inverse_dynamics(lbr2, lbr2_plan.trajectory.derivatives(t, lbr2.required_order))
    for attribute in ("tau", "theta", "theta_dot", "u"):
        np.testing.assert_allclose(getattr(lbr2_plan.result, attribute), getattr(res, attribute),
                                   rtol=1e-9, atol=1e-12)


@pytest.mark.slow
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
        planner.plan(models.load("planar2"), np.array([1.0, 1.0]), method="filtered_step", max_duration=1.0)
    assert err.value.report.duration == pytest.approx(1.0) and not err.value.report.feasible


def test_goal_outside_the_joint_range_is_infeasible():
    arm3 = models.load("arm3")
    with pytest.raises(planner.InfeasibleError, match=r"goal.*j2.*2\.5.*\[-2, 2\]"):
        planner.plan(arm3, np.array([0.0, 2.5, 0.0]))


ONES = [1.0, 1.0, 1.0]


@pytest.mark.parametrize("kwargs, message", [
    ({"goal": [1.0, 1.0]}, "goal has 2 entries, expected 3"),
    ({"goal": "abc"}, "goal must be a vector of joint values, got 'abc'"),
    ({"goal": [[1.0, 1.0, 1.0]]}, r"goal must be a non-empty 1-D vector.*\(1, 3\)"),
    ({"goal": [1.0, np.inf, 1.0]}, r"goal\[1\] = inf is not finite"),
    ({"goal": ONES, "start": [0.0, 0.0]}, "start has 2 entries, expected 3"),
    ({"goal": ONES, "start": [0.0, np.nan, 0.0]}, r"start\[1\] = nan is not finite"),
    ({"goal": ONES, "method": "spline"},
     "unknown method 'spline'; choose one of filtered_step, ruckig, toppra"),
    ({"goal": ONES, "method": "ruckig", "waypoints": [[0.5, 0.5, 0.5]]}, "waypoints need method 'toppra'"),
    ({"goal": ONES, "method": "toppra", "waypoints": [[0.5], [0.2, 0.3, 0.1]]},
     r"waypoints must be an \(M, 3\) array"),
    ({"goal": ONES, "method": "toppra", "waypoints": [0.5, 0.2, 0.1]},
     r"waypoints must be an \(M, 3\) array.*got shape \(3,\)"),
    ({"goal": ONES, "method": "toppra", "waypoints": [[0.5, np.nan, 0.1]]},
     r"waypoints\[0\]\[1\] = nan is not finite"),
    ({"goal": ONES, "margin": 1.0}, r"margin must be a fraction in \[0, 1\)"),
    ({"goal": ONES, "margin": float("nan")}, "margin must be a fraction"),
    ({"goal": ONES, "margin": "0.1"}, "margin must be a number, got '0.1'"),
    ({"goal": ONES, "order": 6}, r"order must be an integer >= 7 \(robot arm3 needs derivatives up to order 6"),
    ({"goal": ONES, "order": "16"}, "order must be an integer >= 7.*got '16'"),
    ({"goal": ONES, "order": 16.5}, "order must be an integer >= 7"),
    ({"goal": ONES, "tolerance": 0}, r"tolerance must be a relative duration in \(0, 1\).*got 0"),
    ({"goal": ONES, "tolerance": -1.0}, "tolerance must be a relative duration"),
    ({"goal": ONES, "tolerance": 5}, "tolerance must be a relative duration.*got 5"),
    ({"goal": ONES, "tolerance": float("nan")}, "tolerance must be a relative duration.*nan"),
    ({"goal": ONES, "max_duration": 0}, r"max_duration must be a positive finite number \[s\]"),
    ({"goal": ONES, "max_duration": float("inf")}, "max_duration must be a positive"),
    ({"goal": ONES, "max_duration": -3.0}, "max_duration must be a positive"),
    ({"goal": ONES, "rate": 0}, "rate must be a positive"),
    ({"goal": ONES, "method": "ruckig", "smoothing_time": 0},
     r"smoothing_time=0 leaves the Ruckig profile unsmoothed, only C2.*order 6"),
    ({"goal": ONES, "method": "ruckig", "smoothing_time": -1.0}, "smoothing_time must be a positive"),
    ({"goal": ONES, "method": "toppra", "smoothing_time": 0.1}, "smoothing_time applies to method 'ruckig' only"),
    ({}, "goal is required"),
])
def test_bad_input(deadline, kwargs, message):
    with pytest.raises(ValueError, match=message):
        planner.plan(models.load("arm3"), **kwargs)


def test_bad_robot(deadline):
    with pytest.raises(ValueError, match="robot must be an ElasticRobot"):
        planner.plan(None, [1.0, 1.0])


def test_search_stops_at_the_evaluation_cap(deadline, monkeypatch):
    planar2 = models.load("planar2")
    monkeypatch.setattr(planner.planning.search, "MAX_EVALUATIONS", 5)
    with pytest.raises(planner.SearchError, match="tolerance=1e-06 after 5 evaluations.*cap"):
        planner.plan(planar2, [1.0, 1.0], tolerance=1e-6)


def test_tolerance_below_float_resolution_ends(deadline):
    # 1 + 1e-17 == 1 in floating point: no bracket can ever be that narrow
    with pytest.raises(planner.SearchError, match="tolerance=1e-17 after [0-9]+ evaluations"):
        planner.plan(models.load("planar2"), [1.0, 1.0], tolerance=1e-17)


def test_search_keeps_only_the_fastest_feasible_member(deadline):
    """Built trajectories are released during the search: at most the fastest feasible one
    and the one being checked are alive; after it, only the returned one."""
    planar2 = models.load("planar2")
    start, goal = np.zeros(2), np.ones(2)
    alive = []
    peak_alive = []

    def build(duration):
        gc.collect()
        peak_alive.append(sum(r() is not None for r in alive))
        trajectory = planner.filtered_step(start, goal, order=16, duration=duration)
        alive.append(weakref.ref(trajectory))
        return trajectory, {"order": 16, "duration": duration}

    family = planner.planning.Family("filtered_step", build, 2.0)
    result = planner.planning.search.search(planar2, family)
    gc.collect()
    assert result.evaluations == len(alive) >= 4
    assert max(peak_alive) <= 1
    assert [r() for r in alive if r() is not None] == [result.trajectory]
    # the history is light: numbers and labels only
    assert all(isinstance(c.duration, float) and isinstance(c.utilization, float) for c in result.history)


def test_evaluations_are_counted(monkeypatch):
    planar2 = models.load("planar2")
    calls = []
    check = planner.planning.search.check_limits
    monkeypatch.setattr(planner.planning.search, "check_limits", lambda *a, **k: calls.append(1) or check(*a, **k))
    result = planner.plan(planar2, [1.0, 1.0], method="ruckig")
    assert result.evaluations == len(calls) == len(result.history)
    calls.clear()
    result = planner.plan(planar2, [1.0, 1.0])  # three families compared
    assert len(calls) == result.evaluations + sum(a.evaluations for a in result.alternatives)
    assert result.evaluations == len(result.history)


def test_low_rate_still_checks_at_one_kilohertz():
    planar2 = models.load("planar2")
    result = planner.plan(planar2, [1.0, 1.0], rate=100.0)
    assert np.diff(result.report.t).max() <= 1e-3 * (1 + 1e-9)
    assert utilization(planar2, result.trajectory) <= 1.0 + 1e-3


def test_progress_only_when_asked(capsys):
    planar2 = models.load("planar2")
    planner.plan(planar2, np.array([1.0, 1.0]))
    assert capsys.readouterr().err == ""
    result = planner.plan(planar2, np.array([1.0, 1.0]), method="filtered_step", progress=True)
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == result.evaluations + 1 and "feasible" in lines[0]
    result = planner.plan(planar2, np.array([1.0, 1.0]), progress=True)  # every family, named
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) >= result.evaluations + sum(a.evaluations for a in result.alternatives)
    assert {line.split("]")[0] for line in lines} == {f"limit-check plan [{m}" for m in planner.planning.METHODS}


# ---------------------------------------------------------------------------------------
# without a method: every family that applies, the shortest plan kept (issue 23)


@pytest.mark.parametrize("name, goal", [("planar2", [1.0, 1.0]), ("arm3", [1.5, 1.0, -1.5]),
                                        pytest.param("iiwa14", [1.0] * 7, marks=pytest.mark.slow)])
def test_the_default_plan_is_the_shortest_family(name, goal):
    """Against each family planned on its own: the default plan is (to the tolerance) the
    shortest; an exact alternative is that family's own plan; a bounded one ("> d") cannot beat
    d -- its own plan is longer, and its member of duration d exceeds a limit on a dense grid."""
    robot = models.load(name)
    best = planner.plan(robot, goal)
    alone = {m: planner.plan(robot, goal, method=m) for m in planner.planning.METHODS}
    assert best.method in alone and len(best.alternatives) == 2 and best.feasible
    assert best.duration <= (1 + 0.01) * min(p.duration for p in alone.values())
    assert best.duration == pytest.approx(alone[best.method].duration, rel=0.01)
    for other in best.alternatives:
        own = alone[other.method]
        if other.exact:
            assert other.duration == pytest.approx(own.duration, rel=0.01) and other.duration >= best.duration
        else:
            assert other.duration == pytest.approx(best.duration, rel=1e-9) and own.duration > other.duration
            assert other.evaluations == 1
            assert utilization(robot, faster(robot, own, other.duration / own.duration)) > 1.0


def test_no_family_feasible_says_why_for_each(deadline):
    with pytest.raises(planner.InfeasibleError, match=r"no family has a feasible plan: \w+: no \w+ motion up "
                                                       r"to 0.2 s .*; \w+: no \w+ motion up to 0.2 s") as err:
        planner.plan(models.load("planar2"), [1.0, 1.0], max_duration=0.2)
    for method in planner.planning.METHODS:
        assert f"{method}: no {method} motion up to 0.2 s" in str(err.value)
    assert err.value.report.rigid is not None and not err.value.report.feasible


def test_waypoints_without_a_method_are_toppra_alone(deadline):
    plan = planner.plan(models.load("planar2"), [1.0, 1.0], waypoints=[[0.3, 0.5]])
    assert plan.method == "toppra" and plan.alternatives == () and plan.request.methods == ("toppra",)
    assert planner.plan(models.load("planar2"), [0.0, 0.0]).method == "hold"  # no motion: no family


@pytest.mark.slow
def test_motor_friction_slows_the_iiwa_plan_and_is_reported(tmp_path):
    """iiwa14 with its YAML's motor friction (estimates, 10 % of the motor torque limit in
    Coulomb friction) plans the fastest Ruckig move of 0.5 rad on every joint (bound by a motor
    torque; its filtered steps are bound by motor velocity) slower than the same robot without it;
    the report gives friction's share of each motor-torque peak, which is the friction law of
    drives.py at the peak's motor velocity over the peak torque."""
    from dynamics.drives import motor_friction

    robot = models.load("iiwa14")
    path = copy_model(tmp_path, "iiwa14")
    data = yaml.safe_load(path.read_text())
    for joint in data["joints"]:
        del joint["motor_friction"]
    path.write_text(yaml.safe_dump(data))
    frictionless = dynamics.ElasticRobot.from_file(path)
    goal = np.full(7, 0.5)
    with_friction = planner.plan(robot, goal, method="ruckig")
    without = planner.plan(frictionless, goal, method="ruckig")
    assert with_friction.duration > without.duration * 1.01, (with_friction.duration, without.duration)
    assert all(c.friction_share is None for c in without.report.checks)
    for c in with_friction.report.checks:
        if c.quantity != "motor_torque":
            assert c.friction_share is None
            continue
        j = robot.joint_names.index(c.joint)
        at = dynamics.inverse_dynamics(robot, with_friction.trajectory.derivatives(np.array([c.time]), 10))
        assert at.tau[0, j] == pytest.approx(c.peak, rel=1e-12)
        assert c.friction_share == pytest.approx(motor_friction(robot.model, at.theta_dot)[0, j] / c.peak, rel=1e-12)
    assert "friction" in with_friction.report.table()
    shares = [c.friction_share for c in with_friction.report.checks if c.quantity == "motor_torque"]
    assert max(shares) > 0.05, shares
    json_checks = with_friction.report.to_dict()["checks"]
    assert any("friction_share" in c for c in json_checks) and not any(
        "friction_share" in c for c in without.report.to_dict()["checks"])
