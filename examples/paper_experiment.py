"""The seed paper's experiment (Fig. 4 and 5) on the lbr2 model, and its fastest version.

Every joint of lbr2 steps by 2 rad through a 16th-order critically damped filter that
settles in 2.5 s. The script checks the motion against the motor limits with the elastic
inverse dynamics, plots tau_1..tau_3 (Fig. 4) and elastic minus rigid motor torques
(Fig. 5), and searches the shortest filter duration that keeps every limit.

    .venv/bin/python examples/paper_experiment.py      (or: make demo)
    .venv/bin/python examples/paper_experiment.py --figure docs/paper_experiment.png   (make figures)

Writes out/paper_experiment.png (Fig. 4 and 5 side by side: the README's figure),
out/paper_fig4_motor_torques.png, out/paper_fig5_elastic_minus_rigid.png, out/paper_limits.png
and out/paper_fastest_limits.png; ``--figure PATH`` writes the side-by-side figure to PATH
instead of out/paper_experiment.png.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import models
import planner
from planner.plotting import plot_curve_panels, plot_curves, plot_report

OUT = Path(__file__).resolve().parent.parent / "out"
STEP, ORDER, DURATION = 2.0, 16, 2.5  # rad, filter order, settling time [s]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--figure", type=Path, default=OUT / "paper_experiment.png",
                        help="where to write Fig. 4 and 5 side by side (default out/paper_experiment.png)")
    args = parser.parse_args()
    OUT.mkdir(exist_ok=True)
    robot = models.load("lbr2")
    start, goal = np.zeros(robot.num_joints), np.full(robot.num_joints, STEP)
    step = planner.filtered_step(start, goal, order=ORDER, duration=DURATION)
    report = planner.check_limits(robot, step)

    shown = report.t <= DURATION  # the paper plots t in [0, 2.5 s]
    t, tau, rigid = report.t[shown], report.elastic.tau[shown, :3], report.rigid.tau[shown, :3]
    labels = [f"tau_{j + 1} ({robot.joint_names[j]})" for j in range(3)]
    fig4 = dict(t=t, curves=tau, labels=labels, ylabel="motor torque [Nm]",
                title="Fig. 4: elastic-joint inverse dynamics, 2 rad step, 16th-order filter",
                inset=(t, report.q[shown, 0]))
    fig5 = dict(t=t, curves=tau - rigid, labels=[f"elastic - rigid, {label}" for label in labels],
                ylabel="motor torque difference [Nm]",
                title="Fig. 5: difference between elastic and rigid model")
    plot_curves(OUT / "paper_fig4_motor_torques.png", **fig4)
    plot_curves(OUT / "paper_fig5_elastic_minus_rigid.png", **fig5)
    plot_curve_panels(args.figure, [fig4, fig5])
    plot_report(report, OUT / "paper_limits.png", robot=robot)

    began = time.perf_counter()
    fastest = planner.plan(robot, goal, start, method="filtered_step", order=ORDER)
    seconds = time.perf_counter() - began
    plot_report(fastest.report, OUT / "paper_fastest_limits.png", robot=robot)

    print(f"lbr2, {STEP:g} rad step on all joints, order-{ORDER} filter over {DURATION:g} s")
    print("joint  peak |tau| elastic  rigid     difference   peak motor speed / limit")
    for j, joint in enumerate(robot.joint_names):
        c, v = report.check(joint, "motor_torque"), report.check(joint, "motor_velocity")
        difference = np.abs(report.elastic.tau[:, j] - report.rigid.tau[:, j]).max()
        print(f"{joint:5}  {abs(c.peak):9.4f} Nm      {abs(c.rigid_peak):7.4f}   {difference:8.4f} Nm"
              f"    {abs(v.peak):6.1f} / {v.limit:g} rad/s")
    print(report.summary())
    print(f"fastest feasible {ORDER}th-order step: {fastest.duration:.3f} s "
          f"(vs {DURATION:g} s; within 1 %), {fastest.evaluations} inverse-dynamics evaluations, "
          f"{seconds:.1f} s; binding: {fastest.report.worst.joint} "
          f"{planner.limits.QUANTITIES[fastest.report.worst.quantity][1]}")
    print(f"figures in {OUT}/ and {args.figure}")


if __name__ == "__main__":
    main()
