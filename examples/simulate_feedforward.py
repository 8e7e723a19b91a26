"""What elastic feed-forward buys, in millimetres at the tool: the paper's motion and the fastest
Ruckig plan on the KUKA iiwa 14, each simulated in closed loop (Drake: a rotor body per drive,
springs, gears, joint damping; motor PD control, torques saturated at the drive limits) with
the elastic and with the rigid feed-forward.

    .venv/bin/python examples/simulate_feedforward.py            # tables, out/simulate_*.png
    .venv/bin/python examples/simulate_feedforward.py --settle 2

Prints, per motion, the table of ``planner.simulation.comparison_table`` and one line per
feed-forward: the tool's largest distance from where it should be, and after the end of the
motion (the vibration the feed-forward leaves, and of it the static part), in mm; then the
fastest plan played twice as fast: where the check finds the motor torque over its limit
and where the simulation saturates. The figures of docs/drafts/issue-22.md are this script's
output.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import models
import planner
from planner.plotting import plot_simulations
from planner.simulation import comparison_table
from planner.trajectories.scaling import TimeScaled

OUT = Path("out")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--settle", type=float, default=1.0, help="seconds simulated after the end (default 1)")
    args = parser.parse_args()
    OUT.mkdir(exist_ok=True)
    robot = models.load("iiwa14")
    goal = [2.0] * robot.num_joints
    begun = time.perf_counter()
    fastest = planner.plan(robot, goal, method="ruckig")
    print(f"{fastest!r} (planned in {time.perf_counter() - begun:.1f} s)")
    motions = {
        "paper": ("the paper's motion: a 2 rad step on all joints, 16th-order filter, 2.5 s",
                  planner.filtered_step([0.0] * robot.num_joints, goal, order=16, duration=2.5)),
        "ruckig": (f"the fastest Ruckig plan to the same goal ({fastest.duration:.4g} s)", fastest.trajectory),
    }
    for name, (title, motion) in motions.items():
        report = planner.check_limits(robot, motion)
        simulations = []
        for feedforward in ("elastic", "rigid"):
            begun = time.perf_counter()
            simulations.append(planner.simulate(robot, motion, feedforward=feedforward, settle=args.settle))
            print(f"  {simulations[-1]!r}: {time.perf_counter() - begun:.1f} s")
        print(f"\n{title}\ncheck: {report.summary()}\n{comparison_table(simulations)}")
        for s in simulations:
            print(f"{name}, {s.feedforward} feed-forward: tool error {1e3 * s.tool_error:.3g} mm, "
                  f"after the end {1e3 * s.tool_vibration:.3g} mm (of it {1e3 * s.tool_static_error:.3g} mm static: "
                  f"where it comes to rest), tracking error {max(s.tracking_error):.3g} rad")
        plot_simulations(simulations, OUT / f"simulate_{name}.png")
        print(f"plot written to {OUT / f'simulate_{name}.png'}\n")
    too_fast(robot, fastest.trajectory)


def too_fast(robot, fastest) -> None:
    """The fastest plan played twice as fast: the check's first motor-torque violation and
    the simulation's first saturation (elastic feed-forward), side by side."""
    motion = TimeScaled(fastest, 0.5)
    report = planner.check_limits(robot, motion)
    simulated = planner.simulate(robot, motion, settle=0.5)
    print(f"the fastest Ruckig plan played twice as fast ({motion.duration:.4g} s)\ncheck: {report.summary()}")
    violations = sorted((c.violations[0][0], c.joint) for c in report.checks
                        if c.quantity == "motor_torque" and c.violations)
    print("first motor-torque violation (check): "
          + (f"{violations[0][1]} at {violations[0][0]:.4f} s" if violations else "none"))
    first = sorted((spans[0][0], joint) for joint, spans in simulated.saturation.items())
    print("first saturation (simulation, elastic feed-forward): "
          + (f"{first[0][1]} at {first[0][0]:.4f} s" if first else "none")
          + f"; saturated joints {sorted(simulated.saturation)}, motor-torque violations "
          f"{sorted({joint for _, joint in violations})}")
    print(repr(simulated))


if __name__ == "__main__":
    main()
