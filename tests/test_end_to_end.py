"""End to end: a planned motion's feed-forward, played on a forward simulation of the elastic
robot (Drake plant with rotor bodies), moves the links along the planned path."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import make_interp_spline

import dynamics
import models
import planner
from dynamics.rotor_plant import RotorPlant


def play(robot, trajectory, duration: float, rigid: bool = False) -> float:
    """Drive the rotor plant with the motor torques of ``trajectory`` from its initial elastic
    state; max |q_sim - q_planned| [rad] over ``duration``."""
    K = robot.required_order
    grid = np.linspace(0.0, duration, int(4000 * duration) + 1)
    qd = trajectory.derivatives(grid, K)
    res = dynamics.inverse_dynamics(robot, qd, rigid=rigid)
    tau = make_interp_spline(grid, res.tau, k=7)
    x0 = np.concatenate([qd[0, 0], res.theta[0], qd[0, 1], res.theta_dot[0]])
    t_eval = np.linspace(0.0, duration, 301)
    sol = RotorPlant(robot).simulate(tau, x0, duration, t_eval, rtol=1e-11 if not rigid else 1e-8)
    assert sol.success, sol.message
    return float(np.max(np.abs(sol.y[: robot.num_joints].T - trajectory.derivatives(t_eval, 0)[:, 0])))


@pytest.mark.parametrize("name", ["planar2", "arm3", pytest.param("lbr2", marks=pytest.mark.slow)])
def test_fastest_plan_is_tracked_by_the_simulated_elastic_robot(name):
    robot = models.load(name)
    goal = np.full(robot.num_joints, 1.0)
    fastest = planner.plan(robot, goal, method="filtered_step")
    assert fastest.report.feasible
    horizon = fastest.duration * 1.2
    elastic = play(robot, fastest.trajectory, horizon)
    rigid = play(robot, fastest.trajectory, horizon, rigid=True)
    assert elastic <= 1e-7, elastic
    assert rigid >= 1e3 * max(elastic, 1e-10), (rigid, elastic)
