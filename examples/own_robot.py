"""Your own robot: a URDF for the links plus a YAML for the elastic drivetrains.

Writes a small pan-tilt arm (vertical axis j1, horizontal axis j2 carrying a 0.6 m link
with a 1.5 kg tool) into out/own_robot/, loads it with ``ElasticRobot.from_file``, checks a
filtered step, plans the fastest feasible one with a 10 % margin, and exports the
feed-forward for a controller. ``models.random_arm(num_joints, seed, directory)`` writes
random arms the same way.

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

URDF = """<?xml version="1.0"?>
<robot name="pan_tilt">
  <link name="base">
    <inertial><mass value="2.0"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial>
  </link>
  <joint name="pan" type="revolute">
    <parent link="base"/><child link="turret"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="60" velocity="3"/>
  </joint>
  <!-- turret, with the rotor and gear of the tilt drive lumped in -->
  <link name="turret">
    <inertial><origin xyz="0 0 0.05"/><mass value="1.5"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.002"/></inertial>
  </link>
  <joint name="tilt" type="revolute">
    <parent link="turret"/><child link="arm"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.8" upper="1.8" effort="40" velocity="3"/>
  </joint>
  <!-- 0.6 m arm (1.0 kg) with a 1.5 kg tool at its end: COM at 0.48 m -->
  <link name="arm">
    <inertial><origin xyz="0.48 0 0"/><mass value="2.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.06"/></inertial>
  </link>
</robot>
"""

YAML = """\
# drivetrain per joint, base to tip; the URDF's joint names
description: pan_tilt.urdf
gravity: [0.0, 0.0, -9.81]
joints:
  - name: pan
    reduction: 100          # gear ratio N (motor turns per link turn)
    stiffness: 3000.0       # joint spring K [Nm/rad]
    rotor_inertia: 3.0e-5   # rotor + wave generator about its axis [kg m^2]
    max_motor_torque: 0.4   # at the motor shaft [Nm]
    max_motor_velocity: 500 # [rad/s]
    max_joint_torque: 40    # spring (torque sensor) torque [Nm], optional
    max_deflection: 0.015   # |q - theta/N| [rad], optional
  - name: tilt
    reduction: 120
    stiffness: 2500.0
    rotor_inertia: 3.0e-5
    max_motor_torque: 0.4
    max_motor_velocity: 500
    max_joint_torque: 40
"""


def main() -> None:
    directory = OUT / "own_robot"
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "pan_tilt.urdf").write_text(URDF)
    (directory / "pan_tilt.yaml").write_text(YAML)
    robot = dynamics.ElasticRobot.from_file(directory / "pan_tilt.yaml")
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
    plot_report(fastest.report, directory / "limits.png")
    print(f"robot files, feed-forward and plot in {directory}/")


if __name__ == "__main__":
    main()
