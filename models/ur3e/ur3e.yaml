# (RobotLocomotion/models ships only the UR3e of the UR family, so this is a UR3e, not a UR5e.)
# Drivetrain data for the Drake model of the UR3e (ur3e.urdf, copied from RobotLocomotion/models
# ur_description/urdf/ur3e_cylinders_collision.urdf, mesh paths made relative; see SOURCE.md).
# The URDF transmissions carry no drake:gear_ratio / drake:rotor_inertia (Drake reads gear
# ratio 1, rotor inertia 0), so reduction and rotor_inertia below come from elsewhere.
# Sources, per column:
#   reduction          estimate: UR joints use strain-wave (Harmonic Drive type) gears; ratio
#                      101 on every joint is the figure commonly reported for UR arms (not
#                      found in a UR document).
#   rotor_inertia      estimate [kg m^2]: frameless motor rotor + wave generator for the motor
#                      torques below, scaled from the Panda/iiwa rotors (0.12 Nm ~ 2e-5,
#                      0.9 Nm ~ 6e-5): 4.0e-5 (size-2 joints), 2.5e-5 (size 1), 1.5e-5 (size 0).
#   stiffness          estimate: no torque sensor in series, so the gear dominates. Joint sizes
#                      matched to Harmonic Drive sizes by repeated peak torque (56 Nm ~ size 17,
#                      28 Nm ~ size 14, 12 Nm ~ size 11); CSF/CSG catalogue ratio-50 table,
#                      low-torque K1: 0.81e4 / 0.34e4 / 0.22e4 Nm/rad (ratio-101 gears are
#                      stiffer, so these are on the soft side).
#   max_joint_torque   Universal Robots support article "Max. joint torques" as given in
#                      UniversalRobots/Universal_Robots_ROS2_Description config/ur3e/
#                      joint_limits.yaml: 56/56/28/12/12/12 Nm. The Drake URDF's <limit effort>
#                      (330/330/150/54/54/54) are UR10-size values and do not fit the UR3e.
#   max_motor_torque   estimate: max_joint_torque / reduction [Nm at the motor shaft].
#   max_motor_velocity estimate: UR3e user manual joint speeds (180 deg/s base/shoulder/elbow,
#                      360 deg/s wrists; same joint_limits.yaml) * reduction [rad/s].
#   max_deflection     estimate: 1.2 * max_joint_torque / stiffness [rad].
#   motor_friction     estimate [E]: UR publishes no friction figures. As for iiwa14: Coulomb
#                      10 % of max_motor_torque, viscous 5 % of it at max_motor_velocity,
#                      Stribeck velocity 0.5 rad/s at the motor shaft.
# Rotor axes coincide with the joint axes (rotor_axis omitted). The toolkit's convention lumps
# each rotor's mass/inertia into its carrier link; the upstream <inertial> values are left as
# they are. URDF joint range is +-pi on every joint (the real UR3e allows +-2 pi; upstream kept).
# Checked (models.load, before the friction terms were added; at rest they are zero, on the
# moves the motor friction adds up to 0.15 of max_motor_torque): gravity torque / reduction is at most 0.32 of
# max_motor_torque (shoulder lift) over q = 0 and 2000 random in-range configurations; gravity
# deflection at most 0.27 of max_deflection. 100 random quintic rest-to-rest moves whose peak
# joint speed is 0.8 of the limit (0.9-4.6 s) use at most 0.38 of max_motor_torque.
name: Universal Robots UR3e
description: ur3e.urdf
gravity: [0.0, 0.0, -9.81]
joints:
  - name: ur_shoulder_pan_joint   # UR size-2 joint
    reduction: 101
    stiffness: 8.1e+3
    rotor_inertia: 4.0e-5
    max_motor_torque: 0.554      # 56 / 101
    max_motor_velocity: 317.3    # 180 deg/s * 101
    max_joint_torque: 56
    max_deflection: 0.0083
    motor_friction: {viscous: 8.73e-5, coulomb: 5.54e-2, stribeck_velocity: 0.5}   # estimate [E]
  - name: ur_shoulder_lift_joint  # UR size-2 joint
    reduction: 101
    stiffness: 8.1e+3
    rotor_inertia: 4.0e-5
    max_motor_torque: 0.554      # 56 / 101
    max_motor_velocity: 317.3    # 180 deg/s * 101
    max_joint_torque: 56
    max_deflection: 0.0083
    motor_friction: {viscous: 8.73e-5, coulomb: 5.54e-2, stribeck_velocity: 0.5}   # estimate [E]
  - name: ur_elbow_joint          # UR size-1 joint
    reduction: 101
    stiffness: 3.4e+3
    rotor_inertia: 2.5e-5
    max_motor_torque: 0.277      # 28 / 101
    max_motor_velocity: 317.3    # 180 deg/s * 101
    max_joint_torque: 28
    max_deflection: 0.0099
    motor_friction: {viscous: 4.36e-5, coulomb: 2.77e-2, stribeck_velocity: 0.5}   # estimate [E]
  - name: ur_wrist_1_joint        # UR size-0 joint
    reduction: 101
    stiffness: 2.2e+3
    rotor_inertia: 1.5e-5
    max_motor_torque: 0.119      # 12 / 101
    max_motor_velocity: 634.6    # 360 deg/s * 101
    max_joint_torque: 12
    max_deflection: 0.0065
    motor_friction: {viscous: 9.38e-6, coulomb: 1.19e-2, stribeck_velocity: 0.5}   # estimate [E]
  - name: ur_wrist_2_joint        # UR size-0 joint
    reduction: 101
    stiffness: 2.2e+3
    rotor_inertia: 1.5e-5
    max_motor_torque: 0.119      # 12 / 101
    max_motor_velocity: 634.6    # 360 deg/s * 101
    max_joint_torque: 12
    max_deflection: 0.0065
    motor_friction: {viscous: 9.38e-6, coulomb: 1.19e-2, stribeck_velocity: 0.5}   # estimate [E]
  - name: ur_wrist_3_joint        # UR size-0 joint
    reduction: 101
    stiffness: 2.2e+3
    rotor_inertia: 1.5e-5
    max_motor_torque: 0.119      # 12 / 101
    max_motor_velocity: 634.6    # 360 deg/s * 101
    max_joint_torque: 12
    max_deflection: 0.0065
    motor_friction: {viscous: 9.38e-6, coulomb: 1.19e-2, stribeck_velocity: 0.5}   # estimate [E]
