"""Benchmark: ``planner.plan`` on lbr2, the README's own examples, and the start of the CLI.

    .venv/bin/python examples/benchmark_plans.py [--repeat 7]

1. The three plans of the README's "Fastest feasible plans" (2 rad on every joint from zero:
   the 16th-order filtered step, Ruckig, TOPP-RA through the waypoints 0.5 and 1.5 rad), the
   default plan that compares every family (the same goal), and a pose goal on the iiwa14
   (inverse kinematics and every family), each planned once to warm up (compiled code loaded, the robot's model converted) and then
   ``--repeat`` times in interleaved rounds: median and range of the wall time, the duration
   found, the inverse-dynamics evaluations and the samples of the plan's own check. Each round
   also times the yardstick of ``benchmark_dynamics.py``: a Python loop over Drake's rigid
   ``CalcInverseDynamics`` on 2000 lbr2 states, so that the plan times can be read against the
   machine's speed of the moment (a shared machine's speed varies by 2x within an hour).
2. ``limit-check --help`` as a new process (median of 5): what a user waits for before any plan.

A script, not a test: the figures depend on the machine and its load.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import models
import planner

POSE = (0.5, 0.2, 0.45, 0.0, np.pi, 0.0)  # iiwa14 flange: x, y, z [m], roll, pitch, yaw [rad]

def cases(robot, iiwa) -> dict:
    goal = [2.0] * 7
    return {
        "filtered step (order 16)": lambda: planner.plan(robot, goal, method="filtered_step"),
        "Ruckig (smoothed to order 11)": lambda: planner.plan(robot, goal, method="ruckig"),
        "TOPP-RA (through two waypoints)": lambda: planner.plan(robot, goal, method="toppra",
                                                                waypoints=[[0.5] * 7, [1.5] * 7]),
        "every family, the shortest kept (the default)": lambda: planner.plan(robot, goal),
        "iiwa14, a pose (Drake's IK, every family)": lambda: planner.plan(iiwa, pose=POSE),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()

    robot = models.load("lbr2")
    plans = cases(robot, models.load("iiwa14"))
    results = {label: fn() for label, fn in plans.items()}  # warm-up
    qd = results["filtered step (order 16)"].trajectory.derivatives(np.linspace(0.0, 2.0, 2000), 2)
    plans["Drake loop, 2000 states"] = lambda: robot.rigid_joint_torque(qd[:, 0], qd[:, 1], qd[:, 2])
    times: dict[str, list[float]] = {label: [] for label in plans}
    for _ in range(args.repeat):
        for label, fn in plans.items():
            start = time.perf_counter()
            fn()
            times[label].append(time.perf_counter() - start)
    print("| plan (lbr2: 2 rad on every joint) | plan time (median; range) | duration | evaluations | samples of its check |")
    print("|---|---|---|---|---|")
    yardstick = np.array(times.pop("Drake loop, 2000 states"))
    for label, plan in results.items():
        t = np.array(times[label])
        print(f"| {label} | {np.median(t):.3f} s ({t.min():.3f}-{t.max():.3f}) | {plan.duration:.3f} s | "
              f"{plan.evaluations} | {plan.report.samples} |")
    print(f"\nyardstick, a Python loop over Drake's rigid inverse dynamics on 2000 lbr2 states: median "
          f"{1e3 * np.median(yardstick):.1f} ms ({1e3 * yardstick.min():.1f}-{1e3 * yardstick.max():.1f})")

    cli = Path(sys.executable).with_name("limit-check")
    help_times = []
    for _ in range(5):
        start = time.perf_counter()
        subprocess.run([str(cli), "--help"], check=True, stdout=subprocess.DEVNULL)
        help_times.append(time.perf_counter() - start)
    print(f"\n`limit-check --help` (a new process): median {np.median(help_times):.2f} s")


if __name__ == "__main__":
    main()
