# Drivetrain data for the Drake model of the Franka Emika Panda arm (panda.urdf, copied from
# RobotLocomotion/models franka_description/urdf/panda_arm.urdf, mesh paths made relative; the
# Panda Hand with its two prismatic finger joints is not part of this model; see SOURCE.md).
# Sources, per column:
#   reduction          = the URDF <transmission> drake:gear_ratio (100 on every joint). Franka
#                        does not publish its gear ratios; Drake picked 100 so that
#                        rotor_inertia * reduction^2 equals the reflected inertia Franka gives
#                        for the FR3 (README.upstream.md): estimate.
#   rotor_inertia      = the URDF drake:rotor_inertia [kg m^2] = FR3 reflected inertia
#                        (0.6057 / 0.4625 / 0.2055 kg m^2) / 100^2 (README.upstream.md). Only
#                        the product I N^2 is manufacturer data.
#   stiffness          estimate. Franka publishes no joint stiffness. Harmonic Drive CSF/CSG
#                      catalogue, ratio-50 table, low-torque K1: size 20 1.3e4 Nm/rad (drive
#                      class of the 87 Nm joints), size 14 0.34e4 Nm/rad (12 Nm joints). The
#                      joint torque sensor in series is assumed about as stiff as the gear:
#                      K = K1 / 2 = 6.5e3 (A1-A4), 1.7e3 (A5-A7).
#   max_joint_torque   Franka Control Interface docs, "Limits for Panda": tau_max
#                      87/87/87/87/12/12/12 Nm (= the URDF <limit effort>).
#   max_motor_torque   estimate: tau_max / reduction [Nm at the motor shaft].
#   max_motor_velocity estimate: Franka "Limits for Panda" dq_max (2.175 rad/s on A1-A4,
#                      2.61 rad/s on A5-A7, = the URDF <limit velocity>) * reduction.
#   max_deflection     estimate: 1.2 * max_joint_torque / stiffness [rad].
#   joint_friction     [G] cited: C. Gaz, M. Cognetti, A. Oliva, P. Robuffo Giordano, A. De Luca,
#                      "Dynamic Identification of the Franka Emika Panda Robot With Retrieval of
#                      Feasible Parameters Using Penalty-Based Optimization", IEEE RA-L 4(4),
#                      4147-4154, 2019 (values as in the authors' code, github.com/marcocognetti/
#                      FrankaEmikaPandaDynModel, get_FrictionTorque.m): friction
#                      phi1 / (1 + exp(-phi2 (qdot + phi3))) - its value at qdot = 0, identified
#                      from the Panda's link-side joint torques. For phi3 = 0 that is
#                      (phi1 / 2) tanh(phi2 qdot / 2): coulomb = phi1 / 2 [Nm], stribeck_velocity
#                      = 2 / phi2 [rad/s]; the small offsets phi3 (-0.046 .. 0.040 rad/s, an
#                      asymmetry) are dropped.
#   motor_friction     estimate [E]: as for iiwa14 (Coulomb 10 % of max_motor_torque, viscous 5 %
#                      of it at max_motor_velocity, Stribeck velocity 0.5 rad/s): the friction
#                      inside the gear, before the torque sensor, is not in [G].
# Rotor axes coincide with the joint axes (rotor_axis omitted). The toolkit's convention lumps
# each rotor's mass/inertia into its carrier link; the upstream <inertial> values are left as
# they are. reduction and rotor_inertia are not repeated below: the toolkit reads them from the
# URDF transmissions and sets Drake's actuators to gear ratio 1, rotor inertia 0, so the rotors
# are counted once (by the elastic model), never as Drake's reflected inertia N^2 I as well.
# The URDF has no <dynamics damping>.
# Checked (models.load, before the friction terms were added; at rest they are zero, on the
# moves the motor friction adds up to 0.15 of max_motor_torque): gravity torque / reduction is at most 0.57 of
# max_motor_torque (A2) over q = 0 and 2000 random in-range configurations; gravity deflection at
# most 0.48 of max_deflection. 100 random quintic rest-to-rest moves whose peak joint speed is 0.8
# of the limit (1.5-5.9 s) use at most 0.71 of max_motor_torque (A2; rigid model, rotors once).
name: Franka Emika Panda
description: panda.urdf
gravity: [0.0, 0.0, -9.81]
joints:
  - name: panda_joint1
    stiffness: 6.5e+3
    max_motor_torque: 0.87       # 87 / 100
    max_motor_velocity: 217.5    # 2.175 rad/s * 100
    max_joint_torque: 87
    max_deflection: 0.016
    joint_friction: {coulomb: 0.2731, stribeck_velocity: 0.3908}   # [G] phi1 = 0.54615, phi2 = 5.1181
    motor_friction: {viscous: 2.00e-4, coulomb: 8.70e-2, stribeck_velocity: 0.5}   # estimate [E]
  - name: panda_joint2
    stiffness: 6.5e+3
    max_motor_torque: 0.87       # 87 / 100
    max_motor_velocity: 217.5    # 2.175 rad/s * 100
    max_joint_torque: 87
    max_deflection: 0.016
    joint_friction: {coulomb: 0.4361, stribeck_velocity: 0.2206}   # [G] phi1 = 0.87224, phi2 = 9.0657
    motor_friction: {viscous: 2.00e-4, coulomb: 8.70e-2, stribeck_velocity: 0.5}   # estimate [E]
  - name: panda_joint3
    stiffness: 6.5e+3
    max_motor_torque: 0.87       # 87 / 100
    max_motor_velocity: 217.5    # 2.175 rad/s * 100
    max_joint_torque: 87
    max_deflection: 0.016
    joint_friction: {coulomb: 0.3203, stribeck_velocity: 0.1973}   # [G] phi1 = 0.64068, phi2 = 10.136
    motor_friction: {viscous: 2.00e-4, coulomb: 8.70e-2, stribeck_velocity: 0.5}   # estimate [E]
  - name: panda_joint4
    stiffness: 6.5e+3
    max_motor_torque: 0.87       # 87 / 100
    max_motor_velocity: 217.5    # 2.175 rad/s * 100
    max_joint_torque: 87
    max_deflection: 0.016
    joint_friction: {coulomb: 0.6397, stribeck_velocity: 0.3578}   # [G] phi1 = 1.2794, phi2 = 5.5903
    motor_friction: {viscous: 2.00e-4, coulomb: 8.70e-2, stribeck_velocity: 0.5}   # estimate [E]
  - name: panda_joint5
    stiffness: 1.7e+3
    max_motor_torque: 0.12       # 12 / 100
    max_motor_velocity: 261.0    # 2.61 rad/s * 100
    max_joint_torque: 12
    max_deflection: 0.0085
    joint_friction: {coulomb: 0.4195, stribeck_velocity: 0.2396}   # [G] phi1 = 0.83904, phi2 = 8.3469
    motor_friction: {viscous: 2.30e-5, coulomb: 1.20e-2, stribeck_velocity: 0.5}   # estimate [E]
  - name: panda_joint6
    stiffness: 1.7e+3
    max_motor_torque: 0.12       # 12 / 100
    max_motor_velocity: 261.0    # 2.61 rad/s * 100
    max_joint_torque: 12
    max_deflection: 0.0085
    joint_friction: {coulomb: 0.1515, stribeck_velocity: 0.1167}   # [G] phi1 = 0.30301, phi2 = 17.133
    motor_friction: {viscous: 2.30e-5, coulomb: 1.20e-2, stribeck_velocity: 0.5}   # estimate [E]
  - name: panda_joint7
    stiffness: 1.7e+3
    max_motor_torque: 0.12       # 12 / 100
    max_motor_velocity: 261.0    # 2.61 rad/s * 100
    max_joint_torque: 12
    max_deflection: 0.0085
    joint_friction: {coulomb: 0.2824, stribeck_velocity: 0.1935}   # [G] phi1 = 0.56489, phi2 = 10.336
    motor_friction: {viscous: 2.30e-5, coulomb: 1.20e-2, stribeck_velocity: 0.5}   # estimate [E]
