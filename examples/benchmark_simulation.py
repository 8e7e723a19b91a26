"""Benchmark: the closed-loop simulation (``planner.simulate``) -- which integrator, at which
accuracy, and what the default costs and how close it is.

    .venv/bin/python examples/benchmark_simulation.py [--quick]

1. Integrators: the paper's motion on lbr2 (a 2 rad step of all joints through a 16th-order
   filter over 2.5 s, simulated 1 s past its end) with the elastic feed-forward, for each of
   Drake's error-controlled explicit integrators at several target accuracies: wall time, steps,
   derivative evaluations, and the tracking error max |q - q_desired| -- with a perfect model
   and the exact feed-forward this is the integrator's own error.
2. The default (runge_kutta5 at planner.simulation.ACCURACY): the fastest Ruckig plan of a
   1 rad move of every joint on lbr2, iiwa14 and panda, elastic and rigid feed-forward, against
   the same run at accuracy 1e-9: the largest difference of the simulated q [rad], beside the
   tracking errors the default reports. ``--quick`` runs lbr2 only.

A script, not a test: the times depend on the machine and its load (printed first).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

import models
import planner
from planner.simulation import ACCURACY

SCHEMES = (("runge_kutta5", (1e-4, 1e-5, 1e-6, 1e-8)), ("runge_kutta3", (1e-5, 1e-6)),
           ("bogacki_shampine3", (1e-5, 1e-6)))


def timed(call):
    begun = time.perf_counter()
    result = call()
    return result, time.perf_counter() - begun


def integrators() -> None:
    robot = models.load("lbr2")
    step = planner.filtered_step([0.0] * 7, [2.0] * 7, order=16, duration=2.5)
    print("1. lbr2, the paper's motion + 1 s, elastic feed-forward, samples at 1 kHz")
    print(f"   {'integrator':18s} {'accuracy':>8s} {'wall [s]':>8s} {'steps':>6s} {'evaluations':>11s} "
          f"{'tracking error [rad]':>20s}")
    for scheme, accuracies in SCHEMES:
        for accuracy in accuracies:
            s, wall = timed(lambda: planner.simulate(robot, step, integrator=scheme, accuracy=accuracy))
            print(f"   {scheme:18s} {accuracy:8.0e} {wall:8.1f} {s.steps:6d} {s.evaluations:11d} "
                  f"{np.max(s.tracking_error):20.2e}")


def start_and_goal(robot):
    start = np.clip(0.0, robot.joint_lower + 0.3, robot.joint_upper - 0.3)
    return start, np.where(start + 1.0 < robot.joint_upper - 0.1, start + 1.0, start - 1.0)


def default_accuracy(names) -> None:
    print(f"\n2. the default (runge_kutta5, accuracy {ACCURACY:g}) against accuracy 1e-9: fastest Ruckig "
          f"plan of a 1 rad move, 0.5 s settling")
    print(f"   {'robot':7s} {'feed-forward':12s} {'wall [s]':>8s} {'tracking error [rad]':>20s} "
          f"{'|q - q(1e-9)| [rad]':>19s}")
    for name in names:
        robot = models.load(name)
        start, goal = start_and_goal(robot)
        fastest = planner.plan(robot, goal, start, method="ruckig")
        for feedforward in ("elastic", "rigid"):
            s, wall = timed(lambda: planner.simulate(robot, fastest.trajectory, feedforward=feedforward, settle=0.5))
            tight = planner.simulate(robot, fastest.trajectory, feedforward=feedforward, settle=0.5, accuracy=1e-9)
            print(f"   {name:7s} {feedforward:12s} {wall:8.1f} {np.max(s.tracking_error):20.2e} "
                  f"{np.max(np.abs(s.q - tight.q)):19.2e}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="part 2 on lbr2 only")
    args = parser.parse_args()
    print(f"load average {', '.join(f'{x:.1f}' for x in os.getloadavg())} on {os.cpu_count()} CPUs")
    integrators()
    default_accuracy(("lbr2",) if args.quick else ("lbr2", "iiwa14", "panda"))


if __name__ == "__main__":
    main()
