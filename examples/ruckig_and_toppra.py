"""Ruckig and TOPP-RA motions on lbr2: checked with the elastic model, then made feasible.

Both generators are first run with the link-side bounds derived from the drivetrain
(velocity = motor speed limit / reduction, acceleration and jerk from motor torque and
reflected inertia); the elastic limit check shows what those bounds miss. ``planner.plan``
then stretches the bounds by one time factor until every motor limit holds.

    .venv/bin/python examples/ruckig_and_toppra.py

Writes out/ruckig_plan.png and out/toppra_plan.png.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import models
import planner
from planner.planning import link_side_limits
from planner.plotting import plot_report

OUT = Path(__file__).resolve().parent.parent / "out"
START = np.zeros(7)
GOAL = np.array([1.2, -0.8, 1.0, 1.5, -1.0, 1.2, 0.8])
WAYPOINTS = np.array([[0.6, 0.4, 0.5, 0.8, 0.0, 0.6, 0.0],
                      [1.0, -0.2, 1.2, 1.2, -0.6, 0.2, 0.4]])


def show(label: str, report: planner.LimitReport) -> None:
    print(f"  {label}: {report.duration:.3f} s, {report.summary()}")


def main() -> None:
    OUT.mkdir(exist_ok=True)
    robot = models.load("lbr2")
    order = robot.required_order + 1  # C^K: continuous motor torques
    path = np.vstack([START, WAYPOINTS, GOAL])
    bounds = link_side_limits(robot, path)
    print("link-side bounds from the drivetrain (per joint):")
    for key, value in bounds.items():
        print(f"  {key:17} {np.array2string(value, precision=3, max_line_width=120)}")

    print("Ruckig, start -> goal")
    naive = planner.ruckig_trajectory(START, GOAL, smoothness=order, **bounds)
    show("with the drivetrain bounds", planner.check_limits(robot, naive))
    fastest = planner.plan(robot, GOAL, START, method="ruckig")
    show(f"planned ({fastest.evaluations} evaluations)", fastest.report)
    plot_report(fastest.report, OUT / "ruckig_plan.png", robot=robot)

    print("TOPP-RA, start -> 2 waypoints -> goal")
    naive = planner.toppra_trajectory(path, bounds["max_velocity"], bounds["max_acceleration"],
                                      smoothness=order)
    show("with the drivetrain bounds", planner.check_limits(robot, naive))
    fastest = planner.plan(robot, GOAL, START, method="toppra", waypoints=WAYPOINTS)
    show(f"planned ({fastest.evaluations} evaluations)", fastest.report)
    plot_report(fastest.report, OUT / "toppra_plan.png", robot=robot)
    print(f"plots in {OUT}/")


if __name__ == "__main__":
    main()
