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
