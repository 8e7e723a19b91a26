# Drivetrain data for the Drake model of the KUKA LBR iiwa 14 (iiwa14.urdf, copied unchanged
# from RobotLocomotion/models iiwa_description/urdf/iiwa14_spheres_collision.urdf except for the
# mesh paths; see SOURCE.md). Sources, per column:
#   reduction          = the URDF <transmission> drake:gear_ratio (160/100). Those are Drake's own
#                        estimate (README.upstream.md: "estimated based on ... DLR LWR III",
#                        Harmonic Drive CSG-32-160 on A1-A4, CSG-32-100 on A5, CSG-20-160 on
#                        A6-A7), not KUKA data: estimate.
#   rotor_inertia      = the URDF drake:rotor_inertia [kg m^2] (Drake's estimate for RoboDrive
#                        ILM 85x23 / 70x18 / 50x08 rotors, README.upstream.md): estimate.
#   stiffness          estimate. KUKA publishes no joint stiffness. Harmonic Drive CSF/CSG
#                      catalogue, torsional stiffness table for ratio 50 ("Table 42", low-torque
#                      K1): size 32 5.4e4 Nm/rad, size 20 1.3e4 Nm/rad (ratio-160 gears are
#                      stiffer, so these are on the soft side). The joint torque sensor sits in
#                      series; assumed about as stiff as the gear, so K = K1 / 2:
#                      2.7e4 (A1-A5), 6.5e3 (A6-A7). Same order as the "roughly 1e4 Nm/rad" of
#                      the DLR LWR family.
#   max_joint_torque   KUKA "Sensitive robotics_LBR iiwa" brochure, technical data p. 30
#                      (as quoted in README.upstream.md): 320/320/176/176/110/40/40 Nm
#                      (= the URDF <limit effort>).
#   max_motor_torque   estimate: max_joint_torque / reduction [Nm at the motor shaft].
#   max_motor_velocity estimate: KUKA joint speed limit (same brochure: 85/85/100/75/130/135/135
#                      deg/s = the URDF <limit velocity>) * reduction [rad/s at the motor shaft].
#   max_deflection     estimate: 1.2 * max_joint_torque / stiffness [rad].
# Rotor axes coincide with the joint axes (rotor_axis omitted). The toolkit's convention lumps
# each rotor's mass/inertia into its carrier link; the upstream <inertial> values are left as
# they are (they are Drake's link estimates and do not model the rotors separately).
# reduction and rotor_inertia are therefore not repeated below: the toolkit reads them from the
# URDF transmissions and sets Drake's actuators to gear ratio 1, rotor inertia 0, so the rotors
# are counted once (by the elastic model), never as Drake's reflected inertia N^2 I as well.
# The URDF's <dynamics damping="0.5"> [Nm s/rad] on every joint is used as viscous damping
# between the links, by Drake's plant and by the elastic model alike (README "Robot model files").
# Checked (models.load with the current code): gravity torque / reduction is at most 0.25 of
# max_motor_torque (A2) over q = 0 and 2000 random in-range configurations; gravity deflection at
# most 0.21 of max_deflection. 100 random quintic rest-to-rest moves whose peak joint speed is 0.8
# of the limit (2.5-8.7 s) use at most 0.28 of max_motor_torque (rigid model, rotors counted once).
name: KUKA LBR iiwa 14 R820
description: iiwa14.urdf
gravity: [0.0, 0.0, -9.81]
joints:
  - name: iiwa_joint_1     # CSG-32-160 (Drake estimate), ILM 85x23
    stiffness: 2.7e+4
    max_motor_torque: 2.0        # 320 / 160
    max_motor_velocity: 237.4    # 85 deg/s * 160
    max_joint_torque: 320
    max_deflection: 0.014
  - name: iiwa_joint_2     # CSG-32-160 (Drake estimate), ILM 85x23
    stiffness: 2.7e+4
    max_motor_torque: 2.0        # 320 / 160
    max_motor_velocity: 237.4    # 85 deg/s * 160
    max_joint_torque: 320
    max_deflection: 0.014
  - name: iiwa_joint_3     # CSG-32-160 (Drake estimate), ILM 70x18
    stiffness: 2.7e+4
    max_motor_torque: 1.1        # 176 / 160
    max_motor_velocity: 279.3    # 100 deg/s * 160
    max_joint_torque: 176
    max_deflection: 0.0078
  - name: iiwa_joint_4     # CSG-32-160 (Drake estimate), ILM 70x18
    stiffness: 2.7e+4
    max_motor_torque: 1.1        # 176 / 160
    max_motor_velocity: 209.4    # 75 deg/s * 160
    max_joint_torque: 176
    max_deflection: 0.0078
  - name: iiwa_joint_5     # CSG-32-100 (Drake estimate), ILM 70x18
    stiffness: 2.7e+4
    max_motor_torque: 1.1        # 110 / 100
    max_motor_velocity: 226.9    # 130 deg/s * 100
    max_joint_torque: 110
    max_deflection: 0.0049
  - name: iiwa_joint_6     # CSG-20-160 (Drake estimate), ILM 50x08
    stiffness: 6.5e+3
    max_motor_torque: 0.25       # 40 / 160
    max_motor_velocity: 377.0    # 135 deg/s * 160
    max_joint_torque: 40
    max_deflection: 0.0074
  - name: iiwa_joint_7     # CSG-20-160 (Drake estimate), ILM 50x08
    stiffness: 6.5e+3
    max_motor_torque: 0.25       # 40 / 160
    max_motor_velocity: 377.0    # 135 deg/s * 160
    max_joint_torque: 40
    max_deflection: 0.0074
