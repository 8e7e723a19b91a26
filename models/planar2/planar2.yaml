# Representative drivetrains for a small 2-link planar arm (not a real product):
# reduction      harmonic drive ratios 120 / 100 (size 14-17 catalogue ratios)
# stiffness      harmonic drive without torque sensor, 1e3-2e3 Nm/rad
# rotor_inertia  small brushless motor rotor + wave generator [kg m^2]
# max_motor_*    peak torque [Nm] and speed [rad/s] of 40-50 mm brushless motors
# No max_joint_torque / max_deflection here: both keys are optional.
# Rotor axes coincide with the joint axes; rotors are lumped into the carrier links.
# Checked: a 1 rad step on every joint through a 16th-order critically damped filter over
# 2.5 s stays below 0.7 of the motor torque and 0.85 of the motor speed limits (rigid
# approximation); over 1.2 s it exceeds the motor speed limit of j1.
description: planar2.urdf
gravity: [0.0, 0.0, -9.81]   # in the x-z plane of motion
joints:
  - name: j1
    reduction: 120
    stiffness: 2.0e+3
    rotor_inertia: 3.0e-5
    max_motor_torque: 0.5
    max_motor_velocity: 400
  - name: j2
    reduction: 100
    stiffness: 1.0e+3
    rotor_inertia: 2.0e-5
    max_motor_torque: 0.3
    max_motor_velocity: 400
