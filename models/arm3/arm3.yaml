# Representative drivetrains for a small 3-axis anthropomorphic arm (not a real product):
# reduction      harmonic drive ratios 100 / 120 (size 14-17 catalogue ratios)
# stiffness      harmonic drive without torque sensor, 1e3-3e3 Nm/rad
# rotor_inertia  small brushless motor rotor + wave generator [kg m^2]
# max_motor_*    peak torque [Nm] and speed [rad/s] of 40-50 mm brushless motors
# max_joint_*    repeated peak torque of the gear [Nm] (= URDF effort) and a deflection
#                range a little above max_joint_torque / stiffness [rad]
# The j3 motor lies along the upper arm and drives the elbow through a bevel stage:
# its rotor axis is given explicitly in the carrier (upper_arm) frame and is
# perpendicular to the joint axis. Rotors are lumped into the carrier links.
# Checked: a 1 rad step on every joint through a 16th-order critically damped filter over
# 2.5 s stays below 0.7 of the motor torque and 0.85 of the motor speed limits (rigid
# approximation); over 1.2 s it exceeds the motor speed limit of j2.
description: arm3.urdf
gravity: [0.0, 0.0, -9.81]
joints:
  - name: j1
    reduction: 100
    stiffness: 1.0e+3
    rotor_inertia: 2.0e-5
    max_motor_torque: 0.3
    max_motor_velocity: 400
    max_joint_torque: 20
    max_deflection: 0.022
  - name: j2
    reduction: 120
    stiffness: 3.0e+3
    rotor_inertia: 3.0e-5
    max_motor_torque: 0.5
    max_motor_velocity: 400
    max_joint_torque: 40
    max_deflection: 0.015
  - name: j3
    reduction: 100
    stiffness: 1.5e+3
    rotor_inertia: 2.0e-5
    rotor_axis: [0.0, 0.0, 1.0]   # along the upper arm, not along the joint axis (y)
    max_motor_torque: 0.3
    max_motor_velocity: 400
    max_joint_torque: 20
    max_deflection: 0.015
