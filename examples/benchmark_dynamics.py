"""Benchmark: elastic inverse dynamics vs. a Python loop over Drake's rigid inverse dynamics.

    .venv/bin/python examples/benchmark_dynamics.py [--samples 2000] [--repeat 5]

Prints, for lbr2 at its full required order, the time of ``dynamics.inverse_dynamics`` on
2000 samples, the time of a Python loop calling Drake's ``CalcInverseDynamics`` (gravity
included) on the same 2000 states, and their ratio; then the cost for random arms of 2..12
joints at their generic order 2N+2.  A script, not a test: the figures depend on the machine.
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

import dynamics
import models


def best_time(fn, repeat: int) -> float:
    fn()  # warm up
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def states(robot, order: int, samples: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    qd = rng.normal(size=(samples, order + 1, robot.num_joints))
    qd[:, 0] = rng.uniform(-np.pi, np.pi, (samples, robot.num_joints))
    return qd


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--samples", type=int, default=2000)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    T = args.samples

    robot = models.load("lbr2")
    qd = states(robot, robot.required_order, T)
    elastic = best_time(lambda: dynamics.inverse_dynamics(robot, qd), args.repeat)
    rigid = best_time(lambda: dynamics.inverse_dynamics(robot, qd, rigid=True), args.repeat)
    drake = best_time(lambda: robot.rigid_joint_torque(qd[:, 0], qd[:, 1], qd[:, 2]), args.repeat)
    print(f"lbr2, {T} samples, required_order {robot.required_order} (generic {robot.generic_order}):")
    print(f"  inverse_dynamics (elastic)        {elastic * 1e3:8.1f} ms")
    print(f"  inverse_dynamics (rigid=True)     {rigid * 1e3:8.1f} ms")
    print(f"  Python loop, Drake rigid ID       {drake * 1e3:8.1f} ms")
    print(f"  ratio elastic / Drake loop        {elastic / drake:8.2f}   (target <= 5, goal <= 1)")

    print(f"\nrandom arms, {T} samples, generic order 2N+2:")
    print("   N  order   elastic [ms]   Drake loop [ms]   ratio")
    with tempfile.TemporaryDirectory() as directory:
        for n in range(2, 13):
            arm = dynamics.ElasticRobot.from_file(models.random_arm(n, seed=n, directory=directory))
            qd = states(arm, arm.required_order, T)
            t_elastic = best_time(lambda: dynamics.inverse_dynamics(arm, qd), max(1, args.repeat // 2))
            t_drake = best_time(lambda: arm.rigid_joint_torque(qd[:, 0], qd[:, 1], qd[:, 2]), 1)
            print(f"  {n:2d}  {arm.required_order:5d}   {t_elastic * 1e3:12.1f}   {t_drake * 1e3:15.1f}   "
                  f"{t_elastic / t_drake:5.1f}")


if __name__ == "__main__":
    main()
