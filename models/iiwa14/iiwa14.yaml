# Drivetrain data for the Drake model of the KUKA LBR iiwa 14 (iiwa14.urdf, copied unchanged
# from RobotLocomotion/models iiwa_description/urdf/iiwa14_spheres_collision.urdf except for the
# mesh paths; see SOURCE.md). Sources, per column:
#   reduction          = the URDF <transmission> drake:gear_ratio (160/100). Those are Drake's own
#                        estimate (README.upstream.md: "estimated based on ... DLR LWR III",
#                        Harmonic Drive CSG-32-160 on A1-A4, CSG-32-100 on A5, CSG-20-160 on
#                        A6-A7), not KUKA data: estimate.
#   rotor_inertia      = the URDF drake:rotor_inertia [kg m^2] (Drake's estimate for RoboDrive
#                        ILM 85x23 / 70x18 / 50x08 rotors, README.upstream.md): estimate.
#   stiffness, stiffness_cubic   estimate: a hardening spring u = K d + K3 d^3 fitted
#                      (dynamics.drives.catalogue_spring, least squares over 0 .. max_joint_torque)
#                      to the Harmonic Drive CSF/CSG catalogue's torsional stiffness in three
#                      segments, ratio-50 table (ratio-160 gears are stiffer, so these are on the
#                      soft side): size 32 T1 = 29 Nm, T2 = 108 Nm, K1 = 5.4e4, K2 = 8.8e4,
#                      K3 = 1.1e5 Nm/rad; size 20 T1 = 7 Nm, T2 = 25 Nm, K1 = 1.3e4, K2 = 1.8e4,
#                      K3 = 2.3e4 Nm/rad (K1 cited before; T1, T2, K2, K3 [R] recalled from that
#                      table, not re-read for this file: verify before use). KUKA publishes no
#                      joint stiffness. The joint torque sensor sits in series, assumed linear and
#                      about as stiff as the gear (K1). The fit's torque error is at most 5.1 Nm
#                      (A1-A2, 1.6 % of 320 Nm), 3.0 (A3-A4), 2.0 (A5), 0.45 Nm (A6-A7, 1.1 %);
#                      the low-torque stiffness K is 2.85e4-3.17e4 (A1-A5), 6.89e3 (A6-A7), the
#                      same order as the "roughly 1e4 Nm/rad" of the DLR LWR family.
#   motor_friction     estimate [E]: no friction figures of the iiwa's drives are published
#                      (KUKA none; the Harmonic Drive catalogue gives no-load running torque
#                      graphs, not read for this file). Coulomb 10 % of max_motor_torque (the
#                      10-30 % of a motor's rated torque typical of harmonic drives), viscous 5 %
#                      of it at max_motor_velocity, Stribeck velocity 0.5 rad/s at the motor.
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
# Checked (models.load, before the friction terms were added; at rest they are zero, on the
# moves the motor friction adds up to 0.15 of max_motor_torque): gravity torque / reduction is at most 0.25 of
# max_motor_torque (A2) over q = 0 and 2000 random in-range configurations; gravity deflection at
# most 0.21 of max_deflection. 100 random quintic rest-to-rest moves whose peak joint speed is 0.8
# of the limit (2.5-8.7 s) use at most 0.28 of max_motor_torque (rigid model, rotors counted once).
name: KUKA LBR iiwa 14 R820
description: iiwa14.urdf
gravity: [0.0, 0.0, -9.81]
joints:
  - name: iiwa_joint_1     # CSG-32-160 (Drake estimate), ILM 85x23
    stiffness: 3.17e+4
    max_motor_torque: 2.0        # 320 / 160
    max_motor_velocity: 237.4    # 85 deg/s * 160
    max_joint_torque: 320
    max_deflection: 0.014
    stiffness_cubic: 3.71e+7   # with stiffness: catalogue_spring fit, <= 5.1 Nm off
    motor_friction: {viscous: 4.21e-4, coulomb: 2.00e-1, stribeck_velocity: 0.5}   # estimate [E]
  - name: iiwa_joint_2     # CSG-32-160 (Drake estimate), ILM 85x23
    stiffness: 3.17e+4
    max_motor_torque: 2.0        # 320 / 160
    max_motor_velocity: 237.4    # 85 deg/s * 160
    max_joint_torque: 320
    max_deflection: 0.014
    stiffness_cubic: 3.71e+7   # with stiffness: catalogue_spring fit, <= 5.1 Nm off
    motor_friction: {viscous: 4.21e-4, coulomb: 2.00e-1, stribeck_velocity: 0.5}   # estimate [E]
  - name: iiwa_joint_3     # CSG-32-160 (Drake estimate), ILM 70x18
    stiffness: 2.97e+4
    max_motor_torque: 1.1        # 176 / 160
    max_motor_velocity: 279.3    # 100 deg/s * 160
    max_joint_torque: 176
    max_deflection: 0.0078
    stiffness_cubic: 1.38e+8   # with stiffness: catalogue_spring fit, <= 3 Nm off
    motor_friction: {viscous: 1.97e-4, coulomb: 1.10e-1, stribeck_velocity: 0.5}   # estimate [E]
  - name: iiwa_joint_4     # CSG-32-160 (Drake estimate), ILM 70x18
    stiffness: 2.97e+4
    max_motor_torque: 1.1        # 176 / 160
    max_motor_velocity: 209.4    # 75 deg/s * 160
    max_joint_torque: 176
    max_deflection: 0.0078
    stiffness_cubic: 1.38e+8   # with stiffness: catalogue_spring fit, <= 3 Nm off
    motor_friction: {viscous: 2.63e-4, coulomb: 1.10e-1, stribeck_velocity: 0.5}   # estimate [E]
  - name: iiwa_joint_5     # CSG-32-100 (Drake estimate), ILM 70x18
    stiffness: 2.85e+4
    max_motor_torque: 1.1        # 110 / 100
    max_motor_velocity: 226.9    # 130 deg/s * 100
    max_joint_torque: 110
    max_deflection: 0.0049
    stiffness_cubic: 2.85e+8   # with stiffness: catalogue_spring fit, <= 2 Nm off
    motor_friction: {viscous: 2.42e-4, coulomb: 1.10e-1, stribeck_velocity: 0.5}   # estimate [E]
  - name: iiwa_joint_6     # CSG-20-160 (Drake estimate), ILM 50x08
    stiffness: 6.89e+3
    max_motor_torque: 0.25       # 40 / 160
    max_motor_velocity: 377.0    # 135 deg/s * 160
    max_joint_torque: 40
    max_deflection: 0.0074
    stiffness_cubic: 2.79e+7   # with stiffness: catalogue_spring fit, <= 0.45 Nm off
    motor_friction: {viscous: 3.32e-5, coulomb: 2.50e-2, stribeck_velocity: 0.5}   # estimate [E]
  - name: iiwa_joint_7     # CSG-20-160 (Drake estimate), ILM 50x08
    stiffness: 6.89e+3
    max_motor_torque: 0.25       # 40 / 160
    max_motor_velocity: 377.0    # 135 deg/s * 160
    max_joint_torque: 40
    max_deflection: 0.0074
    stiffness_cubic: 2.79e+7   # with stiffness: catalogue_spring fit, <= 0.45 Nm off
    motor_friction: {viscous: 3.32e-5, coulomb: 2.50e-2, stribeck_velocity: 0.5}   # estimate [E]
