# Representative drivetrain data for a 7-axis lightweight arm in the style of the
# DLR LBR 2 of the paper (about 1 m reach, 17 kg, 8 kg payload rating). These are NOT
# DLR's data: every number is a round figure of the right order for drives of this size,
# chosen from public catalogue ranges and not checked against one specific datasheet.
#   reduction          harmonic drive catalogue ratios (CSD/HFUC series): size 25 and
#                      size 20 with ratio 160 on a1-a4, size 17 and 14 with ratio 100 on a5-a7
#   stiffness          torque sensor + harmonic drive in series, "roughly 1e4 Nm/rad" as in
#                      the paper for a1-a4; the small wrist drives are softer (1.5e3-4e3)
#   rotor_inertia      rotor of a frameless brushless (ILM-type, 38-70 mm) motor plus the
#                      harmonic drive wave generator, 1.5e-5 .. 1.2e-4 kg m^2
#   max_motor_torque   peak torque of such frameless motors at the motor shaft [Nm]
#   max_motor_velocity maximum speed of such motors, about 7200-8600 rpm [rad/s]
#   max_joint_torque   repeated peak torque of the harmonic drive size [Nm]
#                      (also the URDF <limit effort>)
#   max_deflection     spring range, a little above max_joint_torque / stiffness [rad]
# Rotor axes coincide with the joint axes (rotor_axis omitted). Each rotor's mass and
# inertia are lumped into the <inertial> of its carrier link (the joint's parent) in lbr2.urdf.
# Checked (not a guarantee for other trajectories): the paper's +2 rad step on every joint,
# filtered by a 16th-order critically damped filter over 2.5 s, keeps the rigid motor torque
# below 0.7 and the motor speed below 0.85 of these limits; the same step over 1.2 s does not.
# Number format: write exponents with a sign (1.2e+4); YAML 1.1 readers such as PyYAML
# read 1.2e4 as a string.
description: lbr2.urdf
gravity: [0.0, 0.0, -9.81]
joints:
  - name: a1              # CSD-25, ratio 160; ILM-70-type motor
    reduction: 160
    stiffness: 1.2e+4
    rotor_inertia: 1.2e-4
    max_motor_torque: 1.5
    max_motor_velocity: 750
    max_joint_torque: 176
    max_deflection: 0.016
  - name: a2              # CSD-25, ratio 160; ILM-70-type motor
    reduction: 160
    stiffness: 1.2e+4
    rotor_inertia: 1.2e-4
    max_motor_torque: 1.5
    max_motor_velocity: 750
    max_joint_torque: 176
    max_deflection: 0.016
  - name: a3              # CSD-20, ratio 160; ILM-50-type motor
    reduction: 160
    stiffness: 1.0e+4
    rotor_inertia: 6.0e-5
    max_motor_torque: 0.9
    max_motor_velocity: 750
    max_joint_torque: 100
    max_deflection: 0.011
  - name: a4              # CSD-20, ratio 160; ILM-50-type motor
    reduction: 160
    stiffness: 1.0e+4
    rotor_inertia: 6.0e-5
    max_motor_torque: 0.9
    max_motor_velocity: 750
    max_joint_torque: 100
    max_deflection: 0.011
  - name: a5              # CSD-17, ratio 100; ILM-50-type motor
    reduction: 100
    stiffness: 4.0e+3
    rotor_inertia: 3.0e-5
    max_motor_torque: 0.6
    max_motor_velocity: 800
    max_joint_torque: 54
    max_deflection: 0.015
  - name: a6              # CSD-14, ratio 100; ILM-38-type motor
    reduction: 100
    stiffness: 3.0e+3
    rotor_inertia: 1.5e-5
    max_motor_torque: 0.35
    max_motor_velocity: 900
    max_joint_torque: 30
    max_deflection: 0.011
  - name: a7              # CSD-14, ratio 100; ILM-38-type motor
    reduction: 100
    stiffness: 1.5e+3
    rotor_inertia: 1.5e-5
    max_motor_torque: 0.35
    max_motor_velocity: 900
    max_joint_torque: 30
    max_deflection: 0.022
