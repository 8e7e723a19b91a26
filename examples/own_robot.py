"""Your own robot: a URDF for the links plus a YAML for the elastic drivetrains.

``examples/pan_tilt/`` holds a small pan-tilt arm (vertical axis ``pan``, horizontal axis
``tilt`` carrying a 0.6 m link with a 1.5 kg tool): ``pan_tilt.urdf`` and ``pan_tilt.yaml``
(the drivetrain per joint, commented), a template for your own robot. The script loads it
with ``ElasticRobot.from_file``, checks a filtered step, plans the fastest feasible one with a
10 % margin, and exports the feed-forward for a controller and its plot to out/own_robot/.
``models.random_arm(num_joints, seed, directory)`` writes random arms the same way.

    .venv/bin/python examples/own_robot.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import dynamics
import planner
from planner.io import export_feedforward
from planner.plotting import plot_report

OUT = Path(__file__).resolve().parent.parent / "out"
ROBOT = Path(__file__).resolve().parent / "pan_tilt" / "pan_tilt.yaml"  # names pan_tilt.urdf


def main() -> None:
    directory = OUT / "own_robot"
    directory.mkdir(parents=True, exist_ok=True)
    robot = dynamics.ElasticRobot.from_file(ROBOT)
    print(f"{robot}: needs derivatives of q up to order {robot.required_order}")

    start, goal = np.array([0.0, -0.5]), np.array([2.0, 1.0])
    step = planner.filtered_step(start, goal, order=robot.required_order + 2, duration=0.8)
    report = planner.check_limits(robot, step)
    print(f"filtered step over {step.duration:g} s: {report.summary()}")

    fastest = planner.plan(robot, goal, start, method="filtered_step",
                           order=robot.required_order + 2, margin=0.1)
    print(f"fastest with 10 % margin: {fastest.duration:.3f} s "
          f"({fastest.evaluations} evaluations); {fastest.report.summary()}")
    print(fastest.report.table())
    export_feedforward(directory / "feedforward.csv", robot, fastest.trajectory, rate=1000.0,
                       tail=fastest.report.tail)
    plot_report(fastest.report, directory / "limits.png", robot=robot)
    print(f"feed-forward and plot in {directory}/")


if __name__ == "__main__":
    main()
