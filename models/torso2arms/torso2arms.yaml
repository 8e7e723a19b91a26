# Representative drivetrain data for a hand-written tree-structured test robot (torso2arms.urdf):
# a torso joint t1 (z) on a fixed base carries two arms l1..l3 / r1..r3 (shoulder y, shoulder
# x, elbow y). NOT a real robot: every number is a round figure of the right order for drives
# of this size, in the style of lbr2.yaml, not checked against one specific datasheet.
#   reduction          harmonic drive catalogue ratios: 160 (t1, shoulders), 100 (elbows)
#   stiffness          gear + torque sensor in series, 1e4 Nm/rad (t1) down to 2e3 (elbows)
#   rotor_inertia      frameless brushless rotor + wave generator, 1.5e-5 .. 1.2e-4 kg m^2
#   max_motor_torque   peak torque of such motors at the motor shaft [Nm]
#   max_motor_velocity maximum speed of such motors, about 7200-8600 rpm [rad/s]
#   max_joint_torque   repeated peak torque of the gear size [Nm] (= the URDF <limit effort>)
#   max_deflection     spring range, a little above max_joint_torque / stiffness [rad]
# Rotor axes coincide with the joint axes (rotor_axis omitted). Each rotor's mass and inertia
# are lumped into the <inertial> of its carrier link (the joint's parent) in torso2arms.urdf:
# t1 into base, l1/r1 into torso, l2/r2 into the shoulder links, l3/r3 into the upper arms.
# Joints are listed base to tip: every joint comes after the joint of its parent link
# (t1; then the left arm l1, l2, l3; then the right arm r1, r2, r3).
name: torso2arms
description: torso2arms.urdf
gravity: [0.0, 0.0, -9.81]
joints:
  - name: t1              # torso yaw; size-32-class gear, ratio 160
    reduction: 160
    stiffness: 1.0e+4
    rotor_inertia: 1.2e-4
    max_motor_torque: 1.5
    max_motor_velocity: 750
    max_joint_torque: 200
    max_deflection: 0.024
  - name: l1              # left shoulder pitch; size-25-class gear, ratio 160
    reduction: 160
    stiffness: 6.0e+3
    rotor_inertia: 6.0e-5
    max_motor_torque: 0.9
    max_motor_velocity: 750
    max_joint_torque: 100
    max_deflection: 0.02
  - name: l2              # left shoulder roll; size-20-class gear, ratio 160
    reduction: 160
    stiffness: 4.0e+3
    rotor_inertia: 3.0e-5
    max_motor_torque: 0.6
    max_motor_velocity: 800
    max_joint_torque: 60
    max_deflection: 0.018
  - name: l3              # left elbow; size-14-class gear, ratio 100
    reduction: 100
    stiffness: 2.0e+3
    rotor_inertia: 1.5e-5
    max_motor_torque: 0.35
    max_motor_velocity: 900
    max_joint_torque: 30
    max_deflection: 0.018
  - name: r1              # right shoulder pitch; size-25-class gear, ratio 160
    reduction: 160
    stiffness: 6.0e+3
    rotor_inertia: 6.0e-5
    max_motor_torque: 0.9
    max_motor_velocity: 750
    max_joint_torque: 100
    max_deflection: 0.02
  - name: r2              # right shoulder roll; size-20-class gear, ratio 160
    reduction: 160
    stiffness: 4.0e+3
    rotor_inertia: 3.0e-5
    max_motor_torque: 0.6
    max_motor_velocity: 800
    max_joint_torque: 60
    max_deflection: 0.018
  - name: r3              # right elbow; size-14-class gear, ratio 100
    reduction: 100
    stiffness: 2.0e+3
    rotor_inertia: 1.5e-5
    max_motor_torque: 0.35
    max_motor_velocity: 900
    max_joint_torque: 30
    max_deflection: 0.018
